#!/usr/bin/env python3
"""Farm figures for BENCHMARKS.md ("Farm"): the default scene rendered
  (a) by one process, and as N = 1, 4, 16 tiles (one process per tile, one after another, then
      `translucent merge`): the overhead of tiling;
  (b) by tools/farm/distribute.py on a local Dask cluster with 1 worker (2 render threads) and with
      2 workers (1 render thread each), 4 frames x 4 tiles: both cores either way.
The caches are baked once before any timing (`translucent bake`), so every figure is the
render fan-out, not the bake. Each figure is the median of --repeats runs, all in one run of
this script; run it with the venv's Python:

    target/farm-venv/bin/python tools/bench/farm_bench.py [--binary target/release/translucent] [--repeats 3]
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def timed(args, cwd):
    start = time.perf_counter()
    subprocess.run(args, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default=str(ROOT / "target/release/translucent"))
    ap.add_argument("--scene", default=str(ROOT / "volumes/default.toml"))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    opts = ap.parse_args()
    b, scene, j = opts.binary, opts.scene, str(opts.threads)
    with tempfile.TemporaryDirectory() as tmp:
        cache = os.path.join(tmp, "cache")
        subprocess.run([b, "bake", scene, "-o", cache, "-q", "-j", j], check=True, stdout=subprocess.DEVNULL)
        common = ["--cache", cache, "--light-cache", cache, "--no-png", "-q", "--reproducible", "-j", j]
        rows = []

        def median(f):
            return statistics.median(f() for _ in range(opts.repeats))

        one = median(lambda: timed([b, "render", scene, "-o", "one.exr", *common], tmp))
        rows.append(("one process", one))
        for n in (1, 4, 16):
            def tiles(n=n):
                t = 0.0
                names = []
                for i in range(n):
                    names.append(f"t{i}.exr")
                    t += timed([b, "render", scene, "--tile", f"{i}/{n}", "-o", names[-1], *common], tmp)
                t += timed([b, "merge", *names, "-o", f"m{n}.exr", "--no-png"], tmp)
                return t
            rows.append((f"{n} tiles, one process each, + merge", median(tiles)))
            with open(os.path.join(tmp, f"m{n}.exr"), "rb") as a, open(os.path.join(tmp, "one.exr"), "rb") as c:
                assert a.read() == c.read(), f"{n} merged tiles differ from the one-process render"

        driver = str(ROOT / "tools/farm/distribute.py")
        for workers, threads in ((1, opts.threads), (2, max(1, opts.threads // 2))):
            def farm(workers=workers, threads=threads):
                return timed([sys.executable, driver, scene, "--frames", "1-4", "--tiles", "4", "--scheduler", "local",
                              "--workers", str(workers), "--threads", str(threads), "--binary", b, "--skip-bake",
                              "--cache-dir", cache, "-o", os.path.join(tmp, f"farm{workers}/f.####.exr"),
                              "--", "--reproducible"], tmp)
            rows.append((f"distribute.py, 4 frames x 4 tiles, {workers} worker(s) x {threads} thread(s)", median(farm)))

    print(f"| what (default scene, {opts.threads} threads in all, median of {opts.repeats}) | seconds | ratio |")
    print("|---|---|---|")
    for name, t in rows:
        base = rows[0][1] if "distribute" not in name else rows[-2][1]
        print(f"| {name} | {t:.2f} | {t / base:.2f} |")


if __name__ == "__main__":
    main()
