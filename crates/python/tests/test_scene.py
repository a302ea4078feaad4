"""Loading and editing scenes: every example scene loads and says what `translucent info`
says; edits go through the description and are checked by the build."""

import pathlib

import pytest

import translucent as tl
from conftest import ROOT, tiny

EXAMPLES = sorted((ROOT / "volumes").glob("*.toml"))


def test_there_are_example_scenes():
    assert len(EXAMPLES) >= 10


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_every_example_scene_loads_and_its_info_is_the_clis(path, cli):
    scene = tl.load(path)
    assert scene.info() == cli("info", path).stdout
    # A no-op edit through the description keeps the scene's identity: the round trip through
    # TOML values loses nothing.
    spp = scene.render_settings.spp
    before = scene.fingerprint
    scene.render_settings.spp = spp
    assert scene.edits == [("render.spp", f"render.spp = {spp}")]
    assert scene.fingerprint == before


def test_from_toml_and_from_dict_give_the_files_scene():
    path = ROOT / "volumes" / "default.toml"
    scene = tl.load(path)
    text = path.read_text()
    assert tl.from_toml(text, path=path).fingerprint == scene.fingerprint
    assert tl.Scene.from_dict(scene.to_dict(), path=path).fingerprint == scene.fingerprint
    assert tl.from_toml(scene.to_toml(), path=path).fingerprint == scene.fingerprint
    assert tl.Scene.default().fingerprint == scene.fingerprint


def test_sections_read_and_edit_the_description():
    scene = tiny()
    assert scene.render_settings.spp == 1
    assert scene.resolution == (16, 12)
    assert list(scene.materials) == ["wax"]
    wax = scene.materials["wax"]
    assert wax.key == "materials.wax"
    assert wax.g == pytest.approx(0.4)
    assert wax.sigma_a == [0.05, 0.12, 0.3]  # the f32s' shortest text
    wax.g = 0.5
    assert scene.get("materials.wax.g") == 0.5
    assert scene.lights[0].key == "lights[0]"
    scene.lights[-1]["type"]  # negative indices count from the end
    assert len(scene.lights) == 3
    with pytest.raises(IndexError, match=r"lights: no item \[3\] \(it has 3\)"):
        scene.lights[3]
    with pytest.raises(AttributeError, match='render: no key "nope"'):
        scene.render_settings.nope
    scene.set("render.seed", 9)
    assert scene.render_settings.seed == 9
    assert [k for k, _ in scene.edits] == ["render.spp", "camera.resolution", "materials.wax.g", "render.seed"]


def test_numpy_values_are_accepted():
    np = pytest.importorskip("numpy")
    scene = tiny()
    scene.materials["wax"].sigma_a = np.array([0.1, 0.2, 0.3], dtype=np.float32)
    scene.render_settings.spp = np.int64(2)
    assert scene.render_settings.spp == 2
    assert scene.materials["wax"].sigma_a == [0.1, 0.2, 0.3]


def test_an_edit_is_checked_by_the_build_and_named_in_its_error():
    scene = tiny()
    scene.render_settings.spp = 0  # accepted: the build checks ranges
    with pytest.raises(tl.SceneError) as e:
        scene.validate()
    assert str(e.value) == "render.spp = 0: render.spp: must be in [1, 1048576], got 0"
    assert (e.value.file, e.value.line, e.value.key) == ("render.spp = 0", 0, "render.spp")
    # The CLI's flag gives the same message for the same value, naming its flag.
    scene.render_settings.spp = 1
    scene.validate()


def test_a_value_of_the_wrong_type_is_refused_at_once():
    scene = tiny()
    with pytest.raises(tl.SceneError, match=r"^render.spp = 'x': render.spp: invalid type: string \"x\""):
        scene.render_settings.spp = "x"
    assert scene.render_settings.spp == 1  # unchanged
    with pytest.raises(TypeError, match="a scene value is a bool, int, float, str"):
        scene.render_settings.spp = object()
    with pytest.raises(KeyError, match="bad key path"):
        scene.set("render..spp", 1)


def test_removing_a_key_restores_its_default():
    scene = tiny()
    scene.render_settings.exposure = 2.0
    del scene.render_settings.exposure
    assert scene.render_settings.exposure == 0.0


def test_a_scene_file_error_names_file_line_and_key(tmp_path, cli):
    bad = tmp_path / "bad.toml"
    bad.write_text("[camera]\nposition = [0, 0, 5]\nresolution = [4, 4]\n[render]\nspp = 0\n")
    with pytest.raises(tl.SceneError) as e:
        tl.load(bad)
    assert (e.value.file, e.value.line, e.value.key) == (str(bad), 5, "render.spp")
    assert f"error: {e.value}\n" == cli("info", bad, check=False).stderr


def test_a_missing_file_and_bad_toml_are_scene_errors(tmp_path, cli):
    missing = tmp_path / "missing.toml"
    with pytest.raises(tl.SceneError) as e:
        tl.load(missing)
    assert str(e.value).startswith(f"cannot read scene file {missing}: ")
    assert f"error: {e.value}\n" == cli("info", missing, check=False).stderr
    broken = tmp_path / "broken.toml"
    broken.write_text("[camera\n")
    with pytest.raises(tl.SceneError) as e:
        tl.load(broken)
    assert e.value.line == 1
    assert f"error: {e.value}\n" == cli("info", broken, check=False).stderr
    with pytest.raises(tl.SceneError, match="<string>"):
        tl.from_toml("[camera\n")


def test_repr():
    scene = tiny()
    assert repr(scene) == "<translucent.Scene 16x12, 3 light(s), 1 object(s), 2 edit(s)>"
    assert repr(scene.render_settings).startswith("<translucent.Section render: {")
