"""Rendering from Python: the CLI's EXR byte for byte, arrays, edits that change the image,
errors with the CLI's messages, the GIL released, cancellation and progress."""

import os
import re
import signal
import threading

import numpy as np
import pytest

import translucent as tl
from conftest import ROOT, tiny

AOVS_ALL = ["all"]


def test_a_render_writes_the_clis_exr_byte_for_byte(tmp_path, cli):
    scene = tiny()
    scene.render_settings.aovs = AOVS_ALL
    img = scene.render(threads=2)
    ours = tmp_path / "python.exr"
    img.write(ours, reproducible=True)
    theirs = tmp_path / "cli.exr"
    cli("render", ROOT / "volumes" / "default.toml", "--spp", 1, "--size", "16x12", "--aov", "all",
        "-j", 2, "--reproducible", "--no-png", "-q", "-o", theirs)
    assert ours.read_bytes() == theirs.read_bytes()


def test_caches_off_and_a_crop_match_the_cli_too(tmp_path, cli):
    scene = tiny(width=20, height=10)
    img = scene.render(threads=1, cache="off", light_cache="off", crop=(3, 2, 17, 9))
    assert img.beauty.shape == (7, 14, 4)
    ours = tmp_path / "python.exr"
    img.write(ours, reproducible=True)
    theirs = tmp_path / "cli.exr"
    cli("render", ROOT / "volumes" / "default.toml", "--spp", 1, "--size", "20x10", "--cache", "off",
        "--light-cache", "off", "--crop", 3, 2, 17, 9, "-j", 1, "--reproducible", "--no-png", "-q", "-o", theirs)
    assert ours.read_bytes() == theirs.read_bytes()


def test_adaptive_sampling_matches_the_cli_byte_for_byte(tmp_path, cli):
    scene = tiny(width=16, height=12)
    scene.render_settings.spp = 32
    scene.render_settings.noise_target = 0.05
    img = scene.render(threads=2)
    counts = img.aovs["adaptive"]
    assert counts.shape == (12, 16) and counts.min() >= 8 and counts.max() <= 32
    ours = tmp_path / "python.exr"
    img.write(ours, reproducible=True)
    theirs = tmp_path / "cli.exr"
    cli("render", ROOT / "volumes" / "default.toml", "--spp", 32, "--noise-target", 0.05, "--size", "16x12",
        "-j", 1, "--reproducible", "--no-png", "-q", "-o", theirs)
    assert ours.read_bytes() == theirs.read_bytes()


def test_the_render_time_is_in_the_header_unless_reproducible(tmp_path):
    img = tiny().render()
    img.write(tmp_path / "a.exr", reproducible=True)
    img.write(tmp_path / "b.exr")
    assert b"renderTime" not in (tmp_path / "a.exr").read_bytes()
    assert b"renderTime" in (tmp_path / "b.exr").read_bytes()


def test_arrays_dtype_shape_and_strides():
    scene = tiny(width=16, height=12)
    scene.render_settings.aovs = AOVS_ALL
    img = scene.render()
    h, w = 12, 16
    assert (img.width, img.height) == (w, h)
    b = img.beauty
    assert b.dtype == np.float32 and b.shape == (h, w, 4)
    assert b.strides == (w * 16, 16, 4) and b.flags.c_contiguous
    assert not b.flags.writeable
    assert set(img.layers) == {"combined", "surface", "single", "multiple", "unscattered"}
    for name, layer in img.layers.items():
        assert layer.dtype == np.float32 and layer.shape == (h, w, 3), name
    # combined is a view of the beauty's RGB; the others own the renderer's buffers.
    assert np.shares_memory(img.layers["combined"], b)
    assert img.layers["single"].strides == (w * 12, 12, 4)
    crypto = {f"Crypto{kind}0{rank}" for kind in ("Object", "Material") for rank in range(3)}
    previews = {"CryptoObject", "CryptoMaterial"}
    assert set(img.aovs) == {"A", "Z", "P", "N", "albedo", "id"} | crypto | previews
    for name in ("A", "Z", "id"):
        assert img.aovs[name].shape == (h, w) and img.aovs[name].strides == (w * 4, 4)
    for name in ("P", "N", "albedo"):
        assert img.aovs[name].shape == (h, w, 3)
    for name in crypto:
        assert img.aovs[name].shape == (h, w, 4), name
    for name in previews:
        assert img.aovs[name].shape == (h, w, 3), name
    assert set(img.lights) == {"light0", "light1", "light2", "background"}
    np.testing.assert_array_equal(b[..., 3], img.aovs["A"])
    # The four layers sum to the combined image, and the light groups to the beauty.
    parts = sum(img.layers[n] for n in ("surface", "single", "multiple", "unscattered"))
    np.testing.assert_allclose(parts, img.layers["combined"], rtol=1e-5, atol=1e-6)
    groups = sum(img.lights.values())
    np.testing.assert_allclose(groups, img.layers["combined"], rtol=1e-4, atol=1e-5)
    assert img.conversion_seconds >= 0 and img.elapsed > 0
    assert img.stats["camera_samples"] == w * h


def test_editing_a_material_changes_the_image():
    scene = tiny()
    before = scene.render(cache="off", light_cache="off").beauty
    scene.materials["wax"].sigma_a = [0.5, 1.2, 3.0]  # ten times the absorption
    after = scene.render(cache="off", light_cache="off").beauty
    assert not np.array_equal(before, after)
    assert after[..., :3].mean() < before[..., :3].mean()
    assert np.array_equal(before[..., 3], after[..., 3])  # the silhouette stays


def test_a_named_cache_that_is_missing_is_a_cache_error_with_the_clis_message(tmp_path, cli):
    text = (ROOT / "volumes" / "default.toml").read_text()
    path = tmp_path / "named.toml"
    marker = "[[lights]]\n"
    i = text.index(marker) + len(marker)
    path.write_text(text[:i] + 'cache = "missing.tcache"\n' + text[i:])
    scene = tl.load(path)
    scene.render_settings.spp = 1
    scene.camera.resolution = [4, 4]
    with pytest.raises(tl.CacheError) as e:
        scene.render()
    assert isinstance(e.value, tl.PrepareError) and isinstance(e.value, tl.Error)
    r = cli("render", path, "--spp", 1, "--size", "4x4", "-q", "-o", tmp_path / "x.exr", check=False)
    assert r.stderr.endswith(f"error: {e.value}\n"), r.stderr


def test_a_render_too_large_for_memory_is_not_enough_memory(tmp_path, cli):
    scene = tiny()
    scene.camera.resolution = [32768, 32768]
    with pytest.raises(tl.NotEnoughMemory) as e:
        scene.render()
    r = cli("render", ROOT / "volumes" / "default.toml", "--size", "32768x32768", "-q", "-o", tmp_path / "x.exr",
            check=False)
    # The CLI names its flag beside the key. The free memory (and so the size that would fit)
    # can move between the two calls: those numbers are compared as placeholders.
    def masked(text):
        return re.sub(r"[0-9.]+ GiB are available; at most about [0-9]+ x [0-9]+", "N GiB are available; at most about W x H", text)

    assert masked(r.stderr.replace("(--size or camera.resolution)", "(camera.resolution)")).endswith(
        masked(f"error: {e.value}\n"))


def test_an_image_that_cannot_be_written_is_an_image_error(tmp_path):
    img = tiny().render()
    with pytest.raises(tl.ImageError, match="cannot write EXR"):
        img.write(tmp_path / "no" / "such" / "folder" / "x.exr")
    with pytest.raises(ValueError, match="expected OUT.exr"):
        img.write(tmp_path / "x.tiff")
    img.write(tmp_path / "x.png")
    assert (tmp_path / "x.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_render_options_are_value_errors():
    scene = tiny()
    with pytest.raises(ValueError, match='integrator must be "fast" or "reference"'):
        scene.render(integrator="slow")
    with pytest.raises(ValueError, match="max_scatter needs integrator"):
        scene.render(max_scatter=2)
    with pytest.raises(ValueError, match="crop"):
        scene.render(crop=(0, 0, 100, 100))


def test_progress_is_reported_to_a_callback():
    calls = []
    tiny(height=24).render(progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1] == (24, 24)
    assert all(t == 24 for _, t in calls)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)


SLOW_ROWS = 64


def slow_scene():
    """A render of a second or more on one thread: many rows."""
    return tiny(width=64, height=SLOW_ROWS, spp=4)


def test_the_gil_is_released_during_a_render():
    ticks = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks[0] += 1
            stop.wait(0.001)

    seen = []  # the other thread's count at each progress report, in the render's thread
    t = threading.Thread(target=count)
    t.start()
    try:
        slow_scene().render(threads=1, progress=lambda done, total: seen.append((done, ticks[0])))
    finally:
        stop.set()
        t.join()
    rendering = [n for done, n in seen if done > 0]
    assert len(rendering) >= 2, seen
    # The counting thread ran while rows were being rendered.
    assert rendering[-1] > rendering[0], seen


def test_ctrl_c_cancels_a_render_and_the_scene_renders_again():
    scene = slow_scene()
    reported = []
    sent = []

    def progress(done, total):
        reported.append(done)
        if done > 0 and not sent:
            sent.append(True)
            # From another thread, as a terminal's Ctrl-C arrives while the main thread waits.
            threading.Thread(target=os.kill, args=(os.getpid(), signal.SIGINT)).start()

    with pytest.raises(KeyboardInterrupt):
        scene.render(threads=1, progress=progress)
    assert sent and max(reported) < SLOW_ROWS
    img = tiny().render()
    assert img.beauty.shape == (12, 16, 4)


def test_an_exception_in_the_progress_callback_cancels_the_render():
    reported = []

    def progress(done, total):
        reported.append(done)
        if done > 0:
            raise ValueError("stop here")

    with pytest.raises(ValueError, match="stop here"):
        slow_scene().render(threads=1, progress=progress)
    assert max(reported) < SLOW_ROWS


def test_progress_true_draws_a_bar_on_stderr(capsys):
    tiny().render(progress=True)
    err = capsys.readouterr().err
    assert "rendering [" in err and "100% rows 12/12\n" in err


def test_bake_writes_the_caches_a_render_reads(tmp_path):
    scene = tiny()
    baked = scene.bake(output=tmp_path / "baked")
    kinds = sorted(b["cache"] for b in baked)
    assert "density" in kinds and "colour" in kinds
    for b in baked:
        if b["cache"] in ("density", "colour", "light", "sh_light"):
            assert b["baked"] and os.path.exists(b["path"]), b
    auto = scene.render().beauty
    from_bake = scene.render(cache=str(tmp_path / "baked"), light_cache=str(tmp_path / "baked")).beauty
    np.testing.assert_array_equal(auto, from_bake)


def test_frames_render_the_animations_camera(tmp_path, cli):
    scene = tl.load(ROOT / "volumes" / "default.toml")
    scene.render_settings.spp = 1
    scene.camera.resolution = [8, 6]
    scene.set("camera.animation", {"type": "turntable", "frames": 8})
    a = scene.render(frame=0).beauty
    b = scene.render(frame=2).beauty
    assert not np.array_equal(a, b)
