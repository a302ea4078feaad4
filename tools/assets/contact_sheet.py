#!/usr/bin/env python3
"""Tiles PNG pictures into one contact sheet, each labelled with its name (issue 31).

    tools/assets/contact_sheet.py OUT.png [--columns N] [--tile PX] IN.png...

Each picture is scaled to fit a TILE x TILE square (box filter when shrinking, nearest when
enlarging; aspect kept, centred on dark grey) with its file name (less `.png`) written under
it in a 5 x 7 pixel font at twice its size. Pictures fill the rows left to right, in the order
given. Standard library only (zlib and struct): it reads 8-bit, non-interlaced PNGs of colour
type grey, RGB, grey + alpha or RGBA (what `translucent render` writes: 8-bit RGB), drops alpha,
and writes an 8-bit RGB PNG.
"""

import argparse
import os
import struct
import sys
import zlib

# 5 x 7 glyphs, 7 rows of 5 pixels per character (`#` set); others print as `_`.
ROWS = {
    "a": [".....", ".....", ".###.", "....#", ".####", "#...#", ".####"],
    "b": ["#....", "#....", "####.", "#...#", "#...#", "#...#", "####."],
    "c": [".....", ".....", ".####", "#....", "#....", "#....", ".####"],
    "d": ["....#", "....#", ".####", "#...#", "#...#", "#...#", ".####"],
    "e": [".....", ".....", ".###.", "#...#", "#####", "#....", ".###."],
    "f": ["..##.", ".#...", "####.", ".#...", ".#...", ".#...", ".#..."],
    "g": [".....", ".####", "#...#", "#...#", ".####", "....#", ".###."],
    "h": ["#....", "#....", "####.", "#...#", "#...#", "#...#", "#...#"],
    "i": ["..#..", ".....", ".##..", "..#..", "..#..", "..#..", ".###."],
    "j": ["...#.", ".....", "..##.", "...#.", "...#.", "#..#.", ".##.."],
    "k": ["#....", "#....", "#..#.", "#.#..", "##...", "#.#..", "#..#."],
    "l": [".##..", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."],
    "m": [".....", ".....", "##.#.", "#.#.#", "#.#.#", "#.#.#", "#.#.#"],
    "n": [".....", ".....", "####.", "#...#", "#...#", "#...#", "#...#"],
    "o": [".....", ".....", ".###.", "#...#", "#...#", "#...#", ".###."],
    "p": [".....", "####.", "#...#", "#...#", "####.", "#....", "#...."],
    "q": [".....", ".####", "#...#", "#...#", ".####", "....#", "....#"],
    "r": [".....", ".....", "#.##.", "##..#", "#....", "#....", "#...."],
    "s": [".....", ".....", ".####", "#....", ".###.", "....#", "####."],
    "t": [".#...", ".#...", "####.", ".#...", ".#...", ".#..#", "..##."],
    "u": [".....", ".....", "#...#", "#...#", "#...#", "#..##", ".##.#"],
    "v": [".....", ".....", "#...#", "#...#", "#...#", ".#.#.", "..#.."],
    "w": [".....", ".....", "#...#", "#.#.#", "#.#.#", "#.#.#", ".#.#."],
    "x": [".....", ".....", "#...#", ".#.#.", "..#..", ".#.#.", "#...#"],
    "y": [".....", "#...#", "#...#", "#...#", ".####", "....#", ".###."],
    "z": [".....", ".....", "#####", "...#.", "..#..", ".#...", "#####"],
    "0": [".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###."],
    "1": ["..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###."],
    "2": [".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####"],
    "3": ["####.", "....#", "....#", ".###.", "....#", "....#", "####."],
    "4": ["...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#."],
    "5": ["#####", "#....", "####.", "....#", "....#", "#...#", ".###."],
    "6": ["..##.", ".#...", "#....", "####.", "#...#", "#...#", ".###."],
    "7": ["#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#..."],
    "8": [".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###."],
    "9": [".###.", "#...#", "#...#", ".####", "....#", "...#.", ".##.."],
    "_": [".....", ".....", ".....", ".....", ".....", ".....", "#####"],
    "-": [".....", ".....", ".....", "#####", ".....", ".....", "....."],
    ".": [".....", ".....", ".....", ".....", ".....", ".##..", ".##.."],
    " ": [".....", ".....", ".....", ".....", ".....", ".....", "....."],
}
BACKGROUND = (40, 40, 40)
INK = (230, 230, 230)
SCALE = 2  # font pixels per glyph pixel
LABEL_HEIGHT = 7 * SCALE + 8


def read_png(path):
    """(width, height, rows of RGB bytes) of an 8-bit non-interlaced PNG."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        sys.exit(f"{path}: not a PNG")
    pos, idat, header = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    channels = {0: 1, 2: 3, 4: 2, 6: 4}.get(colour)
    if depth != 8 or channels is None or interlace:
        sys.exit(f"{path}: only 8-bit non-interlaced grey, RGB, grey+alpha or RGBA PNGs")
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, previous = [], bytearray(stride)
    for y in range(height):
        start = y * (stride + 1)
        kind, line = raw[start], bytearray(raw[start + 1 : start + 1 + stride])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = previous[i]
            c = previous[i - channels] if i >= channels else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        previous = line
        if channels == 3:
            rows.append(bytes(line))
        else:
            rgb = bytearray()
            for x in range(width):
                px = line[x * channels : (x + 1) * channels]
                rgb += bytes([px[0], px[0], px[0]]) if channels < 3 else px[:3]
            rows.append(bytes(rgb))
    return width, height, rows


def write_png(path, width, height, pixels):
    """Writes `pixels` (a bytearray of RGB rows) as an 8-bit RGB PNG."""

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    raw = b"".join(b"\x00" + bytes(pixels[y * width * 3 : (y + 1) * width * 3]) for y in range(height))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 9)))
        f.write(chunk(b"IEND", b""))


def fit(width, height, rows, tile):
    """The picture scaled to fit `tile` x `tile`: (w, h, rows), box filter when shrinking."""
    s = min(tile / width, tile / height)
    w, h = max(1, round(width * s)), max(1, round(height * s))
    out = []
    for y in range(h):
        y0, y1 = int(y * height / h), max(int(y * height / h) + 1, int((y + 1) * height / h))
        line = bytearray()
        for x in range(w):
            x0, x1 = int(x * width / w), max(int(x * width / w) + 1, int((x + 1) * width / w))
            sums, n = [0, 0, 0], 0
            for yy in range(y0, y1):
                r = rows[yy]
                for xx in range(x0, x1):
                    sums[0] += r[3 * xx]
                    sums[1] += r[3 * xx + 1]
                    sums[2] += r[3 * xx + 2]
                    n += 1
            line += bytes(v // n for v in sums)
        out.append(bytes(line))
    return w, h, out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("pictures", nargs="+")
    ap.add_argument("--columns", type=int, default=4)
    ap.add_argument("--tile", type=int, default=256)
    args = ap.parse_args()
    tile, cols = args.tile, args.columns
    count = len(args.pictures)
    rows_n = (count + cols - 1) // cols
    cell_w, cell_h = tile + 8, tile + LABEL_HEIGHT
    width, height = cols * cell_w + 8, rows_n * cell_h + 8
    sheet = bytearray(bytes(BACKGROUND) * (width * height))

    def put(x, y, rgb):
        if 0 <= x < width and 0 <= y < height:
            sheet[3 * (y * width + x) : 3 * (y * width + x) + 3] = bytes(rgb)

    for k, path in enumerate(args.pictures):
        cx, cy = 8 + (k % cols) * cell_w, 8 + (k // cols) * cell_h
        w, h, rows = fit(*read_png(path), tile)
        ox, oy = cx + (tile - w) // 2, cy + (tile - h) // 2
        for y in range(h):
            start = 3 * ((oy + y) * width + ox)
            sheet[start : start + 3 * w] = rows[y]
        label = os.path.basename(path)
        label = label[:-4] if label.lower().endswith(".png") else label
        label = label.lower()[: tile // (6 * SCALE)]
        lx = cx + (tile - len(label) * 6 * SCALE) // 2
        for i, ch in enumerate(label):
            glyph = ROWS.get(ch, ROWS["_"])
            for gy, row in enumerate(glyph):
                for gx, bit in enumerate(row):
                    if bit == "#":
                        for sy in range(SCALE):
                            for sx in range(SCALE):
                                put(lx + (6 * i + gx) * SCALE + sx, cy + tile + 4 + gy * SCALE + sy, INK)
    write_png(args.out, width, height, sheet)
    print(f"{args.out}: {count} pictures, {width} x {height}")


if __name__ == "__main__":
    main()
