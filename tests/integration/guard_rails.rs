//! Guard rails through the binary (issue 31): a scene with `fov` in radians by mistake and a
//! light inside an opaque ball renders and bakes (warnings, not errors), `render` and `bake`
//! print each warning, naming its key, before any work, and `info` lists them. Each rail's own
//! mistake is tested in `src/scene/guard_rails.rs`; no example scene sets one off
//! (`example_scenes.rs`).

use crate::util::{command, ok};

const SCENE: &str =
    "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 0.49\nresolution = [4, 4]\n\n\
     [render]\nspp = 1\nview_steps = 2\nshadow_steps = 2\n\n\
     [[lights]]\ntype = \"point\"\nposition = [3.0, 0.1, 0.0]\nintensity = [20.0, 20.0, 20.0]\n\n\
     [materials.wax]\ntype = \"translucent\"\nsigma_s = [2.0, 2.0, 2.0]\nsigma_a = [0.1, 0.1, 0.1]\n\
     density = { type = \"fbm\" }\n\n\
     [materials.grey]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\n\
     [[objects]]\ntype = \"sphere\"\nradius = 1.0\nmaterial = \"wax\"\n\n\
     [[objects]]\ntype = \"sphere\"\ncentre = [3.0, 0.0, 0.0]\nradius = 0.5\nmaterial = \"grey\"\n";

#[test]
fn render_and_bake_warn_before_work_and_info_lists_the_warnings() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), SCENE).unwrap();
    let fov = "warning: camera.fov: 0.49 is a close-up";
    let light = "warning: lights[0].position: the light at";
    let out = command(dir.path()).args(["info", "s.toml"]).output().unwrap();
    let info = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        info.contains(&format!("#   {fov}")) && info.contains(&format!("#   {light}")),
        "{info}"
    );
    assert!(info.contains("inside objects[1]"), "{info}");

    let bake = ok(
        dir.path(),
        &[
            "bake",
            "s.toml",
            "-o",
            "caches",
            "--resolution",
            "8",
            "--no-light-cache",
        ],
    );
    let at = |s: &str, what: &str| s.find(what).unwrap_or_else(|| panic!("no {what:?} in {s}"));
    assert!(bake.contains(fov) && bake.contains(light), "{bake}");
    assert!(
        std::fs::read_dir(dir.path().join("caches")).unwrap().count() > 0,
        "bake wrote nothing"
    );

    let render = ok(
        dir.path(),
        &[
            "render",
            "s.toml",
            "-o",
            "r.exr",
            "--no-png",
            "--cache",
            "off",
            "--light-cache",
            "off",
        ],
    );
    assert!(render.contains(fov) && render.contains(light), "{render}");
    assert!(at(&render, fov) < at(&render, "-> r.exr"), "{render}");
}
