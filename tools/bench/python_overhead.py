"""The overhead of a render from Python against the CLI's, and of returning arrays (issue 30).

    target/py-venv/bin/python tools/bench/python_overhead.py [BINARY] [SCENE] [RUNS]
    (defaults: target/release/translucent, the built-in default scene, 5)

Needs the module built with the release profile (`pip install ./crates/python`). After one
warm-up of each (the caches baked, in a temporary TRANSLUCENT_CACHE_DIR), RUNS interleaved
rounds of:
- cli: `translucent render SCENE -o OUT.exr --no-png -q --reproducible -j 2`, wall clock of
  the process (start-up, load, prepare, render, write);
- startup: `translucent --version`, wall clock: the binary's start-up;
- python: in this process, `tl.load` (or `Scene.default()`) + `render(threads=2)` +
  `write(OUT.exr, reproducible=True)`, wall clock (the interpreter's start-up and `import` are
  not in it: they are paid once per session, not per render);
- cli_stage, py_stage: the render stage alone (the CLI's "rendered ... in X s", `Image.elapsed`);
- arrays: `Image.conversion_seconds` of that render (film to numpy arrays), and the time to read
  every array back in numpy (`sum()` of each), to show they are ordinary arrays.
Prints the medians and the ratios python / (cli - startup) and arrays / python.
"""

import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import translucent as tl

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    binary = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "target" / "release" / "translucent"
    scene_path = sys.argv[2] if len(sys.argv) > 2 and sys.argv[2] != "default" else None
    runs = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    work = pathlib.Path(tempfile.mkdtemp())
    os.environ["TRANSLUCENT_CACHE_DIR"] = str(work / "cache")
    cli_args = [str(binary), "render", *([scene_path] if scene_path else []), "-o", str(work / "cli.exr"),
                "--no-png", "-q", "--reproducible", "-j", "2"]

    def cli():
        t = time.perf_counter()
        r = subprocess.run(cli_args, check=True, capture_output=True, text=True)
        wall = time.perf_counter() - t
        # The render stage alone: the summary line's "rendered WxH at N spp in X s".
        stage = float(r.stderr.split("rendered ")[-1].split(" in ")[1].split(" s")[0])
        return wall, stage

    def startup():
        t = time.perf_counter()
        subprocess.run([str(binary), "--version"], check=True, capture_output=True)
        return time.perf_counter() - t

    def python():
        t = time.perf_counter()
        scene = tl.load(scene_path) if scene_path else tl.Scene.default()
        img = scene.render(threads=2)
        img.write(work / "python.exr", reproducible=True)
        return time.perf_counter() - t, img

    cli()
    python()
    samples = {"cli": [], "cli_stage": [], "startup": [], "python": [], "py_stage": [], "arrays": [], "read": []}
    for _ in range(runs):
        wall, stage = cli()
        samples["cli"].append(wall)
        samples["cli_stage"].append(stage)
        samples["startup"].append(startup())
        t, img = python()
        samples["python"].append(t)
        samples["py_stage"].append(img.elapsed)
        samples["arrays"].append(img.conversion_seconds)
        t = time.perf_counter()
        arrays = [img.beauty, *img.layers.values(), *img.aovs.values(), *img.lights.values()]
        for a in arrays:
            a.sum()
        samples["read"].append(time.perf_counter() - t)
    same = (work / "cli.exr").read_bytes() == (work / "python.exr").read_bytes()
    m = {k: statistics.median(v) for k, v in samples.items()}
    for k, v in samples.items():
        print(f"{k:8} median {m[k]:.4f} s  runs {' '.join(f'{x:.4f}' for x in sorted(v))}")
    print(f"python / (cli - startup) = {m['python'] / (m['cli'] - m['startup']):.4f}")
    print(f"python / cli             = {m['python'] / m['cli']:.4f}")
    print(f"render stage python / cli = {m['py_stage'] / m['cli_stage']:.4f}")
    print(f"arrays / python          = {m['arrays'] / m['python']:.5f}")
    print(f"EXRs identical: {same}; image {img.width}x{img.height}, {len(arrays)} arrays")


if __name__ == "__main__":
    main()
