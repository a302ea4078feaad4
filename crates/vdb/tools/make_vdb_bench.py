#!/usr/bin/python3
"""Write a 256^3 blosc fog volume with the OpenVDB reference library and time its reads.

    /usr/bin/python3 tools/make_vdb_bench.py [OUT.vdb]     (default target/fog256.vdb)

The grid is a dense 256^3 float fog volume (a smooth ball with a sinusoidal ripple, values
clamped at 0, so about half the voxels are active), written with OpenVDB's default
compression (blosc + active mask). The script then times `pyopenvdb.read` of the whole grid
(median of 7, after one warm-up read); `cargo bench -p translucent-vdb --bench load` times translucent on
the same file. Needs Debian's python3-openvdb (which brings numpy).
"""

import os
import sys
import time

import numpy as np
import pyopenvdb as vdb


def main():
    # The workspace root (three levels up from crates/vdb/tools/this file): its target/ is
    # where `cargo bench -p translucent-vdb --bench load` looks.
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "target", "fog256.vdb")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    n = 256
    x, y, z = np.meshgrid(*(np.linspace(-1.0, 1.0, n, dtype=np.float32),) * 3, indexing="ij")
    r = np.sqrt(x * x + y * y + z * z)
    d = np.clip(1.0 - r + 0.1 * np.sin(9 * x) * np.sin(7 * y) * np.sin(5 * z), 0.0, None).astype(np.float32)
    g = vdb.FloatGrid(0.0)
    g.copyFromArray(d, tolerance=0.0)
    g.name, g.gridClass = "density", vdb.GridClass.FOG_VOLUME
    g.transform = vdb.createLinearTransform(1.0 / n)
    vdb.write(out, grids=[g])
    vdb.read(out, "density")
    times = []
    for _ in range(7):
        t = time.perf_counter()
        h = vdb.read(out, "density")
        times.append(time.perf_counter() - t)
    times.sort()
    print(f"{out}: {os.path.getsize(out)} bytes, {h.activeVoxelCount()} active voxels, {h.leafCount()} leaves")
    print(f"reference pyopenvdb.read: median {times[3] * 1e3:.1f} ms (min {times[0] * 1e3:.1f}, max {times[-1] * 1e3:.1f})")


if __name__ == "__main__":
    main()
