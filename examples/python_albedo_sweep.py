"""An albedo sweep and a turntable of the jade torus, from Python, as one contact-sheet PNG.

    pip install ./crates/python        # once: builds and installs the `translucent` module
    python examples/python_albedo_sweep.py [OUT.png]     (default: docs/python_albedo_sweep.png)

Top row: volumes/torus.toml's jade with its single-scattering albedo swept at the same
extinction (sigma_t = sigma_s + sigma_a of the file, per channel): the file's albedo a (0.75,
0.97, 0.82 in R, G, B) becomes 1 - f (1 - a), the absorbed fraction 1 - a scaled by f = 3, 2,
1 (the file's jade), 1/2 and 1/5; less absorption, so a brighter and paler ring, and the
green that the absorption of red and blue gives fades. Bottom row: a turntable of
the file's own jade, eight frames of one turn of the camera about the scene's up axis.

Every image is a `Scene.render` of the file edited through its description, the keys a TOML
file holds (`scene.materials["jade"].albedo = ...`), so each render equals `translucent
render` of the same keys. Small on purpose: 96 x 96 pixels, 2 samples per pixel. The light
caches bake once per albedo (the medium is in their key) into the cache folder, and the
turntable's frames share one set (the camera is in no cache key); each render prepares its
dipole irradiance again. Time: 287 s wall clock with an empty cache folder, the release build,
on the project's 2-core machine shared at load 6 to 11 (measured by `/usr/bin/time`).
"""

import pathlib
import sys
import time

import numpy as np

import translucent as tl

ROOT = pathlib.Path(__file__).resolve().parents[1]
SIZE = 96
ABSORPTION_SCALES = [3.0, 2.0, 1.0, 0.5, 0.2]
FRAMES = 8


def jade(spp=2):
    scene = tl.load(ROOT / "volumes" / "torus.toml")
    scene.render_settings.spp = spp
    scene.camera.resolution = [SIZE, SIZE]
    return scene


def albedo_sweep():
    scene = jade()
    m = scene.materials["jade"]
    sigma_t = [s + a for s, a in zip(m.sigma_s, m.sigma_a)]
    albedo = [s / t for s, t in zip(m.sigma_s, sigma_t)]
    # The file gives sigma_s and sigma_a; the same medium by sigma_t and albedo instead.
    del m.sigma_s
    del m.sigma_a
    m.sigma_t = sigma_t
    images = []
    for f in ABSORPTION_SCALES:
        m.albedo = [max(0.0, 1.0 - f * (1.0 - a)) for a in albedo]
        images.append(scene.render().beauty)
    return images


def turntable():
    scene = jade()
    scene.camera.animation = {"type": "turntable", "frames": FRAMES, "first_frame": 0}
    return [scene.render(frame=k).beauty for k in range(FRAMES)]


def sheet(rows, gap=4):
    """The images of each row side by side, rows stacked, on black with `gap` pixels apart."""
    width = max(len(r) for r in rows) * (SIZE + gap) - gap
    out = np.zeros((len(rows) * (SIZE + gap) - gap, width, 3), np.float32)
    for i, row in enumerate(rows):
        # Centre a shorter row.
        x0 = (width - (len(row) * (SIZE + gap) - gap)) // 2
        for j, img in enumerate(row):
            y, x = i * (SIZE + gap), x0 + j * (SIZE + gap)
            out[y : y + SIZE, x : x + SIZE] = img[..., :3]
    return out


def main():
    out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "python_albedo_sweep.png"
    start = time.perf_counter()
    rows = [albedo_sweep(), turntable()]
    exposure = jade().render_settings.exposure
    tl.write_png(out, sheet(rows), exposure=exposure)
    print(f"wrote {out} ({len(rows[0])} albedos, {len(rows[1])} frames) in {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
