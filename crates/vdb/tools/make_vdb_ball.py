#!/usr/bin/python3
"""Write an N^3 blosc fog ball with the OpenVDB reference library (the scaling benchmark's input).

    /usr/bin/python3 crates/vdb/tools/make_vdb_ball.py N OUT.vdb

The grid `density` is a float fog volume in an N^3 index box mapped onto [-1, 1]^3 (voxel size
2/N, index origin at the box corner): inside the ball of radius 0.9 the value is
0.2 + 0.8 (1 - r / 0.9) plus a small ripple 0.05 sin(9x) sin(7y) sin(5z) (so every inside
value is > 0 and active, and blosc sees varying data, as in a real cloud), outside it is the
background 0 and inactive. About 0.38 N^3 voxels are active. Written with OpenVDB's default
compression (blosc + active mask), full float precision, like a production cloud.

The box is filled in slabs of 32 x-planes (`copyFromArray` with an index offset), so even
N = 1024 needs about 0.5 GB of numpy temporaries, not the 4 GB of a dense array. Files of
N = 1024 are about 1.2 GB: write them under /tmp or target/, never into the repository.
Prints the file size, active voxel and leaf counts. Needs Debian's python3-openvdb (numpy).
"""

import os
import sys

import numpy as np
import pyopenvdb as vdb


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    n, out = int(sys.argv[1]), sys.argv[2]
    if n < 8 or n % 8:
        sys.exit("N must be a positive multiple of 8")
    g = vdb.FloatGrid(0.0)
    # Voxel centres at -1 + (i + 1/2) 2/N: index i maps to that world coordinate.
    h = 2.0 / n
    c = (-1.0 + (np.arange(n, dtype=np.float64) + 0.5) * h).astype(np.float32)
    y, z = np.meshgrid(c, c, indexing="ij")
    slab = 32
    for i0 in range(0, n, slab):
        x = c[i0 : i0 + slab][:, None, None]
        r = np.sqrt(x * x + y[None] * y[None] + z[None] * z[None])
        ripple = 0.05 * np.sin(9 * x) * np.sin(7 * y[None]) * np.sin(5 * z[None])
        d = np.where(r < 0.9, 0.2 + 0.8 * (1.0 - r / 0.9) + ripple, 0.0).astype(np.float32)
        g.copyFromArray(d, ijk=(i0, 0, 0), tolerance=0.0)
    g.name, g.gridClass = "density", vdb.GridClass.FOG_VOLUME
    g.transform = vdb.createLinearTransform(h)
    g.transform.translate((-1.0 + 0.5 * h,) * 3)
    vdb.write(out, grids=[g])
    print(f"{out}: N = {n}, {os.path.getsize(out)} bytes, {g.activeVoxelCount()} active voxels, {g.leafCount()} leaves")


if __name__ == "__main__":
    main()
