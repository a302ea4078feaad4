"""Full transport against Mitsuba 3 (issue 28): image means with their noise, and the time to
5 % and to 2 % relative RMSE, of Mitsuba's `volpath`, translucent's Monte Carlo reference and
translucent's fast path with its multiple-scattering cache, in one run. Not part of CI.

Run by tools/compare/mitsuba_full_transport.sh (which installs the pinned Mitsuba 3.9.1 in its
own venv, picks the llvm_ad_rgb or scalar_rgb variant and writes the grid scene's .vol):

    python tools/compare/mitsuba_full_transport.py VARIANT grid|dielectric SIZE WORK [GRID.vol]
        (env: REF_SPP, FAST_SPP, MITSUBA_TARGET_S, MITSUBA_THREADS, THREADS)

The scenes:

- `grid`: examples/sampling_convergence.rs's 64^3-grid sphere (radius 1, fbm density baked at
  `cache_resolution = 64`, sigma_t 1.8 x density, albedo 1.5 / 1.8, HG g = 0.3), index-matched
  (eta 1; Mitsuba: a `null` BSDF), three point lights, a 36-degree camera at z = 4. Mitsuba's
  medium is `heterogeneous` with the example's `grid.vol` (the very voxels translucent
  integrates; the box that puts Mitsuba's voxel centres on translucent's index points is read
  from the file's header, as tools/compare/mitsuba_compare.py does).
- `dielectric`: tests/integration/ms_cache.rs's sphere (radius 1, extinction 4, albedo 0.9,
  g 0.3) behind a smooth dielectric of eta 1.3, camera at z = 4, 35 degrees. Its two lights
  are **sphere lights** of radius 0.5 at the test's point lights' positions, radiance
  `I / (pi r^2)` (the point lights' intensity as seen from afar): Mitsuba's `volpath` cannot
  light a medium behind a smooth dielectric from a point light (its shadow rays stop at the
  boundary, and a point cannot be hit), so only lights a refracted path can hit work in both.
  translucent reaches them through its exact connection (`light_path = "exact"`, the default).
  The pixels whose `surface` layer (the lights' reflections off the outside, which Mitsuba's
  image holds too) is not zero in translucent's reference, grown by one pixel, are left out
  of every figure, so both sides compare the light that entered the medium.
- `cloud`: volumes/cloud_sky.toml (the VDB cloud, sigma_t 5 x density, albedo 0.99, g 0.2, the
  sun a directional light, the sky a constant environment light, its march and cache
  settings) at (1.5 SIZE) x SIZE pixels, without its colour grid (a constant albedo in both
  renderers). Its density goes to Mitsuba as a `.vol` (examples/export_mitsuba_vol.rs, the
  VDB's voxels as translucent builds them), the medium inside a `cube` of the file's box with
  a `null` BSDF.

Pixels kept: those of translucent's reference whose alpha `A` is not 0 in either seed (the
object's coverage; on the cloud, its opacity: the pixels that see only the sky, equal to it in
every renderer, are left out), less the dielectric's highlights above.

Mitsuba: `volpath`, `max_depth = -1` (unbounded), Russian roulette from depth 5 (its default),
the `independent` sampler, a box pixel filter; the channel mean of its RGB image. translucent:
`render --integrator reference` (full transport, `REF_SPP` samples) and the fast path with
`multiple_scattering = "cache"` (`FAST_SPP`; the cloud: `CLOUD_REF_SPP`, `CLOUD_FAST_SPP`),
on the spheres light caches at 48 voxels across (as the tests) and the multiple-scattering
cache at its defaults, caches baked first by `translucent bake` into a
fresh folder, timed (the fast path's bake: density, light caches and the multiple-scattering
cache); the channel mean of the beauty. Each renderer renders two seeds.

Figures (over the pixels kept, `a`, `b` the two seeds' images, `m = (a + b) / 2`):
- image mean of `m`, and its standard error `sqrt(sum (a - b)^2 / 4) / N` (pixels independent);
- the noise of one render, relative: `n = sqrt(sum (a - b)^2 / (2 sum m^2))`;
- the bias of one estimator against another, relative: `sqrt(max(0, e^2 - n1^2 / 2 - n2^2 / 2))`
  with `e^2 = sum (m1 - m2)^2 / sum m2^2` (the two-seed means' own noise taken off);
- time to a relative RMSE E: a Monte Carlo render's noise falls as 1 / sqrt(time), so an
  unbiased estimator takes `t (n / E)^2` (`t` its render time; extrapolated or interpolated
  from the one spp rendered, not rendered at E); the cache's time adds its bake and counts its
  bias against Mitsuba: `t_bake + t n^2 / (E^2 - bias^2)`, never where the bias is E or more.

Render times: translucent's own (`rendered ... in S s`: without the process start and the
scene and cache loads), Mitsuba's `mi.render` of the second seed (the first compiles the
kernels; the scene load is not timed either). Its spp is
chosen from a pilot render so that one render takes about MITSUBA_TARGET_S seconds (default 45;
a power of two). Orientation: Mitsuba's image is compared as is and mirrored left-right against
translucent's reference; the smaller difference is used (printed).
"""
import math
import os
import re
import struct
import subprocess
import sys
import time

import drjit as dr
import mitsuba as mi
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.path.join(ROOT, "target", "release", "translucent")
variant, which, size, work = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
vol_path = sys.argv[5] if len(sys.argv) > 5 else None
REF_SPP = int(os.environ.get("REF_SPP", "64"))
FAST_SPP = int(os.environ.get("FAST_SPP", "4"))
TARGET_S = float(os.environ.get("MITSUBA_TARGET_S", "45"))
THREADS = os.environ.get("THREADS")
# Dr.Jit's pool is set to MITSUBA_THREADS around each render only: with one thread, reading an
# EXR through mi.Bitmap deadlocks (measured: 3.9.1, llvm_ad_rgb).
RENDER_THREADS = int(os.environ["MITSUBA_THREADS"]) if os.environ.get("MITSUBA_THREADS") else None
DEFAULT_THREADS = dr.thread_count()
mi.set_variant(variant)

GRID_LIGHTS = [((-2.0, 2.0, 3.0), 10.0), (tuple(1.3 * c / math.sqrt(1 + 0.09 + 0.81) for c in (1.0, -0.3, 0.9)), 0.6),
               ((1.0, 1.0, -2.5), 20.0)]
DIEL_LIGHTS = [((3.0, 3.0, 3.0), 10.0), ((-3.0, 1.0, -2.0), 6.0)]
DIEL_RADIUS = 0.5
CLOUD_W = size * 3 // 2
SUN = ((-0.5, -0.7, -0.6), (16.0, 15.2, 13.8))
SKY = (0.16, 0.26, 0.48)
if which == "cloud":
    REF_SPP = int(os.environ.get("CLOUD_REF_SPP", "16"))
    FAST_SPP = int(os.environ.get("CLOUD_FAST_SPP", "4"))


# ---------------------------------------------------------------- translucent


def toml(seed, spp):
    if which == "cloud":
        return cloud_toml(seed, spp)
    if which == "grid":
        cam = f"position = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 36\nresolution = [{size}, {size}]\n"
        render = ("view_steps = 32\nshadow_steps = 32\nmin_transmittance = 0\ncache_resolution = 64\n"
                  "light_cache_resolution = 48\n")
        mat = ('sigma_s = [1.5, 1.5, 1.5]\nsigma_a = [0.3, 0.3, 0.3]\ng = 0.3\neta = 1.0\nroughness = 0\n'
               'density = { type = "fbm", octaves = 4, frequency = 1.5, seed = 7, offset = 0.6, scale = 1.0, '
               'min = 0.05, max = 1.5 }\n')
        lights = "".join(f'[[lights]]\ntype = "point"\nposition = [{p[0]}, {p[1]}, {p[2]}]\n'
                         f"intensity = [{i}, {i}, {i}]\n" for p, i in GRID_LIGHTS)
    else:
        cam = f"position = [0.0, 0.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 35\nresolution = [{size}, {size}]\n"
        render = "light_cache_resolution = 48\n"
        mat = "sigma_s = [3.6, 3.6, 3.6]\nsigma_a = [0.4, 0.4, 0.4]\ng = 0.3\neta = 1.3\nroughness = 0\n"
        lights = ""
        for p, i in DIEL_LIGHTS:
            rad = i / (math.pi * DIEL_RADIUS ** 2)
            lights += (f'[[lights]]\ntype = "sphere"\nposition = [{p[0]}, {p[1]}, {p[2]}]\nradius = {DIEL_RADIUS}\n'
                       f"radiance = [{rad}, {rad}, {rad}]\n")
    return (f"# Written by tools/compare/mitsuba_full_transport.py (issue 28)\n[camera]\n{cam}\n"
            f"[render]\nspp = {spp}\nseed = {seed}\n{render}\n"
            f'[materials.m]\ntype = "translucent"\n{mat}multiple_scattering = "cache"\n\n'
            f'[[objects]]\ntype = "sphere"\nradius = 1.0\nmaterial = "m"\n\n{lights}')


def cloud_toml(seed, spp):
    """volumes/cloud_sky.toml at (1.5 SIZE) x SIZE pixels, its colour grid left out (a constant
    albedo of 0.99: the density alone goes to Mitsuba), the VDB's path made absolute."""
    with open(os.path.join(ROOT, "volumes", "cloud_sky.toml")) as f:
        src = f.read()
    assert "resolution = [768, 512]" in src, "volumes/cloud_sky.toml's resolution line changed"
    src = src.replace("resolution = [768, 512]", f"resolution = [{CLOUD_W}, {size}]")
    src = src.replace("spp = 4\nseed = 1", f"spp = {spp}\nseed = {seed}")
    src = src.replace('path = "cloud.vdb"', f'path = "{os.path.join(ROOT, "volumes", "cloud.vdb")}"')
    src = "\n".join(line for line in src.splitlines() if not line.startswith("colour = "))
    assert f"seed = {seed}" in src and "colour = " not in src
    return src + "\n"


def scene_file(integ, seed, spp):
    path = os.path.join(work, f"{which}-{integ}-{seed}.toml")
    with open(path, "w") as f:
        f.write(toml(seed, spp))
    return path


def threads():
    return ["-j", THREADS] if THREADS else []


def run_timed(cmd):
    """Runs `cmd`; returns its wall time and its output."""
    start = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return time.perf_counter() - start, out.stdout + out.stderr


def translucent(integ, seed, spp):
    t = scene_file(integ, seed, spp)
    exr = t[:-5] + ".exr"
    cmd = [BIN, "render", t, "-o", exr, "--no-png", "-q"] + threads()
    if integ == "reference":
        cmd += ["--integrator", "reference"]
    wall, out = run_timed(cmd)
    # The renderer's own render time (without the process start, the scene and cache loads),
    # as Mitsuba's is timed without its scene load and kernel compile.
    took = float(re.search(r"rendered .* in ([0-9.]+) s", out).group(1))
    layers = dict(mi.Bitmap(exr).split())
    root = np.array(layers["<root>"], dtype=np.float64)
    beauty, alpha = root[..., :3].mean(2), root[..., 3]
    surface = np.array(layers["surface"], dtype=np.float64).mean(2) if "surface" in layers else 0 * beauty
    return beauty, surface, took, wall, alpha


# ---------------------------------------------------------------- Mitsuba


def mitsuba_medium():
    phase = {"type": "hg", "g": 0.3}
    if which == "dielectric":
        return {"type": "homogeneous", "sigma_t": 4.0, "albedo": 0.9, "phase": phase}
    return grid_medium(1.8 if which == "grid" else 5.0, 1.5 / 1.8 if which == "grid" else 0.99,
                       phase if which == "grid" else {"type": "hg", "g": 0.2})


def vol_box():
    """The .vol file's box (min, max), from its header."""
    with open(vol_path, "rb") as f:
        head = f.read(48)
    assert head[:4] == b"VOL\x03", "not a version-3 Mitsuba volume file"
    encoding, _, _, _, channels = struct.unpack("<5i", head[4:24])
    assert encoding == 1 and channels == 1
    return struct.unpack("<3f", head[24:36]), struct.unpack("<3f", head[36:48])


def grid_medium(scale, albedo, phase):
    lo, hi = vol_box()
    box = mi.ScalarTransform4f().translate(list(lo)).scale([b - a for a, b in zip(lo, hi)])
    grid = {"type": "gridvolume", "filename": vol_path, "filter_type": "trilinear", "wrap_mode": "clamp",
            "to_world": box}
    return {"type": "heterogeneous", "sigma_t": grid, "scale": scale, "albedo": albedo, "phase": phase}


def cloud_scene(spp):
    """The cloud: its medium in a `cube` of the .vol's box with a `null` BSDF (translucent's
    volume box lies inside it, and the density is 0 between the two), the sun a `directional`
    emitter, the sky a `constant` one."""
    lo, hi = vol_box()
    centre = [(a + b) / 2 for a, b in zip(lo, hi)]
    half = [(b - a) / 2 for a, b in zip(lo, hi)]
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": "volpath", "max_depth": -1},
        "sensor": {
            "type": "perspective", "fov": 24.0, "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0.4, 6], target=[0, 0, 0], up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": CLOUD_W, "height": size, "rfilter": {"type": "box"},
                     "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": spp},
        },
        "box": {"type": "cube", "to_world": mi.ScalarTransform4f().translate(centre).scale(half),
                "bsdf": {"type": "null"}, "interior": mitsuba_medium()},
        "sun": {"type": "directional", "direction": list(SUN[0]), "irradiance": {"type": "rgb", "value": list(SUN[1])}},
        "sky": {"type": "constant", "radiance": {"type": "rgb", "value": list(SKY)}},
    })


def mitsuba_scene(spp):
    if which == "cloud":
        return cloud_scene(spp)
    fov = 36.0 if which == "grid" else 35.0
    bsdf = {"type": "null"} if which == "grid" else {"type": "dielectric", "int_ior": 1.3, "ext_ior": 1.0}
    d = {
        "type": "scene",
        "integrator": {"type": "volpath", "max_depth": -1},
        "sensor": {
            "type": "perspective", "fov": fov, "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 4], target=[0, 0, 0], up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"},
                     "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": spp},
        },
        "sphere": {"type": "sphere", "center": [0, 0, 0], "radius": 1.0, "bsdf": bsdf, "interior": mitsuba_medium()},
    }
    if which == "grid":
        for k, (p, i) in enumerate(GRID_LIGHTS):
            d[f"light{k}"] = {"type": "point", "position": list(p), "intensity": {"type": "rgb", "value": [i] * 3}}
    else:
        for k, (p, i) in enumerate(DIEL_LIGHTS):
            rad = i / (math.pi * DIEL_RADIUS ** 2)
            d[f"light{k}"] = {"type": "sphere", "center": list(p), "radius": DIEL_RADIUS,
                              "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [rad] * 3}}}
    return mi.load_dict(d)


def mitsuba(spp, seed):
    scene = mitsuba_scene(spp)
    if RENDER_THREADS:
        dr.set_thread_count(RENDER_THREADS)
    start = time.perf_counter()
    img = mi.render(scene, seed=seed)
    dr.eval(img)
    took = time.perf_counter() - start
    img = np.array(img, dtype=np.float64)
    dr.set_thread_count(DEFAULT_THREADS)
    return img.mean(2), took


# ---------------------------------------------------------------- figures


def stats(a, b, keep):
    m = (a + b) / 2
    d2 = ((a - b)[keep] ** 2).sum()
    mean = m[keep].mean()
    se = math.sqrt(d2 / 4) / keep.sum() / mean
    noise = math.sqrt(d2 / (2 * (m[keep] ** 2).sum()))
    return m, mean, se, noise


def bias(m1, n1, m2, n2, keep):
    e2 = ((m1 - m2)[keep] ** 2).sum() / (m2[keep] ** 2).sum()
    return math.sqrt(max(0.0, e2 - n1 ** 2 / 2 - n2 ** 2 / 2)), math.sqrt(e2)


def main():
    os.environ["TRANSLUCENT_CACHE_DIR"] = os.path.join(work, f"cache-{which}")
    print(f"scene {which}, {size}x{size}, threads {THREADS or 'all'}, mitsuba {variant}", flush=True)
    # The fast path's caches (density, light caches, multiple-scattering cache), timed.
    t_bake = run_timed([BIN, "bake", scene_file("fast", 1, FAST_SPP), "-q"] + threads())[0]
    res = {}
    for integ, spp in (("reference", REF_SPP), ("fast", FAST_SPP)):
        runs = [translucent(integ, seed, spp) for seed in (1, 2)]
        res[integ] = (runs[0][0], runs[1][0], max(1e-3, (runs[0][2] + runs[1][2]) / 2), spp)
        if integ == "reference":
            surface = runs[0][1] + runs[1][1]
            alpha = np.maximum(runs[0][4], runs[1][4])
        print(f"translucent {integ}, {spp} spp: rendered in {runs[0][2]:.3f} s and {runs[1][2]:.3f} s "
              f"(process wall {runs[0][3]:.2f} s and {runs[1][3]:.2f} s)", flush=True)
    # Mitsuba: a pilot (compiles, then times) picks the spp of about TARGET_S per render.
    pilot = 16
    mitsuba(pilot, 0)
    _, t_pilot = mitsuba(pilot, 1)
    spp = 1 << max(4, min(20, round(math.log2(max(1.0, TARGET_S / t_pilot * pilot)))))
    print(f"mitsuba pilot: {pilot} spp in {t_pilot:.2f} s: {spp} spp per render", flush=True)
    m1, t1 = mitsuba(spp, 1 << 20)
    m2, t2 = mitsuba(spp, 2 << 20)
    print(f"mitsuba, {spp} spp: {t1:.2f} s (compiles) and {t2:.2f} s", flush=True)
    # Pixels kept: the object's (any renderer's light), less the highlights and their neighbours.
    ref_m = (res["reference"][0] + res["reference"][1]) / 2
    flip_err = [((np.fliplr(m1) if f else m1) - ref_m) ** 2 for f in (False, True)]
    flip = bool(flip_err[1].sum() < flip_err[0].sum())
    print(f"mitsuba mirrored: {flip} (squared difference to the reference {flip_err[0].sum():.4g} as is, "
          f"{flip_err[1].sum():.4g} mirrored)")
    if flip:
        m1, m2 = np.fliplr(m1), np.fliplr(m2)
    hot = surface > 0
    grown = hot.copy()
    for axis in (0, 1):
        for s in (-1, 1):
            grown |= np.roll(hot, s, axis)
    # (Not "differs from the background": Mitsuba's sky pixels differ from the sky's value by
    # float rounding.)
    lit = alpha > 0
    keep = lit & ~grown
    print(f"pixels kept: {keep.sum()} of {keep.size} ({grown.sum()} left out for highlights)")
    res["mitsuba"] = (m1, m2, t2, spp)
    fig = {}
    print(f"\n| {which}, {size}x{size} | spp | s per render | image mean | its std. error | noise per render |")
    print("|---|---|---|---|---|---|")
    for name in ("mitsuba", "reference", "fast"):
        a, b, t, s = res[name]
        m, mean, se, noise = stats(a, b, keep)
        fig[name] = (m, noise, t)
        print(f"| {name} | {s} | {t:.2f} | {mean:.6f} | {100 * se:.2f} % | {100 * noise:.2f} % |")
    mm = stats(*res["mitsuba"][:2], keep)[1]
    for name in ("reference", "fast"):
        mean, se = stats(*res[name][:2], keep)[1:3]
        se_m = stats(*res["mitsuba"][:2], keep)[2]
        z = (mean / mm - 1) / math.sqrt(se ** 2 + se_m ** 2)
        print(f"{name} / mitsuba: image mean ratio {mean / mm:.4f} ({z:+.2f} standard errors)")
    b_ref, e_ref = bias(fig["reference"][0], fig["reference"][1], fig["mitsuba"][0], fig["mitsuba"][1], keep)
    b_fm, e_fm = bias(fig["fast"][0], fig["fast"][1], fig["mitsuba"][0], fig["mitsuba"][1], keep)
    b_fr, e_fr = bias(fig["fast"][0], fig["fast"][1], fig["reference"][0], fig["reference"][1], keep)
    print(f"bias per pixel beyond the noise: reference vs mitsuba {100 * b_ref:.2f} % (RMS difference of the "
          f"two-seed means {100 * e_ref:.2f} %); cache vs mitsuba {100 * b_fm:.2f} % ({100 * e_fm:.2f} %); "
          f"cache vs reference {100 * b_fr:.2f} % ({100 * e_fr:.2f} %)")
    # The same on 8 x 8-pixel block means (the pixels kept only, weighted by their count): a
    # smooth bias stays, the noise falls, so fireflies or heavy tails in one estimator show up
    # as a per-pixel bias that the blocks do not keep.
    def blocked(name):
        a, b = res[name][0], res[name][1]
        h, w = (a.shape[0] // 8) * 8, (a.shape[1] // 8) * 8

        def blk(x):
            return x[:h, :w].reshape(h // 8, 8, w // 8, 8).sum((1, 3))

        k = blk(keep.astype(float))
        ok = k >= 32
        ab, bb = blk(np.where(keep, a, 0))[ok] / k[ok], blk(np.where(keep, b, 0))[ok] / k[ok]
        m = (ab + bb) / 2
        return m, math.sqrt(((ab - bb) ** 2).sum() / (2 * (m ** 2).sum()))

    bm, br, bf = blocked("mitsuba"), blocked("reference"), blocked("fast")
    everything = np.ones(bm[0].shape, dtype=bool)
    print(f"on 8x8 blocks (at least half kept): noise per render mitsuba {100 * bm[1]:.2f} %, reference "
          f"{100 * br[1]:.2f} %, cache {100 * bf[1]:.2f} %; bias beyond the noise: reference vs mitsuba "
          f"{100 * bias(br[0], br[1], bm[0], bm[1], everything)[0]:.2f} %, cache vs mitsuba "
          f"{100 * bias(bf[0], bf[1], bm[0], bm[1], everything)[0]:.2f} %, cache vs reference "
          f"{100 * bias(bf[0], bf[1], br[0], br[1], everything)[0]:.2f} %")
    print(f"fast path's bake (density, light caches, multiple-scattering cache): {t_bake:.2f} s")
    print(f"\n| {which}: time to | mitsuba | reference | fast + cache | reference / mitsuba speed-up "
          "| fast / mitsuba | fast / reference | fast, per frame after the bake | its speed-up over mitsuba |")
    print("|---|---|---|---|---|---|---|---|---|")
    for e in (0.05, 0.02):
        tm = fig["mitsuba"][2] * (fig["mitsuba"][1] / e) ** 2
        tr = fig["reference"][2] * (fig["reference"][1] / e) ** 2
        if b_fm >= e:
            tf, tf_s, tp, tp_s = math.inf, f"never (bias {100 * b_fm:.2f} %)", math.inf, "never"
        else:
            tp = fig["fast"][2] * fig["fast"][1] ** 2 / (e ** 2 - b_fm ** 2)
            tf = t_bake + tp
            tf_s, tp_s = f"{tf:.2f} s", f"{tp:.3f} s"
        print(f"| {100 * e:.0f} % | {tm:.1f} s | {tr:.2f} s | {tf_s} | {tm / tr:.1f}x | {tm / tf:.1f}x "
              f"| {tr / tf:.1f}x | {tp_s} | {tm / tp:.0f}x |")


if __name__ == "__main__":
    main()
