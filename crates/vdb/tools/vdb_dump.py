#!/usr/bin/python3
"""Dump every grid of a .vdb file, as read by the OpenVDB reference library, to JSON.

    /usr/bin/python3 tools/vdb_dump.py FILE.vdb OUT.json

Per grid: name, class, value type, half flag, background, transform (map type, index-to-world
of 4 points, voxel size), active voxel count and bounding box, leaf count, every leaf (origin,
512 values, active mask as 8 u64 words), every tile that is active or differs from the
background (min corner, level 1-3, value, active), and value/active probes at fixed random
index points. Used by make_vdb_fixtures.py and by tests/fixtures.rs (export check).
Needs Debian's python3-openvdb, which only runs under /usr/bin/python3.
"""

import json
import random
import sys

import pyopenvdb as vdb


def as_list(v):
    return list(v) if isinstance(v, tuple) else v


def dump_grid(grid, rng):
    bg = grid.background
    acc = grid.getConstAccessor()
    leaves, tiles = {}, []
    for it in list(grid.citerOnValues()) + list(grid.citerOffValues()):
        if it.depth == 3:
            o = tuple(c & ~7 for c in it.min)
            leaves[o] = True
        elif it.active or it.value != bg:
            tiles.append({"min": list(it.min), "level": 3 - it.depth, "value": as_list(it.value), "active": it.active})
    leaf_list = []
    for o in sorted(leaves):
        values, mask = [], [0] * 8
        for n in range(512):
            ijk = (o[0] + (n >> 6), o[1] + ((n >> 3) & 7), o[2] + (n & 7))
            values.append(as_list(acc.getValue(ijk)))
            if acc.isValueOn(ijk):
                mask[n // 64] |= 1 << (n % 64)
        leaf_list.append({"origin": list(o), "mask": mask, "values": values})
    lo, hi = grid.evalActiveVoxelBoundingBox()
    probes = []
    for _ in range(250):
        ijk = tuple(rng.randrange(-9000, 13000) if rng.random() < 0.3 else rng.randrange(-200, 400) for _ in range(3))
        probes.append({"ijk": list(ijk), "value": as_list(acc.getValue(ijk)), "active": acc.isValueOn(ijk)})
    t = grid.transform
    pts = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
    return {
        "name": grid.name,
        "class": str(grid.gridClass),
        "value_type": grid.valueTypeName,
        "half": bool(grid.saveFloatAsHalf),
        "background": as_list(bg),
        "map_type": t.typeName,
        "index_to_world": [list(t.indexToWorld(p)) for p in pts],
        "voxel_size": list(t.voxelSize()),
        "active_voxel_count": grid.activeVoxelCount(),
        "leaf_count": grid.leafCount(),
        "active_bbox": [list(lo), list(hi)],
        "leaves": leaf_list,
        "tiles": tiles,
        "probes": probes,
    }


def dump_file(path, out_path, extra=None, seed=1):
    """Dumps `path` to `out_path`; returns the number of grids."""
    rng = random.Random(seed)
    grids = vdb.readAll(path)[0]
    dump = dict(extra or {})
    dump["grids"] = [dump_grid(g, rng) for g in grids]
    with open(out_path, "w") as f:
        json.dump(dump, f, separators=(",", ":"))
        f.write("\n")
    return len(grids)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: vdb_dump.py FILE.vdb OUT.json")
    dump_file(sys.argv[1], sys.argv[2])
