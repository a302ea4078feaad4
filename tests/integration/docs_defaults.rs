//! docs/scene-format.md states the defaults and ranges the code defines (issue 10: each
//! default and range defined once, read by the scene format, the CLI and the docs alike):
//! every table row of a key below must name the constant's value.

use translucent::field::fbm;
use translucent::scene;

/// The table rows of the docs whose first cell is `` `key` ``.
fn rows(key: &str) -> Vec<Vec<String>> {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scene-format.md")).unwrap();
    let head = format!("| `{key}` |");
    doc.lines()
        .filter(|l| l.starts_with(&head))
        .map(|l| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect())
        .collect()
}

/// Every row of `key` has `default` in its third cell and, if given, `range` in its fourth.
fn states(key: &str, default: &str, range: Option<&str>, at_least: usize) {
    let rows = rows(key);
    assert!(
        rows.len() >= at_least,
        "docs/scene-format.md: {} rows for `{key}`",
        rows.len()
    );
    for r in rows {
        assert!(
            r[2].contains(&format!("`{default}`")),
            "`{key}`: docs say {:?}, the code {default}",
            r[2]
        );
        if let Some(range) = range {
            assert!(r[3].contains(range), "`{key}`: docs say {:?}, the code {range}", r[3]);
        }
    }
}

/// A float as the docs write it: at least one decimal (`2.0`, `0.5`).
fn float(v: f32) -> String {
    format!("{v:?}")
}

#[test]
fn the_scene_format_states_the_codes_defaults_and_ranges() {
    // fbm density and fbm_blend colour: two tables each.
    states("octaves", &fbm::DEFAULT_OCTAVES.to_string(), Some("1 to 16"), 2);
    states("frequency", &float(fbm::DEFAULT_FREQUENCY), None, 2);
    states("lacunarity", &float(fbm::DEFAULT_LACUNARITY), None, 2);
    states("persistence", &float(fbm::DEFAULT_PERSISTENCE), None, 2);
    let r = scene::CACHE_RESOLUTIONS;
    states(
        "cache_resolution",
        &scene::DEFAULT_CACHE_RESOLUTION.to_string(),
        Some(&format!("{} to {}", r.start(), r.end())),
        1,
    );
    let r = scene::LIGHT_SAMPLES;
    states(
        "light_samples",
        &scene::DEFAULT_LIGHT_SAMPLES.to_string(),
        Some(&format!("{} to {}", r.start(), r.end())),
        1,
    );
    let d = scene::DEFAULT_MS_CACHE;
    for (key, default, r) in [
        ("ms_cache_resolution", d.resolution, scene::MS_CACHE_RESOLUTIONS),
        ("ms_cache_paths", d.paths, scene::MS_CACHE_PATHS),
        ("ms_cache_order", d.order, scene::MS_CACHE_ORDERS),
    ] {
        states(
            key,
            &default.to_string(),
            Some(&format!("{} to {}", r.start(), r.end())),
            1,
        );
    }
    let reference_lights = format!("\"{}\"", scene::ReferenceLights::default().name());
    states("reference_lights", &reference_lights, None, 1);
    let r = scene::LIGHT_CACHE_RESOLUTIONS;
    states(
        "light_cache_resolution",
        &scene::DEFAULT_LIGHT_CACHE_RESOLUTION.to_string(),
        Some(&format!("{} to {}", r.start(), r.end())),
        1,
    );
}

#[test]
fn scene_defaults_are_the_fbm_modules() {
    // A density and a colour with no fbm keys get fbm.rs's defaults.
    let loaded = crate::scene(
        r#"
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
[materials.m]
type = "translucent"
sigma_s = [1, 1, 1]
sigma_a = [0.1, 0.1, 0.1]
density = { type = "fbm" }
colour = { type = "fbm_blend", a = [1, 0, 0], b = [0, 0, 1] }
[[objects]]
type = "sphere"
radius = 1.0
material = "m"
"#,
    );
    let Some(translucent::scene::desc::MaterialDesc::Translucent(m)) = loaded.desc.materials.values().next() else {
        panic!("one translucent material");
    };
    let expect = fbm::FbmParams::default();
    for p in [m.density.fbm_params(), m.colour.fbm_params()] {
        let p = p.expect("fbm parameters");
        assert_eq!(
            (p.octaves, p.frequency, p.lacunarity, p.persistence),
            (expect.octaves, expect.frequency, expect.lacunarity, expect.persistence)
        );
    }
}

/// `multiple_scattering` (issue 29 added `"tabulated"` and `"burley"`): the docs state the code's default and
/// list every model the scene format accepts.
#[test]
fn the_scene_format_states_every_multiple_scattering_model() {
    use translucent::medium::MultipleScattering;
    let name = |m: MultipleScattering| serde_json::to_string(&m).unwrap();
    states("multiple_scattering", &name(MultipleScattering::default()), None, 1);
    let rows = rows("multiple_scattering");
    for m in [
        MultipleScattering::None,
        MultipleScattering::Dipole,
        MultipleScattering::Tabulated,
        MultipleScattering::Burley,
    ] {
        assert!(rows.iter().all(|r| r[1].contains(&name(m))), "{}: {rows:?}", name(m));
    }
}

/// Issue 27: the texture keys' defaults, read from a description that gives only `path`, are
/// what docs/scene-format.md states (each key's one row).
#[test]
fn the_scene_format_states_the_texture_keys_defaults() {
    use translucent::scene::field_file::{Colour, Density};
    use translucent::scene::texture_field::TextureDesc;
    let d: TextureDesc<Density> = toml::from_str("path = \"a.png\"").unwrap();
    let c: TextureDesc<Colour> = toml::from_str("path = \"a.png\"").unwrap();
    states("tiling", &float(d.tiling), Some("> 0"), 1);
    states("fade_depth", &float(d.fade_depth), Some(">= 0"), 1);
    states("wrap", &format!("\"{}\"", d.wrap.name()), None, 1);
    states("mapping", &format!("\"{}\"", d.mapping.name()), None, 1);
    assert_eq!((d.interior, c.interior), (1.0, [1.0; 3]));
    let interior = rows("interior");
    assert!(
        interior.len() == 2 && interior[0][2] == "`1.0`" && interior[1][2] == "`[1, 1, 1]`",
        "{interior:?}"
    );
    assert!(d.encoding.is_none() && rows("encoding")[0][2].contains("`\"srgb\"` for a colour PNG"));
}
