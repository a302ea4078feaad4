#!/usr/bin/env python3
"""Writes the example scenes' image textures (issue 27) and the leaf model with UVs.

    tools/assets/make_textures.py volumes/

Python 3 standard library only (struct, zlib, math): nothing is downloaded, and the committed
files are exactly what this command writes (the scene files that use them name it). Writes:

  leaf_uv.obj        volumes/leaf.obj with texture coordinates: every vertex's (x, y) mapped
                     onto [0, 1]^2 by the model's bounds (a planar projection along z, the
                     leaf's thickness), written as `vt` and used by every face corner.
  leaf_veins.png     256 x 160 grey, linear (a density map): 0.5 on the blade, rising to 1.0
                     on a midrib along u and on eight pairs of side veins leaving it at 50
                     degrees and curving toward the tip, each a smooth ridge a few texels wide
                     (wider than a cache voxel, so the bake resolves it).
  leaf_colour.png    256 x 160 RGB, sRGB: white on the blade (no tint), pale yellow on the
                     veins (less chlorophyll), from the same vein ridges.
  marble_veins.png   256 x 128 RGB, sRGB, a lat-long map: a warm white ground crossed by dark
                     grey-green veins, ridges of a turbulence-warped sine along a tilted
                     direction, so the veins wrap the sphere; its columns repeat (u = 0 = 1),
                     and the poles' rows vary little.

PNG files are written with one IDAT chunk, filter type 0 on every row, zlib level 9.
"""
import math
import os
import struct
import sys
import zlib


def png(path, width, height, channels, texel):
    """Writes an 8-bit grey (channels 1) or RGB (3) PNG; texel(i, j) with j = 0 the top row."""
    raw = bytearray()
    for j in range(height):
        raw.append(0)
        for i in range(width):
            v = texel(i, j)
            v = v if isinstance(v, (list, tuple)) else [v]
            raw.extend(max(0, min(255, int(round(c * 255)))) for c in v[:channels])

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)

    colour_type = 0 if channels == 1 else 2
    ihdr = struct.pack(">IIBBBBB", width, height, 8, colour_type, 0, 0, 0)
    data = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(bytes(raw), 9))
    data += chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(data)


def ridge(d, width):
    """1 on a line (signed distance d = 0), falling smoothly to 0 at |d| = width."""
    t = min(1.0, abs(d) / width)
    return (1.0 - t * t) ** 2


def leaf_vein(u, v):
    """The vein strength at UV (u, v) of the leaf: a midrib at v = 0.5 and side veins."""
    mid = ridge(v - 0.5, 0.018)
    side = 0.0
    for k in range(8):
        u0 = 0.1 + 0.1 * k
        for sign in (-1.0, 1.0):
            s = sign * (v - 0.5)
            if s < 0.0:
                continue
            # Leaves the midrib at u0 at 50 degrees, bending toward the tip (+u).
            along = u0 + s * math.tan(math.radians(40.0)) + 0.6 * s * s
            side = max(side, ridge(u - along, 0.012) * (1.0 - min(1.0, s / 0.5)) ** 0.5)
    return max(mid, side)


def marble_vein(u, v):
    """Vein strength at lat-long UV (u, v): a warped sine ridge on the unit sphere."""
    theta, phi = math.pi * (1.0 - v), 2.0 * math.pi * (u - 0.5)
    x, y, z = math.sin(theta) * math.sin(phi), math.cos(theta), -math.sin(theta) * math.cos(phi)
    warp = 0.0
    for o in range(4):
        f = 2.0 ** o
        warp += math.sin(f * 3.1 * x + 1.7 * o) * math.sin(f * 2.3 * y + 0.5) * math.cos(f * 2.9 * z) / f
    s = math.sin(6.0 * (0.6 * x + 0.7 * y + 0.4 * z) + 2.2 * warp)
    return ridge(s, 0.22) ** 1.5


def leaf_uv_obj(src, dst):
    verts, faces, comments = [], [], []
    for line in open(src):
        if line.startswith("v "):
            verts.append([float(c) for c in line.split()[1:4]])
        elif line.startswith("f "):
            faces.append([int(c.split("/")[0]) for c in line.split()[1:]])
        elif line.startswith("#"):
            comments.append(line.rstrip("\n"))
    xs, ys = [p[0] for p in verts], [p[1] for p in verts]
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    with open(dst, "w") as f:
        f.write("# leaf.obj with planar UVs: written by tools/assets/make_textures.py from\n")
        for c in comments:
            f.write(c + "\n")
        for p in verts:
            f.write("v %.6f %.6f %.6f\n" % tuple(p))
        for p in verts:
            f.write("vt %.6f %.6f\n" % ((p[0] - x0) / (x1 - x0), (p[1] - y0) / (y1 - y0)))
        for face in faces:
            f.write("f " + " ".join("%d/%d" % (i, i) for i in face) + "\n")


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "volumes"
    leaf_uv_obj(os.path.join(out, "leaf.obj"), os.path.join(out, "leaf_uv.obj"))
    w, h = 256, 160
    uv = lambda i, j: ((i + 0.5) / w, 1.0 - (j + 0.5) / h)
    png(os.path.join(out, "leaf_veins.png"), w, h, 1, lambda i, j: 0.5 + 0.5 * leaf_vein(*uv(i, j)))

    def leaf_colour(i, j):
        a = leaf_vein(*uv(i, j))
        return (1.0, 1.0, 1.0 - 0.45 * a)

    png(os.path.join(out, "leaf_colour.png"), w, h, 3, leaf_colour)
    w, h = 256, 128

    def marble(i, j):
        a = marble_vein((i + 0.5) / w, 1.0 - (j + 0.5) / h)
        ground, vein = (0.96, 0.94, 0.9), (0.3, 0.36, 0.33)
        return tuple(g + (d - g) * a for g, d in zip(ground, vein))

    png(os.path.join(out, "marble_veins.png"), w, h, 3, marble)


if __name__ == "__main__":
    main()
