#!/usr/bin/env python3
"""Writes a procedural HDR environment map as a latitude-longitude OpenEXR file.

    tools/assets/make_env_map.py studio volumes/studio_env.exr [--size 256x128] [--float] [--no-zip]
    tools/assets/make_env_map.py sky volumes/sky_env.exr [--sun-elevation 35] [--sun-azimuth 60]

Python 3 standard library only (struct, zlib): nothing is downloaded, and the committed maps are
exactly what these commands write (the scene files that use them name the command).

Presets (radiance in W/(sr scene unit^2), linear Rec.709 RGB, as every light in the scene format):
  studio  a dark studio: a dim gradient from a dark floor (below the horizon) to a slightly
          brighter ceiling, and three soft boxes, rectangles of constant radiance with soft
          edges (a smoothstep over a tenth of their size): a large warm one high behind the
          subject (a rim light), a cool strip on the camera's right (a fill) and a small one low
          on the left (a kicker). The key light is meant to be an area light of the scene.
  sky     a clear sky after Preetham et al. 1999 ("A practical analytic model for daylight"):
          the Perez et al. luminance distribution F(theta, gamma) = (1 + A e^(B / cos theta))
          (1 + C e^(D gamma) + E cos^2 gamma) with Preetham's turbidity-2 coefficients for the
          luminance, normalised to its zenith, tinted from a blue zenith to a paler horizon (a
          look, not Preetham's chromaticity model), a grey ground, and the sun: a disc of 0.53
          degrees (the sun's angular diameter) of a stated radiance, far smaller than a texel,
          so its power (radiance times its solid angle) is added to the texel that holds its
          centre.

Lat-long convention (the environment light's, docs/scene-format.md): texel (i, j), row 0 the
top, has its centre at u = (i + 0.5) / width, v = (j + 0.5) / height; theta = pi v is the angle
from +Y (up), phi = 2 pi (u - 0.5), and the direction is (sin theta sin phi, cos theta,
-sin theta cos phi): the centre column looks along -Z, u = 0.75 along +X. Directions below are
given as azimuth and elevation in that frame: azimuth 0 is -Z (behind the subject, seen from a
camera on +Z), 90 is +X (the camera's right), -90 is -X; elevation 90 is straight up. Each
texel is the mean of 4 x 4 point samples over its area (so soft-box edges are anti-aliased).

The file (OpenEXR 2 single-part scanline image, written by hand after "The OpenEXR File Layout",
openexr.com/en/latest/OpenEXRFileLayout.html): the magic number and version 2, a header with
the required attributes (channels B, G, R as HALF or FLOAT, compression, dataWindow,
displayWindow, lineOrder INCREASING_Y, pixelAspectRatio, screenWindowCenter,
screenWindowWidth), the line offset table, then chunks (y, byte count, the chunk's scanlines,
each channel's samples in channel order). ZIP compression (16 scanlines a chunk): the bytes
split into even and odd halves, delta-coded (+128), then zlib; a chunk that does not shrink is
stored raw, as the format allows.
"""

import argparse
import math
import struct
import sys
import zlib

HALF, FLOAT = 1, 2
NO_COMPRESSION, ZIP_COMPRESSION = 0, 3


def direction(u, v):
    """The map-frame unit direction of lat-long coordinates (u, v) (the convention above)."""
    theta, phi = math.pi * v, 2.0 * math.pi * (u - 0.5)
    st = math.sin(theta)
    return (st * math.sin(phi), math.cos(theta), -st * math.cos(phi))


def from_az_el(azimuth, elevation):
    """The unit direction of an azimuth and elevation in degrees (the convention above)."""
    a, e = math.radians(azimuth), math.radians(elevation)
    return (math.cos(e) * math.sin(a), math.sin(e), -math.cos(e) * math.cos(a))


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def normalize(a):
    n = math.sqrt(dot(a, a))
    return (a[0] / n, a[1] / n, a[2] / n)


def smoothstep(e0, e1, x):
    t = min(1.0, max(0.0, (x - e0) / (e1 - e0)))
    return t * t * (3.0 - 2.0 * t)


class SoftBox:
    """A rectangle facing the origin: centre direction, angular width and height (degrees),
    constant radiance (RGB) inside, falling off smoothly over `soft` of its half-size."""

    def __init__(self, azimuth, elevation, width, height, radiance, soft=0.1):
        self.forward = from_az_el(azimuth, elevation)
        up = (0.0, 1.0, 0.0) if abs(self.forward[1]) < 0.99 else (0.0, 0.0, -1.0)
        self.right = normalize(cross(self.forward, up))
        self.up = cross(self.right, self.forward)
        self.half_w = math.tan(math.radians(width) / 2)
        self.half_h = math.tan(math.radians(height) / 2)
        self.radiance = radiance
        self.soft = soft

    def weight(self, d):
        f = dot(d, self.forward)
        if f <= 0.0:
            return 0.0
        # Gnomonic projection onto the box's plane: a rectangle there is the box.
        x = abs(dot(d, self.right) / f) / self.half_w
        y = abs(dot(d, self.up) / f) / self.half_h
        return smoothstep(1.0, 1.0 - self.soft, x) * smoothstep(1.0, 1.0 - self.soft, y)


def studio(_opts):
    boxes = [
        SoftBox(10.0, 40.0, 70.0, 30.0, (5.0, 4.6, 4.0)),  # rim: large, warm, high behind
        SoftBox(100.0, 10.0, 25.0, 60.0, (1.1, 1.3, 1.6)),  # fill: cool strip on the right
        SoftBox(-120.0, -5.0, 20.0, 20.0, (2.0, 1.9, 1.8)),  # kicker: small, low on the left
    ]
    floor, ceiling = (0.005, 0.0047, 0.0044), (0.025, 0.025, 0.028)

    def radiance(d):
        t = smoothstep(-0.3, 0.6, d[1])
        c = [floor[k] + (ceiling[k] - floor[k]) * t for k in range(3)]
        for b in boxes:
            w = b.weight(d)
            if w > 0.0:
                c = [c[k] + w * b.radiance[k] for k in range(3)]
        return c

    return radiance


# Preetham et al. 1999, Appendix A.2: the Perez coefficients of the luminance Y for turbidity T.
def perez_luminance_coefficients(t):
    return (0.1787 * t - 1.4630, -0.3554 * t + 0.4275, -0.0227 * t + 5.3251,
            0.1206 * t - 2.5771, -0.0670 * t + 0.3703)


def perez(theta, gamma, coeffs):
    a, b, c, d, e = coeffs
    return (1.0 + a * math.exp(b / max(math.cos(theta), 1e-3))) * (1.0 + c * math.exp(d * gamma) + e * math.cos(gamma) ** 2)


def sky(opts):
    sun = from_az_el(opts.sun_azimuth, opts.sun_elevation)
    theta_s = math.acos(sun[1])
    coeffs = perez_luminance_coefficients(2.0)
    norm = perez(0.0, theta_s, coeffs)  # the zenith's value: the sky is 1 there, times `zenith`
    zenith, horizon, ground = (0.25, 0.45, 1.0), (0.9, 0.95, 1.0), (0.12, 0.11, 0.10)
    sun_solid_angle = 2.0 * math.pi * (1.0 - math.cos(math.radians(0.53 / 2)))
    sun_radiance = (2000.0, 1900.0, 1700.0)

    def radiance(d):
        if d[1] <= 0.0:
            return list(ground)
        theta = math.acos(min(1.0, d[1]))
        gamma = math.acos(max(-1.0, min(1.0, dot(d, sun))))
        y = perez(theta, gamma, coeffs) / norm
        t = theta / (math.pi / 2)
        return [y * (zenith[k] + (horizon[k] - zenith[k]) * t * t) for k in range(3)]

    def add_sun(rows):
        height, width = len(rows), len(rows[0])
        v = math.acos(sun[1]) / math.pi
        u = (0.5 + math.atan2(sun[0], -sun[2]) / (2.0 * math.pi)) % 1.0
        i, j = min(int(u * width), width - 1), min(int(v * height), height - 1)
        texel = (2.0 * math.pi / width) * (math.pi / height) * math.sin(math.pi * (j + 0.5) / height)
        w = sun_solid_angle / texel
        rows[j][i] = tuple(rows[j][i][k] + w * sun_radiance[k] for k in range(3))

    radiance.finish = add_sun
    return radiance


def render(radiance, width, height, samples=4):
    """Rows (top first) of (R, G, B) texels, each the mean over samples x samples points."""
    rows = []
    for j in range(height):
        row = []
        for i in range(width):
            acc = [0.0, 0.0, 0.0]
            for sj in range(samples):
                v = (j + (sj + 0.5) / samples) / height
                for si in range(samples):
                    u = (i + (si + 0.5) / samples) / width
                    c = radiance(direction(u, v))
                    acc = [acc[k] + c[k] for k in range(3)]
            row.append(tuple(a / (samples * samples) for a in acc))
        rows.append(row)
    return rows


def attribute(name, kind, value):
    return name.encode() + b"\0" + kind.encode() + b"\0" + struct.pack("<i", len(value)) + value


def zip_chunk(raw):
    """OpenEXR's ZIP coding of one chunk: even/odd byte split, +128 delta predictor, zlib."""
    n = len(raw)
    split = bytearray(raw[0::2] + raw[1::2])
    assert len(split) == n
    prev = split[0] if n else 0
    for i in range(1, n):
        cur = split[i]
        split[i] = (cur - prev + 128 + 256) & 0xFF
        prev = cur
    packed = zlib.compress(bytes(split), 9)
    return packed if len(packed) < n else raw


def exr_bytes(rows, pixel_type=HALF, compression=ZIP_COMPRESSION):
    height, width = len(rows), len(rows[0])
    sample = "<e" if pixel_type == HALF else "<f"
    channels = b"".join(name + b"\0" + struct.pack("<iB3xii", pixel_type, 0, 1, 1) for name in (b"B", b"G", b"R")) + b"\0"
    box = struct.pack("<iiii", 0, 0, width - 1, height - 1)
    header = b"".join([
        attribute("channels", "chlist", channels),
        attribute("compression", "compression", bytes([compression])),
        attribute("dataWindow", "box2i", box),
        attribute("displayWindow", "box2i", box),
        attribute("lineOrder", "lineOrder", bytes([0])),
        attribute("pixelAspectRatio", "float", struct.pack("<f", 1.0)),
        attribute("screenWindowCenter", "v2f", struct.pack("<ff", 0.0, 0.0)),
        attribute("screenWindowWidth", "float", struct.pack("<f", 1.0)),
    ]) + b"\0"
    lines_per_chunk = 16 if compression == ZIP_COMPRESSION else 1
    chunks = []
    for y0 in range(0, height, lines_per_chunk):
        raw = bytearray()
        for row in rows[y0:y0 + lines_per_chunk]:
            for k in (2, 1, 0):  # B, G, R: the channels in the header's (alphabetical) order
                for texel in row:
                    raw += struct.pack(sample, texel[k])
        data = zip_chunk(bytes(raw)) if compression == ZIP_COMPRESSION else bytes(raw)
        chunks.append(struct.pack("<ii", y0, len(data)) + data)
    start = 8 + len(header) + 8 * len(chunks)
    offsets, at = [], start
    for c in chunks:
        offsets.append(at)
        at += len(c)
    magic = struct.pack("<iBBBB", 20000630, 2, 0, 0, 0)
    return magic + header + b"".join(struct.pack("<Q", o) for o in offsets) + b"".join(chunks)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("preset", choices=["studio", "sky"])
    ap.add_argument("output")
    ap.add_argument("--size", default="256x128", help="WIDTHxHEIGHT (width = 2 height for lat-long)")
    ap.add_argument("--float", action="store_true", help="32-bit FLOAT channels (default HALF)")
    ap.add_argument("--no-zip", action="store_true", help="no compression (default ZIP)")
    ap.add_argument("--sun-elevation", type=float, default=35.0, help="sky: degrees above the horizon")
    ap.add_argument("--sun-azimuth", type=float, default=60.0, help="sky: degrees from -Z towards +X")
    opts = ap.parse_args(argv)
    width, height = (int(x) for x in opts.size.lower().split("x"))
    if width < 1 or height < 1:
        ap.error("--size must be at least 1x1")
    radiance = studio(opts) if opts.preset == "studio" else sky(opts)
    rows = render(radiance, width, height)
    getattr(radiance, "finish", lambda _rows: None)(rows)
    if not opts.float:
        top = max(max(t) for r in rows for t in r)
        if top > 65504.0:
            ap.error(f"a texel of {top} does not fit a HALF (65504 at most): use --float")
    data = exr_bytes(rows, FLOAT if opts.float else HALF, NO_COMPRESSION if opts.no_zip else ZIP_COMPRESSION)
    with open(opts.output, "wb") as f:
        f.write(data)
    print(f"wrote {opts.output}: {opts.preset}, {width} x {height}, {len(data)} bytes", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
