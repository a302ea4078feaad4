#!/usr/bin/python3
"""Generate the OpenVDB reference fixtures in tests/data/vdb/ and dump their values to JSON.

Every .vdb file here is written by the OpenVDB reference library (Debian's OpenVDB 10.0.1),
never by translucent. pyopenvdb builds the grids; because it always writes with the default
compression (blosc + active mask) and cannot create TranslationMap or UnitaryMap transforms,
a tiny C++ program (tools/vdb_rewrite.cpp, compiled here with g++) re-writes the files that
need other compression flags or those two map types, with the same library.

After writing, each file is read back with pyopenvdb and dumped to NAME.json: grid names,
class, value type, half flag, background, transform (type and index-to-world of 4 points),
active voxel count and bounding box, every leaf (origin, 512 values, active mask), every tile
that is active or differs from the background, and value/active probes at fixed random
points. tests/fixtures.rs compares translucent's reader with these dumps value by value.

Run with Debian's python, which is the only one with the `pyopenvdb` module:
    apt-get install -y python3-openvdb libopenvdb-dev libboost-dev g++
    /usr/bin/python3 tools/make_vdb_fixtures.py
"""

import os
import random
import subprocess
import sys
import tempfile

import pyopenvdb as vdb

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from vdb_dump import dump_file  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "tests", "data", "vdb")
ZIP, ACTIVE_MASK, BLOSC = 1, 2, 4


def build_rewriter(tmp):
    exe = os.path.join(tmp, "vdb_rewrite")
    src = os.path.join(ROOT, "tools", "vdb_rewrite.cpp")
    subprocess.run(["g++", "-std=c++17", "-O1", src, "-o", exe, "-lopenvdb", "-ltbb"], check=True)
    return exe


def scalar_value(rng):
    # Multiples of 1/64: exact in half precision too, and short in the JSON dumps.
    return rng.choice([0.0, 0.25, 1.0]) if rng.random() < 0.2 else rng.randrange(-128, 256) / 64


def vector_value(rng):
    return tuple(scalar_value(rng) for _ in range(3))


def populate(grid, rng, value, tiles, compact=False):
    """Leaves spread over a few internal nodes (negative coordinates included; with `compact`,
    all in one upper node, which keeps uncompressed files small), inactive
    voxels with one, two and many distinct non-background values, and optionally tiles at
    each level: lower node (8^3), upper node (128^3) and root (4096^3)."""
    acc = grid.getAccessor()
    bg = grid.background
    vec = isinstance(bg, tuple)
    neg = tuple(-c for c in bg) if vec else -bg
    v0, v1 = ((0.75,) * 3, (1.25, -0.5, 3.0)) if vec else (0.75, 1.25)
    leaf_origins = [(0, 0, 0), (8, 0, 0), (-8, -16, 24), (128, 8, -136), (-4096, 40, 0), (16, 0, 8), (24, 8, 0)]
    if compact:
        leaf_origins = [(0, 0, 0), (8, 0, 0), (8, 16, 24), (128, 8, 136), (16, 0, 8), (24, 8, 0), (0, 32, 0)]
    # Inactive voxels of leaf k select value-block metadata k (0-6; 1 and 3 need bg != 0).
    inactive = [
        lambda n: bg,
        lambda n: neg,
        lambda n: v0,
        lambda n: bg if n % 3 else neg,
        lambda n: bg if n % 3 else v0,
        lambda n: v1 if n % 3 else v0,
        lambda n: value(rng),
    ]
    for k, o in enumerate(leaf_origins):
        for n in range(512):
            ijk = (o[0] + (n >> 6), o[1] + ((n >> 3) & 7), o[2] + (n & 7))
            acc.setValueOff(ijk, inactive[k](n))
        for _ in range(120):
            ijk = tuple(c + rng.randrange(8) for c in o)
            acc.setValueOn(ijk, value(rng))
    if tiles:
        one = (1.0, 2.0, 3.0) if isinstance(bg, tuple) else 2.0
        grid.fill((16, 16, 16), (23, 23, 23), one, True)  # lower-node tile
        grid.fill((256, 0, 0), (383, 127, 127), one, True)  # upper-node tile
        grid.fill((64, 64, 64), (71, 71, 71), neg, False)  # inactive lower-node tile
        grid.fill((8192, 0, 0), (12287, 4095, 4095), one, True)  # root tile
        grid.fill((-8192, 0, 0), (-4097, 4095, 4095), neg, False)  # inactive root tile


def make(name, grids, flags, rewriter, tmp, map_args=(), seed=1):
    path = os.path.join(OUT, name + ".vdb")
    if flags == BLOSC | ACTIVE_MASK and not map_args:
        vdb.write(path, grids=grids)
    else:
        src = os.path.join(tmp, name + ".src.vdb")
        vdb.write(src, grids=grids)
        subprocess.run([rewriter, src, path, str(flags)] + [str(a) for a in map_args], check=True)
    n = dump_file(path, os.path.join(OUT, name + ".json"), {"compression": flags}, seed)
    print(f"{name}.vdb: {os.path.getsize(path)} bytes, {n} grid(s)")


def float_grid(name, seed, tiles=True, half=False, cls=vdb.GridClass.FOG_VOLUME, bg=0.0, compact=False):
    g = vdb.FloatGrid(bg)
    g.name, g.gridClass, g.saveFloatAsHalf = name, cls, half
    populate(g, random.Random(seed), scalar_value, tiles, compact)
    return g


def vec3_grid(name, seed, tiles=True, half=False, cls=vdb.GridClass.UNKNOWN, bg=(0.0, 0.0, 0.0)):
    g = vdb.Vec3SGrid(bg)
    g.name, g.gridClass, g.saveFloatAsHalf = name, cls, half
    populate(g, random.Random(seed), vector_value, tiles)
    return g


def main():
    os.makedirs(OUT, exist_ok=True)
    lin = vdb.createLinearTransform
    with tempfile.TemporaryDirectory() as tmp:
        rw = build_rewriter(tmp)
        unknown = vdb.GridClass.UNKNOWN

        g = float_grid("density", 1)
        g.transform = lin(0.5)  # UniformScaleMap
        make("float_blosc", [g], BLOSC | ACTIVE_MASK, rw, tmp)

        g = float_grid("density", 2, cls=unknown, bg=0.125)  # ZIP survives only on class-unknown grids
        g.transform = lin([[0.5, 0, 0, 0], [0, 0.25, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]])  # ScaleMap
        make("float_zip", [g], ZIP | ACTIVE_MASK, rw, tmp)

        g = float_grid("density", 3, bg=0.5, compact=True)
        g.transform = lin([[0.5, 0, 0, 0], [0, 0.25, 0, 0], [0, 0, 2, 0], [1, 2, 3, 1]])  # ScaleTranslateMap
        make("float_none", [g], 0, rw, tmp)

        g = float_grid("density", 4, bg=-1.0)
        g.transform = lin([[0.1, 0, 0, 0], [0, 0.1, 0, 0], [0, 0, 0.1, 0], [-1, 0.5, 2, 1]])  # UniformScaleTranslate
        make("float_active_mask", [g], ACTIVE_MASK, rw, tmp)

        g = float_grid("density", 5, half=True, bg=0.25)
        t = lin(0.2)
        t.rotate(0.4, vdb.Axis.Z)
        t.shear(0.1, vdb.Axis.X, vdb.Axis.Y)
        t.translate((1.0, -2.0, 0.5))
        g.transform = t  # AffineMap
        make("float_half_blosc", [g], BLOSC | ACTIVE_MASK, rw, tmp)

        g = float_grid("density", 6, half=True, cls=unknown)
        make("float_half_zip", [g], ZIP | ACTIVE_MASK, rw, tmp, ("translation", 1.5, -2.0, 3.25))

        g = float_grid("density", 7, half=True, compact=True)
        make("float_half_none", [g], 0, rw, tmp)

        v = vec3_grid("color", 8, bg=(0.5, 0.25, -1.0))
        make("vec3_blosc", [v], BLOSC | ACTIVE_MASK, rw, tmp, ("unitary", 0.0, 0.6, 0.8, 0.7))

        v = vec3_grid("color", 9, half=True, bg=(0.5, -1.0, 2.0))
        v.transform = lin(0.25)
        make("vec3_half_active_mask", [v], ACTIVE_MASK, rw, tmp)

        v = vec3_grid("velocity", 10, tiles=False)
        v.transform = lin([[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 2, 0], [5, 5, 5, 1]])
        make("vec3_zip", [v], ZIP, rw, tmp)

        v = vec3_grid("color", 11, half=True, tiles=False)
        make("vec3_half_blosc", [v], BLOSC | ACTIVE_MASK, rw, tmp)

        ls = vdb.createLevelSetSphere(radius=3.0, center=(0.5, -0.5, 1.0), voxelSize=0.5, halfWidth=3.0)
        ls.name = "surface"
        make("level_set", [ls], BLOSC | ACTIVE_MASK, rw, tmp)

        # Two grids in one file, one of them a level set in half precision, no compression.
        ls = vdb.createLevelSetSphere(radius=2.0, center=(0.0, 0.0, 0.0), voxelSize=0.5, halfWidth=2.0)
        ls.name, ls.saveFloatAsHalf = "surface", True
        d = float_grid("density", 12, tiles=False)
        make("two_grids", [d, ls], ACTIVE_MASK, rw, tmp)

        # An instance (a grid sharing another's tree, with its own transform) and a bool grid,
        # which translucent skips.
        d = float_grid("density", 13, tiles=False, compact=True)
        c = d.copy()
        c.name, c.transform = "density_instance", lin(2.0)
        m = vdb.BoolGrid(False)
        m.name = "mask"
        m.getAccessor().setValueOn((1, 2, 3), True)
        make("instance_and_bool", [d, c, m], BLOSC | ACTIVE_MASK, rw, tmp)

    total = sum(os.path.getsize(os.path.join(OUT, f)) for f in os.listdir(OUT))
    print(f"total {total} bytes in {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
