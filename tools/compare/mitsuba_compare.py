"""Mitsuba 3's time to 1 % relative RMSE on the constant-density or the 64^3-grid-density sphere
of examples/sampling_convergence.rs, against the exact image that example wrote.

Run by tools/compare/mitsuba_compare.sh (which installs Mitsuba in its own venv); not part of CI.

    python tools/compare/mitsuba_compare.py VARIANT SIZE EXACT.f32 [GRID.vol]

With GRID.vol (the example's baked density, written as a Mitsuba `gridvolume` file) the medium
is `heterogeneous` with that grid as its density (`sigma_t` = 1.8 x the grid, `scale`), else
`homogeneous`. The grid's box goes into the volume's `to_world` (read from the file's header:
Mitsuba itself ignores a file's box unless `use_grid_bbox` is set); the example chose the box
so that Mitsuba's voxel centres, at (i + 0.5) / n of the box, fall on translucent's index points
(see `write_mitsuba_vol` in examples/support/mitsuba_vol.rs). The calibration below checks it: the mean of a 1024-spp render
against the exact image's mean. MITSUBA_THREADS=N limits Dr.Jit's thread pool.

The scene is the example's: a sphere of radius 1 with an index-matched boundary (`null` BSDF),
a homogeneous medium (sigma_t 1.8, albedo 1.5 / 1.8, HG g = 0.3), three point lights, a
36-degree camera at z = 4, a box pixel filter (`rfilter = box`, as translucent's pixels). The
volumetric path tracer's max_depth is the one whose converged mean matches the exact single
scattering (2 or 3, depending on whether the null boundary counts as a bounce; printed).
Renders at 1, 2, 4, ... spp (up to 2^23), times each `mi.render` after a warm-up render of the same spp
(the JIT compile is not counted), and interpolates the time to 1 % log-log; once a render
takes over 30 s (MITSUBA_MAX_RENDER_S) it extrapolates along the last two renders instead (and
says so).
"""
import math
import os
import struct
import sys
import time

import drjit as dr
import mitsuba as mi
import numpy as np

variant, size, exact_path = sys.argv[1], int(sys.argv[2]), sys.argv[3]
vol_path = sys.argv[4] if len(sys.argv) > 4 else None
max_render_s = float(os.environ.get("MITSUBA_MAX_RENDER_S", "30"))
if os.environ.get("MITSUBA_THREADS"):
    dr.set_thread_count(int(os.environ["MITSUBA_THREADS"]))
mi.set_variant(variant)
exact = np.fromfile(exact_path, dtype="<f4").astype(np.float64).reshape(size, size)

LIGHTS = [((-2.0, 2.0, 3.0), 10.0), (tuple(1.3 * c / math.sqrt(1 + 0.09 + 0.81) for c in (1.0, -0.3, 0.9)), 0.6),
          ((1.0, 1.0, -2.5), 20.0)]


def medium():
    phase = {"type": "hg", "g": 0.3}
    if vol_path is None:
        return {"type": "homogeneous", "sigma_t": 1.8, "albedo": 1.5 / 1.8, "phase": phase}
    with open(vol_path, "rb") as f:
        head = f.read(48)
    assert head[:4] == b"VOL\x03", "not a version-3 Mitsuba volume file"
    encoding, nx, ny, nz, channels = struct.unpack("<5i", head[4:24])
    assert encoding == 1 and channels == 1
    lo, hi = struct.unpack("<3f", head[24:36]), struct.unpack("<3f", head[36:48])
    box = mi.ScalarTransform4f().translate(list(lo)).scale([b - a for a, b in zip(lo, hi)])
    grid = {"type": "gridvolume", "filename": vol_path, "filter_type": "trilinear", "wrap_mode": "clamp",
            "to_world": box}
    return {"type": "heterogeneous", "sigma_t": grid, "scale": 1.8, "albedo": 1.5 / 1.8, "phase": phase}


def scene(spp, max_depth):
    d = {
        "type": "scene",
        "integrator": {"type": "volpath", "max_depth": max_depth, "rr_depth": 1000},
        "sensor": {
            "type": "perspective",
            "fov": 36.0,
            "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 4], target=[0, 0, 0], up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"},
                     "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": spp},
        },
        "sphere": {
            "type": "sphere", "center": [0, 0, 0], "radius": 1.0, "bsdf": {"type": "null"},
            "interior": medium(),
        },
    }
    for i, (p, intensity) in enumerate(LIGHTS):
        d[f"light{i}"] = {"type": "point", "position": list(p),
                          "intensity": {"type": "rgb", "value": [intensity] * 3}}
    return mi.load_dict(d)


def render(spp, max_depth, seed=0):
    img = np.array(mi.render(scene(spp, max_depth), seed=seed), dtype=np.float64)
    return img[:, :, 0]


def rel_rmse(img):
    return math.sqrt(((img - exact) ** 2).sum() / (exact ** 2).sum())


# Which max_depth is single scattering, and whether Mitsuba's image is mirrored relative to
# translucent's (its camera frame is left-handed).
best = None
for depth in (2, 3):
    img = render(64, depth)
    for flip in (False, True):
        e = rel_rmse(img[:, ::-1] if flip else img)
        print(f"calibration: max_depth {depth}, mirrored {flip}: mean ratio {img.mean() / exact.mean():.4f}, "
              f"rel. RMSE at 64 spp {100 * e:.2f} %")
        if best is None or e < best[0]:
            best = (e, depth, flip)
_, depth, flip = best
print(f"using max_depth {depth}, mirrored {flip}")
img = render(1024, depth, seed=1 << 20)
print(f"calibration: max_depth {depth}, 1024 spp: mean ratio {img.mean() / exact.mean():.4f}, "
      f"rel. RMSE {100 * rel_rmse(img[:, ::-1] if flip else img):.2f} %")
print("| configuration | spp | render s | rel. RMSE % |\n|---|---|---|---|")
prev = None
result = float("nan")
for k in range(24):
    spp = 1 << k
    render(spp, depth, seed=1)  # warm-up: JIT compile of this spp's kernels
    start = time.perf_counter()
    img = render(spp, depth, seed=2 + k)
    t = time.perf_counter() - start
    e = rel_rmse(img[:, ::-1] if flip else img)
    print(f"| mitsuba {variant} | {spp} | {t:.3f} | {100 * e:.3f} |")
    # Past MITSUBA_MAX_RENDER_S (default 30 s) a render, the time to 1 % is extrapolated along the last two renders' slope
    # (the error falls as 1 / sqrt(time) once the JIT cost is amortised; printed as such).
    if e <= 0.01 or (t > max_render_s and prev):
        if prev and prev[1] > e and t > prev[0]:
            b = math.log(e / prev[1]) / math.log(t / prev[0])
            result = prev[0] * (0.01 / prev[1]) ** (1 / b)
        else:
            result = t
        if e > 0.01:
            print(f"not reached at {spp} spp: extrapolated with slope {b:.3f} (-0.5 is 1 / sqrt(time))")
        break
    prev = (t, e)
print(f"mitsuba time to 1 %: {result:.3f} s")
