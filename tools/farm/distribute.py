#!/usr/bin/env python3
"""Render a scene's frames and tiles on a Dask distributed cluster, then merge the tiles.

    tools/farm/distribute.py SCENE.toml --frames 1-240 --tiles 4 --scheduler ADDRESS|local
        [-o OUT/render.####.exr] [--cache-dir DIR] [--workers N] [--threads T] [--retries R]
        [--png] [--keep-tiles] [--skip-bake] [--binary PATH] [--log-dir DIR] [--summary FILE]
        [--tls-ca-file CA --tls-cert CERT --tls-key KEY] [-- RENDER_ARGS...]

The stages (docs/farm.md):
  1. `bake`: `translucent bake SCENE -o CACHE_DIR`, once: every density, colour and light
     cache, content-keyed files in one folder on storage the workers share.
  2. `tile-F-I` for every frame F and tile I, submitted once the bake has finished:
     `translucent render SCENE --frame F --tile I/N --cache CACHE_DIR --light-cache CACHE_DIR
     -o TILE.exr ...`, which loads the baked caches and bakes nothing.
  3. `merge-F` per frame, submitted once its tiles have finished: `translucent merge TILES -o
     FRAME.exr`; the driver then removes the tiles. With --tiles 1 the render writes the frame.
The stages pass files on shared storage, never task results: the driver waits for a stage's
tasks and submits the next ones without Dask dependencies, and releases every task as soon as
it has finished. So a worker that dies loses nothing another task needs, and Dask never runs a
finished task again (a dependency whose result died with its worker, or a result a client
still holds, is recomputed: that re-ran the bake). Every task runs the translucent binary with
an argument list (never a shell string), is retried up to --retries times when it fails (Dask's
`retries=`); a task running on a worker that dies is rescheduled by the scheduler (up to
`distributed.scheduler.allowed-failures` times); every task writes its file atomically
(translucent writes a temporary name and renames it), so a killed task leaves no partial
image. Progress: one line per finished task on standard error.

`--scheduler local` starts a LocalCluster on this machine, listening on 127.0.0.1 only;
`--scheduler tcp://HOST:PORT` or `tls://HOST:PORT` joins a running scheduler (with TLS given
by --tls-* or by Dask's configuration, `distributed.comm.tls`). RENDER_ARGS after `--` go to
every `translucent render` (e.g. `-- --size 640x360 --spp 16 --reproducible`); they must not
change the caches' keys (no --cache-resolution; bake with the scene's settings).
"""

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path


def parse_frames(spec):
    """`1-240`, `1-240:2` (every second), `7`, or a comma list of those, in order, unique."""
    frames = []
    for part in spec.split(","):
        part = part.strip()
        step = 1
        if ":" in part:
            part, s = part.split(":", 1)
            step = int(s)
            if step < 1:
                raise ValueError(f"frame step must be at least 1 in {spec!r}")
        if "-" in part[1:]:
            cut = part.index("-", 1)
            a, b = int(part[:cut]), int(part[cut + 1:])
            if b < a:
                raise ValueError(f"frame range {part!r} runs backwards")
            frames.extend(range(a, b + 1, step))
        else:
            frames.append(int(part))
    seen = set()
    return [f for f in frames if not (f in seen or seen.add(f))]


def expand_frame(path, frame):
    """The frame pattern of `render -o` (src/cli/frame_pattern.rs): the last run of `#` in the
    file name, zero-padded to its length; a name without one gets `.####` before its suffix."""
    p = Path(path)
    name = p.name
    end = name.rfind("#")
    if end < 0:
        return str(p.with_name(f"{p.stem}.{frame:04d}{p.suffix}"))
    end += 1
    start = end
    while start > 0 and name[start - 1] == "#":
        start -= 1
    return str(p.with_name(f"{name[:start]}{frame:0{end - start}d}{name[end:]}"))


def run_binary(args, log_path):
    """Runs `args` (a list), appends its output to `log_path`, raises on failure (so Dask
    retries the task)."""
    start = time.time()
    proc = subprocess.run(args, stdin=subprocess.DEVNULL, capture_output=True, text=True)
    with open(log_path, "a", encoding="utf-8") as log:
        log.write(f"$ {args!r}\n{proc.stdout}{proc.stderr}exit {proc.returncode} after {time.time() - start:.2f} s\n")
    if proc.returncode != 0:
        raise RuntimeError(f"{args[0]} {args[1]} exited {proc.returncode}: {proc.stderr.strip()[-2000:]}")
    return proc.stderr


def bake_task(binary, scene, cache_dir, threads, log_dir):
    os.makedirs(cache_dir, exist_ok=True)
    args = [binary, "bake", scene, "-o", cache_dir, "-q"]
    if threads:
        args += ["-j", str(threads)]
    run_binary(args, os.path.join(log_dir, "bake.log"))


def render_task(binary, scene, frame, tile, tiles, out, cache_dir, threads, png, render_args, log_dir):
    args = [binary, "render", scene, "--frame", str(frame), "-o", out, "-q",
            "--cache", cache_dir, "--light-cache", cache_dir]
    if tiles > 1:
        args += ["--tile", f"{tile}/{tiles}"]
    if not png:
        args.append("--no-png")
    if threads:
        args += ["-j", str(threads)]
    args += list(render_args)
    run_binary(args, os.path.join(log_dir, f"render-{frame}-{tile}.log"))


def merge_task(binary, out, png, log_dir, tile_paths):
    """Merges the tiles; they stay (the driver removes them once the merge has finished), so a
    merge that runs again, on another worker, still finds them."""
    args = [binary, "merge", *tile_paths, "-o", out]
    if not png:
        args.append("--no-png")
    run_binary(args, os.path.join(log_dir, f"merge-{Path(out).name}.log"))


def security_of(opts):
    if not (opts.tls_ca_file or opts.tls_cert or opts.tls_key):
        return None
    from distributed.security import Security
    return Security(tls_ca_file=opts.tls_ca_file, tls_client_cert=opts.tls_cert,
                    tls_client_key=opts.tls_key, require_encryption=True)


def main(argv):
    render_args = []
    if "--" in argv:
        cut = argv.index("--")
        argv, render_args = argv[:cut], argv[cut + 1:]
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--frames", default="1", help="e.g. 1-240, 1-240:2, 1,5,9 (default 1)")
    ap.add_argument("--tiles", type=int, default=1, help="row bands per frame (render --tile I/N)")
    ap.add_argument("--scheduler", required=True, help="'local' or a scheduler address (tcp:// or tls://)")
    ap.add_argument("-o", "--output", default="render.####.exr", help="frame pattern (# run: zero-padded frame)")
    ap.add_argument("--cache-dir", default=None, help="shared cache folder (default: $TRANSLUCENT_CACHE_DIR or ./translucent-cache)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes of a local cluster")
    ap.add_argument("--threads", type=int, default=0, help="render threads per task (default: all cores / workers locally, all cores remotely)")
    ap.add_argument("--retries", type=int, default=3, help="retries of a failed task")
    ap.add_argument("--png", action="store_true", help="write a PNG beside every frame")
    ap.add_argument("--skip-bake", action="store_true",
                    help="the cache folder is already baked for this scene: no bake task")
    ap.add_argument("--keep-tiles", action="store_true")
    ap.add_argument("--binary", default=None, help="translucent binary (default: target/release/translucent)")
    ap.add_argument("--log-dir", default=None, help="task logs (default: OUTPUT's folder/farm-logs)")
    ap.add_argument("--summary", default=None, help="write a JSON summary of the run here")
    ap.add_argument("--tls-ca-file")
    ap.add_argument("--tls-cert")
    ap.add_argument("--tls-key")
    opts = ap.parse_args(argv)

    from distributed import Client, LocalCluster, as_completed

    root = Path(__file__).resolve().parents[2]
    binary = str(Path(opts.binary or root / "target" / "release" / "translucent").resolve())
    scene = str(Path(opts.scene).resolve())
    frames = parse_frames(opts.frames)
    if opts.tiles < 1:
        ap.error("--tiles must be at least 1")
    cache_dir = str(Path(opts.cache_dir or os.environ.get("TRANSLUCENT_CACHE_DIR") or "translucent-cache").resolve())
    out_pattern = str(Path(opts.output).resolve())
    out_dir = Path(out_pattern).parent
    log_dir = str(Path(opts.log_dir).resolve() if opts.log_dir else out_dir / "farm-logs")
    tile_dir = out_dir / "tiles"
    for d in (out_dir, Path(log_dir)) + ((tile_dir,) if opts.tiles > 1 else ()):
        d.mkdir(parents=True, exist_ok=True)

    threads = opts.threads
    cluster = None
    if opts.scheduler == "local":
        if not threads:
            threads = max(1, (os.cpu_count() or 1) // opts.workers)
        # Loopback only: nothing off this machine can reach the scheduler or the workers.
        cluster = LocalCluster(n_workers=opts.workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None, scheduler_port=0)
        client = Client(cluster)
    else:
        client = Client(opts.scheduler, security=security_of(opts))

    start = time.time()
    try:
        finals = [expand_frame(out_pattern, f) for f in frames]
        tile_paths = {f: [str(tile_dir / f"{Path(final).stem}.tile{i}of{opts.tiles}.exr") for i in range(opts.tiles)]
                      for f, final in zip(frames, finals)}
        total = (0 if opts.skip_bake else 1) + len(frames) * (opts.tiles + 1 if opts.tiles > 1 else 1)
        done = 0
        tiles_left = {f: opts.tiles for f in frames}
        frame_of = {}  # tile or merge key -> its frame

        def submit_renders():
            futs = []
            for f, final in zip(frames, finals):
                if opts.tiles == 1:
                    futs.append(client.submit(render_task, binary, scene, f, 0, 1, final, cache_dir, threads,
                                              opts.png, render_args, log_dir,
                                              key=f"render-{f}", retries=opts.retries, pure=False))
                    continue
                for i, tile_out in enumerate(tile_paths[f]):
                    frame_of[f"tile-{f}-{i}"] = f
                    futs.append(client.submit(render_task, binary, scene, f, i, opts.tiles, tile_out, cache_dir,
                                              threads, False, render_args, log_dir,
                                              key=f"tile-{f}-{i}", retries=opts.retries, pure=False))
            return futs

        if opts.skip_bake:
            running = as_completed(submit_renders())
        else:
            running = as_completed([client.submit(bake_task, binary, scene, cache_dir, threads, log_dir,
                                                  key="bake", retries=opts.retries, pure=False)])
        for fut in running:
            key = fut.key
            if fut.status == "error":
                raise fut.exception()  # the task's error once its retries are spent
            if fut.status == "cancelled":
                raise RuntimeError(f"{key} was cancelled")
            # "finished", or "lost" when its (unused) result died with its worker since.
            # Nothing is read from the finished task (its files are on shared storage), and
            # releasing it at once means Dask never runs it again if its worker dies.
            fut.release()
            done += 1
            print(f"[{done}/{total}] {key} done, {time.time() - start:.1f} s", file=sys.stderr, flush=True)
            if key == "bake":
                running.update(submit_renders())
            elif key.startswith("tile-"):
                f = frame_of[key]
                tiles_left[f] -= 1
                if tiles_left[f] == 0:
                    final = finals[frames.index(f)]
                    frame_of[f"merge-{f}"] = f
                    running.add(client.submit(merge_task, binary, final, opts.png, log_dir, tile_paths[f],
                                              key=f"merge-{f}", retries=opts.retries, pure=False))
            elif key.startswith("merge-") and not opts.keep_tiles:
                for t in tile_paths[frame_of[key]]:
                    try:
                        os.remove(t)
                    except FileNotFoundError:
                        pass
        elapsed = time.time() - start
        print(f"rendered {len(frames)} frames x {opts.tiles} tiles in {elapsed:.2f} s -> "
              f"{finals[0]}{' ...' if len(finals) > 1 else ''}", file=sys.stderr)
        if opts.summary:
            Path(opts.summary).write_text(json.dumps({
                "frames": frames, "tiles": opts.tiles, "outputs": finals, "cache_dir": cache_dir,
                "log_dir": log_dir, "seconds": elapsed,
                "workers": len(client.scheduler_info()["workers"]),
            }, indent=1))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
