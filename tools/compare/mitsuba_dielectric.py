"""Single scattering behind a dielectric boundary: translucent's `single` layer against an
independent, physically exact estimate computed with Mitsuba 3 (issue 22). Not part of CI.

Run by tools/compare/mitsuba_dielectric.sh (which installs the pinned Mitsuba 3.9.1 in its own venv
and picks the llvm_ad_rgb or scalar_rgb variant):

    python tools/compare/mitsuba_dielectric.py VARIANT [--shape sphere|torus] [--eta 1.3]
        [--roughness 0] [--translucent-roughness R] [--light spheres|rect|env] [--size 96] [--spp 16384] [--passes 8]
        [--translucent-spp 16] [--reference-spp 256] [--light-path straight|refracted|exact]
        [--mitsuba-term direct|refractions|all] [--reuse] [--out DIR]

The scene (one per run): a homogeneous medium (sigma_t 4, albedo 0.8, HG g = 0.3, grey), a
sphere of radius 1 at the origin or the torus of tools/assets/make_obj.py (R = 1, r = 0.4) turned
-60 degrees about x (the OBJ this tool writes, vertices already placed, so both renderers read
the same triangles; flat facets in both: translucent `smooth = false`, Mitsuba
`face_normals = true`), behind a boundary of index `--eta` (smooth dielectric; `--roughness`
> 0 gives Mitsuba a `roughdielectric` of GGX alpha = roughness^2, see below). Lights, one kind
per run: three sphere lights, a one-sided rectangle above, or a lat-long environment map this
tool writes (smooth, 64 x 32). Camera: a pinhole at z = 4.5 looking at the origin, 36 degrees
vertical, box pixel filter.

## The Mitsuba estimate: exactly one scattering event, no light connection

Mitsuba's `volpath` reaches a light behind a smooth dielectric only by refracting out and
hitting it, so it is exact, but its `max_depth` counts boundary events and scattering events
alike: it cannot keep "exactly one scattering event in the medium". So this tool traces its own
paths, wavefront style, on Mitsuba's API (`Scene.ray_intersect`, the `dielectric` /
`roughdielectric` BSDF's `sample` in radiance mode, the `hg` phase function's `sample`, the
`area` emitters' `eval`), one Python loop iteration per path vertex over all lanes at once:

1. camera rays exactly as translucent's `src/camera.rs` (raster (0, 0) top left, vertical fov,
   a uniform position in the pixel: the box filter), so no orientation or fov convention can
   differ;
2. at the boundary, the BSDF is sampled (reflection or refraction with probability `F`,
   weight including the `1 / eta^2` radiance scaling). Before the scattering event a
   reflection off the outside kills the path (that light is translucent's `surface` layer);
   refractions and internal reflections count as boundary events, and a path is kept while
   its camera side has at most translucent's `max_depth` (4) of them;
3. inside, before the scattering event, an analog free flight (`t = -ln(1 - u) / sigma_t`);
   if it ends before the boundary the path scatters there (weight `albedo`), samples HG for its
   new direction and is marked scattered; otherwise it reaches the boundary (weight 1);
4. after the scattering event no second one is allowed: a segment inside is weighted by its
   transmittance `exp(-sigma_t t)` (the probability of not scattering, which is what the
   single-scattering term keeps), and boundaries are sampled as in 2;
5. the path ends where it hits a light (the area emitter's radiance, counted only after the
   scattering event; a camera ray that sees a light directly counts nothing), or leaves the
   scene (the environment map, looked up with translucent's documented lat-long convention,
   docs/scene-format.md, bilinear between texel centres; black for the other light kinds).

No step makes a light connection, so nothing in it shares translucent's light model; the
highlights never enter (a path with no scattering event counts nothing). The light side is
split by what happens after the scattering event, each kept as its own image:

- `direct`: exactly one boundary event, the refraction out, then the light (what a light
  connection through one boundary point computes, the issue's exact connection);
- `refractions`: any number of refractions and no reflection (leaving and re-entering the
  torus's other tube counts here);
- `all`: reflections too (internal reflections inside the boundary before the light leaves,
  reflections off the outside of the other tube), up to 8 light-side events.

The comparison uses `refractions` unless `--mitsuba-term` names another: on the sphere it is
`direct` (a convex shape is left once); on the torus it is the exact answer of a connection
that refracts at each crossing (and at eta 1 translucent's straight connection through the
other tube is exactly it). The image means of all three are printed.

Mitsuba's passes are kept in `--out` (`mitsuba-*.npz`, named by the scene, size, spp, passes
and variant) and reused by later runs of the same scene, so translucent's options (its
`--light-path`, spp) can be compared against one Mitsuba render; `--reuse` also takes
translucent's EXRs already there (to compare them with another `--mitsuba-term`).

Noise: the `--spp` samples per pixel are split into `--passes` independent passes (seeds
differ); per 8 x 8 block the standard error of Mitsuba's mean is the passes' standard
deviation / sqrt(passes), printed as a relative figure (median and RMS over the blocks).

## Comparisons

translucent renders the same scene (its TOML is written beside the images) with the release
binary (`--light-cache off`: the fast path's marched connection, not a light cache's
approximation of it), with the fast integrator (`--translucent-spp` samples) and with
`--integrator reference --max-scatter 1` (`--reference-spp`), two seeds each, and the `single.R/G/B` layer (channel mean: the scene is
grey except the environment map, and both sides average the channels alike) is compared with
Mitsuba's: the image mean ratio (translucent / Mitsuba), the 5th and 95th percentiles of the
8 x 8-block ratios and the blocks' relative RMS (`sqrt(mean((t_b / m_b - 1)^2))`), over the
blocks whose coverage (translucent's `A`) is at least half and whose Mitsuba value is at least
a tenth of the silhouette's mean (the torus's hole and the dark rims are left out). The noise
floor of that RMS is printed beside it: Mitsuba's relative standard error per block (above)
combined with translucent's, which is estimated in the same way from two renders of different
seeds.

Roughness: translucent transmits through a rough boundary (`roughness > 0`, `eta != 1`) by the
GGX rough dielectric, on the camera side (a sampled microfacet normal) and the light side (the
rough connection, src/integrator/rough_connection.rs), the model of Mitsuba's `roughdielectric`
(GGX, alpha = roughness^2). Before issue 22's rough boundaries it transmitted as a smooth
dielectric at any roughness (its `single` layer did not depend on roughness);
`--translucent-roughness 0` renders translucent's smooth boundary against Mitsuba's rough one,
the figure of that model (translucent's `name` then ends in `-tr0.0`; Mitsuba's passes are
shared).

Units: both renderers take radiance in W/(sr square unit) for sphere and rectangle lights and
the environment map; the sphere light is an `area` emitter on a `sphere` shape, the rectangle
one on a `rectangle` shape whose `to_world` maps its [-1, 1]^2 to translucent's
`position + s edge_u + t edge_v` and its normal to `edge_u x edge_v` (one-sided in both).
MITSUBA_THREADS=N limits Dr.Jit's thread pool.
"""
import argparse
import math
import os
import subprocess
import sys
import time

import drjit as dr
import mitsuba as mi
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SIGMA_T, ALBEDO, G = 4.0, 0.8, 0.3
# The camera: 36 degrees vertical, looking at the origin from z = 4 (sphere) or 5 (torus).
CAMERA = dict(position=(0.0, 0.0, 4.0), look_at=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov=36.0)
CAMERA_Z = {"sphere": 4.0, "torus": 5.0, "torus-smooth": 5.0}
MAX_DEPTH = 4  # translucent's default [render] max_depth: boundary events on the camera side
LIGHT_EVENTS = 8  # boundary events allowed after the scattering event (the `all` term)
SPHERE_LIGHTS = [((-2.5, 2.5, 2.5), 0.6, 6.0), ((2.8, -0.5, 1.5), 0.5, 3.0), ((1.0, 1.5, -3.0), 0.6, 8.0)]
RECT = dict(position=(0.0, 3.0, 1.5), edge_u=(3.0, 0.0, 0.0), edge_v=(0.0, -1.0, 2.0), radiance=2.0)
TERMS = ("direct", "refractions", "all")


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("variant")
    p.add_argument("--shape", choices=("sphere", "torus", "torus-smooth"), default="sphere")
    p.add_argument("--eta", type=float, default=1.3)
    p.add_argument("--roughness", type=float, default=0.0)
    p.add_argument("--translucent-roughness", type=float, default=None,
                   help="translucent's roughness, if not --roughness (0: a smooth boundary against Mitsuba's rough one)")
    p.add_argument("--light", choices=("spheres", "rect", "env"), default="spheres")
    p.add_argument("--size", type=int, default=96)
    p.add_argument("--spp", type=int, default=16384, help="Mitsuba samples per pixel, all passes")
    p.add_argument("--passes", type=int, default=8)
    p.add_argument("--translucent-spp", type=int, default=16, help="per render of the fast integrator")
    p.add_argument("--reference-spp", type=int, default=256, help="per render of the reference")
    p.add_argument("--light-path", default=None, help="translucent's [render] light_path (default: its own)")
    p.add_argument("--mitsuba-term", choices=TERMS, default="refractions")
    p.add_argument("--out", default=os.path.join(ROOT, "target", "mitsuba-dielectric"))
    p.add_argument("--lanes", type=int, default=1 << 20, help="paths traced at once")
    p.add_argument("--reuse", action="store_true",
                   help="use translucent's EXRs already in --out (same scene and options) instead of rendering")
    return p.parse_args()


# ---------------------------------------------------------------- scene files


def torus_obj(path, smooth):
    """tools/assets/make_obj.py's torus (R = 1, r = 0.4, 96 x 48), turned -60 degrees about x; with
    `smooth`, area-weighted vertex normals as `vn` (what translucent's `smooth = true` computes,
    written so that both renderers read the same ones)."""
    sys.path.insert(0, os.path.join(ROOT, "tools", "assets"))
    from make_obj import torus

    v, f = torus()
    c, s = math.cos(math.radians(-60.0)), math.sin(math.radians(-60.0))
    pts = np.array([(x, c * y - s * z, s * y + c * z) for x, y, z in v])
    tri = np.array(f)
    normals = np.zeros_like(pts)
    face_n = np.cross(pts[tri[:, 1]] - pts[tri[:, 0]], pts[tri[:, 2]] - pts[tri[:, 0]])  # 2 x area
    for k in range(3):
        np.add.at(normals, tri[:, k], face_n)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    with open(path, "w") as out:
        out.write("# tools/assets/make_obj.py torus turned -60 degrees about x (tools/compare/mitsuba_dielectric.py)\n")
        for x, y, z in pts:
            out.write(f"v {x:.7f} {y:.7f} {z:.7f}\n")
        if smooth:
            for x, y, z in normals:
                out.write(f"vn {x:.7f} {y:.7f} {z:.7f}\n")
        for a, b, d in tri + 1:
            out.write(f"f {a}//{a} {b}//{b} {d}//{d}\n" if smooth else f"f {a} {b} {d}\n")


def env_map():
    """A smooth 64 x 32 lat-long map in translucent's convention (row 0 the zenith +Y, u = 0.5
    along -Z): a grey sky brighter toward the zenith, a broad warm lobe up and to the left of
    the camera and a cool one behind the object. Returns (H, W, 3) radiance."""
    w, h = 64, 32
    u = (np.arange(w) + 0.5) / w
    v = (np.arange(h) + 0.5) / h
    uu, vv = np.meshgrid(u, v)
    phi, theta = (uu - 0.5) * 2 * np.pi, vv * np.pi
    d = np.stack([np.sin(theta) * np.sin(phi), np.cos(theta), -np.sin(theta) * np.cos(phi)], -1)
    img = 0.3 + 0.4 * np.clip(d[..., 1], 0, 1)[..., None] * np.ones(3)

    def lobe(axis, power, colour):
        a = np.array(axis) / np.linalg.norm(axis)
        return np.clip(d @ a, 0, 1)[..., None] ** power * np.array(colour)

    img = img + lobe((-1.0, 1.0, 1.0), 8, (6.0, 5.0, 4.0)) + lobe((0.5, 0.2, -1.0), 6, (2.0, 3.0, 4.0))
    return img.astype(np.float32)


def env_lookup(img, d):
    """translucent's lookup (docs/scene-format.md, environment): u = 0.5 + atan2(x, -z) / 2 pi,
    v = acos(y) / pi, bilinear between texel centres, wrapping in u, rows clamped."""
    h, w, _ = img.shape
    u = 0.5 + np.arctan2(d[:, 0], -d[:, 2]) / (2 * np.pi)
    v = np.arccos(np.clip(d[:, 1], -1, 1)) / np.pi
    fx, fy = u * w - 0.5, v * h - 0.5
    x0, y0 = np.floor(fx).astype(int), np.floor(fy).astype(int)
    tx, ty = (fx - x0)[:, None], (fy - y0)[:, None]
    xa, xb = x0 % w, (x0 + 1) % w
    ya, yb = np.clip(y0, 0, h - 1), np.clip(y0 + 1, 0, h - 1)
    return ((1 - ty) * ((1 - tx) * img[ya, xa] + tx * img[ya, xb]) +
            ty * ((1 - tx) * img[yb, xa] + tx * img[yb, xb]))


def translucent_toml(a, obj_path, env_path, seed, spp):
    cam = CAMERA
    lines = ["# Written by tools/compare/mitsuba_dielectric.py (issue 22)", "[camera]",
             f"position = {list(cam['position'])}", f"look_at = {list(cam['look_at'])}",
             f"fov = {cam['fov']}", f"resolution = [{a.size}, {a.size}]", "", "[render]",
             f"spp = {spp}", f"seed = {seed}"]
    if a.light_path:
        lines.append(f'light_path = "{a.light_path}"')
    lines.append("")
    if a.light == "spheres":
        for p, r, radiance in SPHERE_LIGHTS:
            lines += ["[[lights]]", 'type = "sphere"', f"position = {list(p)}", f"radius = {r}",
                      f"radiance = {[radiance] * 3}", ""]
    elif a.light == "rect":
        lines += ["[[lights]]", 'type = "rect"', f"position = {list(RECT['position'])}",
                  f"edge_u = {list(RECT['edge_u'])}", f"edge_v = {list(RECT['edge_v'])}",
                  f"radiance = {[RECT['radiance']] * 3}", ""]
    else:
        lines += ["[[lights]]", 'type = "environment"', f'map = "{os.path.basename(env_path)}"', ""]
    lines += ["[materials.m]", 'type = "translucent"', f"sigma_t = {[SIGMA_T] * 3}",
              f"albedo = {[ALBEDO] * 3}", f"g = {G}", f"eta = {a.eta}", f"roughness = {a.translucent_roughness}", ""]
    lines += ["[[objects]]"]
    if a.shape == "sphere":
        lines += ['type = "sphere"', "radius = 1.0"]
    else:
        lines += ['type = "mesh"', f'path = "{os.path.basename(obj_path)}"',
                  "smooth = true" if a.shape == "torus-smooth" else "smooth = false"]
    lines += ['material = "m"', ""]
    return "\n".join(lines)


def mitsuba_scene(a, obj_path):
    if a.roughness > 0:
        bsdf = {"type": "roughdielectric", "distribution": "ggx", "alpha": a.roughness ** 2,
                "int_ior": a.eta, "ext_ior": 1.0}
    else:
        bsdf = {"type": "dielectric", "int_ior": a.eta, "ext_ior": 1.0}
    if a.shape == "sphere":
        obj = {"type": "sphere", "center": [0, 0, 0], "radius": 1.0, "bsdf": bsdf}
    else:
        obj = {"type": "obj", "filename": obj_path, "face_normals": a.shape == "torus", "bsdf": bsdf}
    d = {"type": "scene", "object": obj}
    if a.light == "spheres":
        for i, (p, r, radiance) in enumerate(SPHERE_LIGHTS):
            d[f"light{i}"] = {"type": "sphere", "center": list(p), "radius": r,
                              "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [radiance] * 3}}}
    elif a.light == "rect":
        eu, ev = np.array(RECT["edge_u"]), np.array(RECT["edge_v"])
        n = np.cross(eu, ev)
        n /= np.linalg.norm(n)
        m = np.eye(4)
        m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = eu / 2, ev / 2, n, RECT["position"]
        d["rect"] = {"type": "rectangle", "to_world": mi.ScalarTransform4f(m.tolist()),
                     "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [RECT["radiance"]] * 3}}}
    return mi.load_dict(d)


# ---------------------------------------------------------------- the Mitsuba estimate


def camera_rays(size, pix, u1, u2):
    """translucent's Camera::ray for pixel indices `pix` (row-major) and offsets in [0, 1)."""
    o, t = np.array(CAMERA["position"]), np.array(CAMERA["look_at"])
    fwd = (t - o) / np.linalg.norm(t - o)
    right = np.cross(fwd, CAMERA["up"])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    th = math.tan(math.radians(CAMERA["fov"]) / 2)
    x, y = pix % size, pix // size
    ndc_x = (x + u1) / size * 2 - 1
    ndc_y = 1 - (y + u2) / size * 2
    d = fwd[None] + right[None] * (ndc_x * th)[:, None] + up[None] * (ndc_y * th)[:, None]
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def to_vec(a):
    return mi.Vector3f(mi.Float(a[:, 0]), mi.Float(a[:, 1]), mi.Float(a[:, 2]))


def trace_batch(scene, phase, env, size, pix, seed):
    """One sample per entry of `pix`; returns {term: per-lane grey radiance} and the lanes'
    primary-hit coverage."""
    n = len(pix)
    rng = np.random.default_rng(seed)
    d0 = camera_rays(size, pix, rng.random(n), rng.random(n))
    sampler = mi.PCG32(size=n, initstate=mi.UInt64((seed * 0x9E3779B97F4A7C15 + 1) % (1 << 64)),
                       initseq=dr.arange(mi.UInt64, n))
    o = mi.Point3f(*[mi.Float(np.full(n, c, dtype=np.float32)) for c in CAMERA["position"]])
    ray = mi.Ray3f(o, to_vec(d0.astype(np.float32)))
    beta = mi.Float(1.0)
    active = mi.Bool(True)
    inside = mi.Bool(False)
    scattered = mi.Bool(False)
    cam_events = mi.UInt32(0)
    light_events = mi.UInt32(0)
    light_refl = mi.UInt32(0)
    out = {t: np.zeros(n) for t in TERMS}
    covered = None
    ctx = mi.BSDFContext()
    for it in range(MAX_DEPTH + LIGHT_EVENTS + 4):
        si = scene.ray_intersect(ray, active)
        valid = si.is_valid()
        if it == 0:
            covered = np.array(valid & (si.emitter(scene, valid) == None), dtype=bool)  # noqa: E711 (a Dr.Jit pointer test)
        # Inside the medium: free flight before the scattering event, transmittance after it.
        u = sampler.next_float32()
        t_free = -dr.log(1.0 - u) / SIGMA_T
        in_med = active & inside
        scatter_now = in_med & ~scattered & (t_free < si.t)
        beta = dr.select(in_med & scattered, beta * dr.exp(-SIGMA_T * si.t), beta)
        beta = dr.select(scatter_now, beta * ALBEDO, beta)
        mei = dr.zeros(mi.MediumInteraction3f, n)
        mei.p = ray(t_free)
        mei.wi = -ray.d
        mei.sh_frame = mi.Frame3f(mei.wi)
        mei.t = t_free
        wo, w_phase, _ = phase.sample(mi.PhaseFunctionContext(), mei, sampler.next_float32(),
                                      mi.Point2f(sampler.next_float32(), sampler.next_float32()), scatter_now)
        beta = dr.select(scatter_now, beta * w_phase[0], beta)
        # A surface (boundary or light) where the path did not scatter.
        at_surface = active & ~scatter_now & valid
        escaped = active & ~scatter_now & ~valid
        em = si.emitter(scene, at_surface)
        is_light = at_surface & (em != None)  # noqa: E711
        le = em.eval(si, is_light)
        gain = np.array(dr.select(is_light & scattered, beta, 0.0) * le[0], dtype=np.float64)
        esc = np.array(escaped & scattered, dtype=bool)
        if env is not None and esc.any():
            dirs = np.stack([np.array(ray.d[k])[esc] for k in range(3)], 1)
            gain[esc] = np.array(beta)[esc] * env_lookup(env, dirs).mean(1)
        refl_np, ev_np = np.array(light_refl), np.array(light_events)
        out["all"] += gain
        out["refractions"] += np.where(refl_np == 0, gain, 0.0)
        out["direct"] += np.where(ev_np == 1, gain, 0.0)
        # The boundary: sample the BSDF (reflection or refraction, radiance mode).
        at_boundary = at_surface & ~is_light
        bs, w_bsdf = si.bsdf().sample(ctx, si, sampler.next_float32(),
                                      mi.Point2f(sampler.next_float32(), sampler.next_float32()), at_boundary)
        reflected = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Reflection)
        ok = at_boundary & (w_bsdf[0] > 0)
        # Before the scattering event: an outside reflection is the `surface` layer.
        ok &= ~(~scattered & ~inside & reflected)
        cam_events = dr.select(ok & ~scattered, cam_events + 1, cam_events)
        light_events = dr.select(ok & scattered, light_events + 1, light_events)
        light_refl = dr.select(ok & scattered & reflected, light_refl + 1, light_refl)
        ok &= (cam_events <= MAX_DEPTH) & (light_events <= LIGHT_EVENTS)
        d_new = si.to_world(bs.wo)
        beta = dr.select(ok, beta * w_bsdf[0], beta)
        inside = dr.select(ok & ~reflected, ~inside, inside)
        new_ray = si.spawn_ray(d_new)
        scat_ray = mi.Ray3f(mei.p, wo)
        ray = dr.select(scatter_now, scat_ray, new_ray)
        scattered |= scatter_now
        active = scatter_now | ok
        dr.eval(ray, beta, active, inside, scattered, cam_events, light_events, light_refl, sampler)
        if not dr.any(active):
            break
    return out, covered


def mitsuba_render(a, scene, env):
    phase = mi.load_dict({"type": "hg", "g": G})
    px = a.size * a.size
    per_pass = a.spp // a.passes
    passes = np.zeros((a.passes, len(TERMS), px))
    cover = np.zeros(px)
    start = time.perf_counter()
    for k in range(a.passes):
        done = 0
        while done < per_pass:
            m = max(1, min(per_pass - done, a.lanes // px))
            pix = np.tile(np.arange(px), m)
            out, cov = trace_batch(scene, phase, env, a.size, pix, seed=(k << 20) + done + 1)
            for i, t in enumerate(TERMS):
                passes[k, i] += np.bincount(pix, weights=out[t], minlength=px)
            cover += np.bincount(pix, weights=cov.astype(float), minlength=px)
            done += m
        passes[k] /= per_pass
        print(f"mitsuba pass {k + 1}/{a.passes}: {time.perf_counter() - start:.1f} s", flush=True)
    return passes.reshape(a.passes, len(TERMS), a.size, a.size), (cover / (per_pass * a.passes)).reshape(a.size, a.size)


# ---------------------------------------------------------------- translucent and the figures


def translucent_render(a, toml, exr, reference):
    # Light caches off: the fast path's own light connection, marched, not a cache's
    # approximation of it (docs/light-cache.md measures those separately).
    cmd = [os.path.join(ROOT, "target", "release", "translucent"), "render", toml, "-o", exr, "--no-png", "-q",
           "--light-cache", "off"]
    if reference:
        cmd += ["--integrator", "reference", "--max-scatter", "1"]
    start = time.perf_counter()
    if not (a.reuse and os.path.exists(exr)):
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    took = time.perf_counter() - start
    layers = dict(mi.Bitmap(exr).split())
    single = np.array(layers["single"], dtype=np.float64).mean(2)
    alpha = np.array(layers["<root>"], dtype=np.float64)[..., 3]  # R G B A
    return single, alpha, took


def blocks(img, b=8):
    h, w = img.shape[-2:]
    return img[..., : h - h % b, : w - w % b].reshape(*img.shape[:-2], h // b, b, w // b, b).mean((-3, -1))


def compare(label, t_imgs, m_img, m_se_rel, mask):
    """One table row: translucent's mean of two seeds against Mitsuba's image. translucent's
    own noise per block comes from its two seeds: |a - b| / 2 estimates the standard error of
    their mean (one degree of freedom each, so its RMS over many blocks is the figure)."""
    t = np.mean(t_imgs, 0)
    tb, mb = blocks(t)[mask], blocks(m_img)[mask]
    r = tb / mb
    t_se = np.abs(blocks(t_imgs[0]) - blocks(t_imgs[1]))[mask] / 2 / mb
    floor = math.sqrt(np.mean(m_se_rel ** 2) + np.mean(t_se ** 2))
    print(f"| {label} | {t.mean() / m_img.mean():.3f} | {np.percentile(r, 5):.3f} to {np.percentile(r, 95):.3f} "
          f"| {100 * math.sqrt(np.mean((r - 1) ** 2)):.1f} % | {100 * math.sqrt(np.mean(t_se ** 2)):.1f} % "
          f"| {100 * floor:.1f} % |")


def main():
    a = parse_args()
    if a.translucent_roughness is None:
        a.translucent_roughness = a.roughness
    if os.environ.get("MITSUBA_THREADS"):
        dr.set_thread_count(int(os.environ["MITSUBA_THREADS"]))
    mi.set_variant(a.variant)
    CAMERA["position"] = (0.0, 0.0, CAMERA_Z[a.shape])
    os.makedirs(a.out, exist_ok=True)
    name = f"{a.shape}-eta{a.eta}-r{a.roughness}-{a.light}-{a.light_path or 'default'}"
    if a.translucent_roughness != a.roughness:
        name += f"-tr{a.translucent_roughness}"
    obj_path = os.path.join(a.out, f"{a.shape}_turned.obj")
    env_path = os.path.join(a.out, "dielectric_env.exr")
    if a.shape != "sphere":
        torus_obj(obj_path, a.shape == "torus-smooth")
    env = None
    if a.light == "env":
        env = env_map()
        mi.Bitmap(env).write(env_path)
    print(f"scene {name} in {a.out}: {a.size}x{a.size}, mitsuba {a.variant} {a.spp} spp in {a.passes} passes, "
          f"translucent fast {a.translucent_spp} spp and reference {a.reference_spp} spp, 2 seeds each", flush=True)
    timg = {}
    for integ, spp in (("fast", a.translucent_spp), ("reference", a.reference_spp)):
        runs = []
        for seed in (1, 2):
            toml = os.path.join(a.out, f"{name}-{integ}-{seed}.toml")
            with open(toml, "w") as f:
                f.write(translucent_toml(a, obj_path, env_path, seed, spp))
            runs.append(translucent_render(a, toml, toml[:-5] + ".exr", integ == "reference"))
        timg[integ] = np.stack([r[0] for r in runs])
        alpha = runs[0][1]
        print(f"translucent {integ}: {runs[0][2]:.1f} s per render", flush=True)
    # Mitsuba's passes do not depend on translucent's options: kept and reused (delete to redo).
    cache = os.path.join(a.out, f"mitsuba-{a.shape}-eta{a.eta}-r{a.roughness}-{a.light}-{a.size}px-"
                                f"{a.spp}x{a.passes}-{a.variant}.npz")
    if os.path.exists(cache):
        with np.load(cache) as f:
            passes, cover = f["passes"], f["cover"]
        print(f"mitsuba: the passes of {cache}")
    else:
        passes, cover = mitsuba_render(a, mitsuba_scene(a, obj_path), env)
        np.savez(cache, passes=passes, cover=cover)
    i = TERMS.index(a.mitsuba_term)
    m_img = passes[:, i].mean(0)
    pb = blocks(passes[:, i])
    mb = pb.mean(0)
    cov_b = blocks(alpha)
    mask = (cov_b >= 0.5) & (mb >= 0.1 * mb[cov_b >= 0.5].mean())
    m_se_rel = (pb.std(0, ddof=1) / math.sqrt(a.passes))[mask] / mb[mask]
    img_se = passes[:, i].mean((1, 2)).std(ddof=1) / math.sqrt(a.passes) / m_img.mean()
    print(f"coverage: mitsuba's primary hits {cover.mean():.4f}, translucent's A {alpha.mean():.4f}")
    print(f"mitsuba {a.mitsuba_term}: image mean {m_img.mean():.6f} +- {100 * img_se:.2f} %; blocks compared "
          f"{mask.sum()} of {mask.size}; relative standard error per block: median "
          f"{100 * np.median(m_se_rel):.2f} %, RMS {100 * math.sqrt(np.mean(m_se_rel ** 2)):.2f} %")
    for j, term in enumerate(TERMS):
        print(f"mitsuba {term} / {a.mitsuba_term}: image mean ratio {passes[:, j].mean() / m_img.mean():.4f}")
    print(f"| {name} vs mitsuba {a.mitsuba_term} | mean ratio | block ratios 5-95 % | block rel. RMS "
          "| translucent noise | noise floor |")
    print("|---|---|---|---|---|---|")
    compare(f"fast, {a.translucent_spp} spp x 2", timg["fast"], m_img, m_se_rel, mask)
    compare(f"reference --max-scatter 1, {a.reference_spp} spp x 2", timg["reference"], m_img, m_se_rel, mask)
    # Fireflies: pixels above 3 x Mitsuba's in either seed (Mitsuba's own per-pixel noise is
    # about 8 x its per-block figure, under 25 %), and the mean ratio with them set to Mitsuba's.
    lit = m_img > 0.1 * m_img[m_img > 0].mean()
    for integ in ("fast", "reference"):
        hot = lit & np.any(timg[integ] > 3 * m_img, 0)
        kept = np.where(hot, m_img, timg[integ].mean(0))
        print(f"{integ}: {hot.sum()} of {lit.sum()} lit pixels above 3x mitsuba's, holding "
              f"{100 * timg[integ].mean(0)[hot].sum() / timg[integ].mean(0).sum():.2f} % of the light; "
              f"mean ratio with them set to mitsuba's {kept.mean() / m_img.mean():.4f}")
    # Where the difference is: the fast path's block ratios (x 100, rows top to bottom; "." a
    # block left out), and Mitsuba's image as an EXR beside translucent's.
    r = blocks(timg["fast"].mean(0)) / np.maximum(blocks(m_img), 1e-30)
    print("fast / mitsuba per 8x8 block (x 100):")
    for row, keep in zip(r, mask):
        print(" ".join(f"{100 * v:4.0f}" if k else "   ." for v, k in zip(row, keep)))
    mi.Bitmap(np.repeat(m_img[..., None], 3, 2).astype(np.float32)).write(
        os.path.join(a.out, f"{name}-mitsuba-{a.mitsuba_term}.exr"))


if __name__ == "__main__":
    main()
