"""Shared fixtures of the Python module's tests: the repository, the CLI binary, tiny scenes.

The CLI is the binary the Rust build made: $TRANSLUCENT_BIN when set, else the newer of
target/debug/translucent and target/release/translucent. .ci/run runs these tests after
`cargo test`, which builds target/debug/translucent.
"""

import os
import pathlib
import subprocess

import pytest

import translucent as tl

ROOT = pathlib.Path(__file__).resolve().parents[3]


def cli_binary() -> pathlib.Path:
    if "TRANSLUCENT_BIN" in os.environ:
        return pathlib.Path(os.environ["TRANSLUCENT_BIN"])
    found = [ROOT / "target" / p / "translucent" for p in ("debug", "release")]
    found = [p for p in found if p.exists()]
    if not found:
        pytest.fail("no target/{debug,release}/translucent: run `cargo build` first")
    return max(found, key=lambda p: p.stat().st_mtime)


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI; returns the CompletedProcess (text output)."""
    binary = cli_binary()

    def run(*args, check=True, cwd=None):
        r = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True, cwd=cwd)
        if check and r.returncode != 0:
            raise AssertionError(f"translucent {' '.join(map(str, args))} failed:\n{r.stderr}")
        return r

    return run


@pytest.fixture(scope="session", autouse=True)
def cache_dir(tmp_path_factory):
    """The caches of `cache="auto"` for the CLI and the module, in one folder for the whole
    session: each scene's caches are baked once."""
    d = tmp_path_factory.mktemp("cache")
    with pytest.MonkeyPatch.context() as m:
        m.setenv("TRANSLUCENT_CACHE_DIR", str(d))
        yield d


def tiny(width=16, height=12, spp=1) -> tl.Scene:
    """The default scene, small and cheap."""
    scene = tl.load(ROOT / "volumes" / "default.toml")
    scene.render_settings.spp = spp
    scene.camera.resolution = [width, height]
    return scene
