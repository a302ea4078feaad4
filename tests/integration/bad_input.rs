//! Bad scene files: every one gets an error naming the file, the 1-based line and the key path,
//! never a panic. One test per case; each edits one line of a valid base scene.

use translucent::scene::error::SceneError;
use translucent::scene::parse_scene;

const FILE: &str = "bad.toml";

/// A valid scene; each case replaces one of its lines (matched exactly) or inserts after one.
const BASE: &str = r#"[camera]
position = [0.0, 0.0, 5.0]
resolution = [8, 8]

[render]
spp = 1

[[lights]]
type = "point"
position = [0.0, 3.0, 3.0]
intensity = [10.0, 10.0, 10.0]

[materials.wax]
type = "translucent"
sigma_a = [0.1, 0.1, 0.1]
sigma_s = [1.0, 1.0, 1.0]
g = 0.3

[materials.floor]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]

[[objects]]
type = "sphere"
radius = 1.0
material = "wax"

[[objects]]
type = "plane"
point = [0.0, -1.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "floor"
"#;

/// `BASE` with the line `old` replaced by `new` (which may span several lines).
fn edit(old: &str, new: &str) -> String {
    let mut found = false;
    let out: Vec<&str> = BASE
        .lines()
        .map(|l| {
            if l == old {
                found = true;
                new
            } else {
                l
            }
        })
        .collect();
    assert!(found, "line {old:?} not in the base scene");
    out.join("\n") + "\n"
}

/// The 1-based line of the first line of `src` that contains `needle`.
fn line_of(src: &str, needle: &str) -> usize {
    src.lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("{needle:?} not in the scene"))
        + 1
}

/// Asserts that `src` is rejected with an error at the line holding `line_needle`, about `key`,
/// with a message containing `msg`; the printed form names all three.
fn rejects(src: &str, line_needle: &str, key: &str, msg: &str) -> SceneError {
    let e = match parse_scene(FILE, src) {
        Ok(_) => panic!("accepted a bad scene:\n{src}"),
        Err(e) => e,
    };
    let text = e.to_string();
    let line = line_of(src, line_needle);
    assert_eq!(e.file, FILE, "{text}");
    assert_eq!(e.line, line, "wrong line in {text:?}");
    assert_eq!(e.key, key, "wrong key in {text:?}");
    assert!(
        text.starts_with(&format!("{FILE}:{line}:")),
        "file and line not named: {text:?}"
    );
    assert!(text.contains(key), "key not named: {text:?}");
    assert!(
        e.message.to_lowercase().contains(&msg.to_lowercase()),
        "message {:?} lacks {msg:?}",
        e.message
    );
    e
}

#[test]
fn the_base_scene_is_valid() {
    parse_scene(FILE, BASE).unwrap();
}

#[test]
fn malformed_toml_value() {
    let src = edit("resolution = [8, 8]", "resolution = [8, 8] pixels");
    rejects(&src, "pixels", "camera.resolution", "");
}

#[test]
fn malformed_toml_unclosed_array() {
    let src = edit("intensity = [10.0, 10.0, 10.0]", "intensity = [10.0, 10.0");
    rejects(&src, "intensity", "lights[0].intensity", "");
}

#[test]
fn unknown_top_level_key() {
    let src = format!("colour_space = \"srgb\"\n{BASE}");
    rejects(&src, "colour_space", "colour_space", "unknown field");
}

#[test]
fn unknown_key_in_camera() {
    let src = edit("resolution = [8, 8]", "resolution = [8, 8]\nfov_degrees = 40.0");
    rejects(&src, "fov_degrees", "camera.fov_degrees", "unknown field");
}

#[test]
fn unknown_key_in_material() {
    let src = edit("g = 0.3", "g = 0.3\nanisotropy = 0.3");
    rejects(&src, "anisotropy", "materials.wax.anisotropy", "unknown field");
}

#[test]
fn unknown_key_in_density_inline_table() {
    let src = edit("g = 0.3", "g = 0.3\ndensity = { type = \"constant\", valeu = 2.0 }");
    rejects(&src, "valeu", "materials.wax.density.valeu", "unknown field");
}

#[test]
fn unknown_key_named_like_a_valid_key_elsewhere() {
    // `value` is valid in the constant density, unknown in the fbm colour blend.
    let src = edit(
        "g = 0.3",
        "g = 0.3\ndensity = { type = \"constant\", value = 2.0 }\ncolour = { type = \"fbm_blend\", a = [1.0, 0.5, 0.5], b = [1.0, 1.0, 1.0], value = 2.0 }",
    );
    rejects(&src, "fbm_blend", "materials.wax.colour.value", "unknown field");
}

#[test]
fn unknown_key_in_light() {
    let src = edit(
        "intensity = [10.0, 10.0, 10.0]",
        "intensity = [10.0, 10.0, 10.0]\nradius = 0.1",
    );
    rejects(&src, "radius = 0.1", "lights[0].radius", "unknown field");
}

#[test]
fn unknown_light_type() {
    let src = edit("type = \"point\"", "type = \"spot\"");
    rejects(&src, "spot", "lights[0].type", "spot");
}

#[test]
fn missing_required_key_in_light() {
    let src = edit("intensity = [10.0, 10.0, 10.0]", "");
    rejects(&src, "[[lights]]", "lights[0]", "intensity");
}

#[test]
fn wrong_value_type() {
    let src = edit("radius = 1.0", "radius = \"large\"");
    rejects(&src, "large", "objects[0].radius", "");
}

#[test]
fn negative_absorption() {
    let src = edit("sigma_a = [0.1, 0.1, 0.1]", "sigma_a = [0.1, -0.1, 0.1]");
    rejects(&src, "sigma_a", "materials.wax.sigma_a", ">= 0");
}

#[test]
fn negative_scattering() {
    let src = edit("sigma_s = [1.0, 1.0, 1.0]", "sigma_s = [-1.0, 1.0, 1.0]");
    rejects(&src, "sigma_s", "materials.wax.sigma_s", ">= 0");
}

#[test]
fn negative_light_intensity() {
    let src = edit("intensity = [10.0, 10.0, 10.0]", "intensity = [10.0, 10.0, -10.0]");
    rejects(&src, "intensity", "lights[0].intensity", ">= 0");
}

#[test]
fn g_of_one_is_rejected() {
    let src = edit("g = 0.3", "g = 1.0");
    rejects(&src, "g = 1.0", "materials.wax.g", "(-1, 1)");
}

#[test]
fn g_below_minus_one_is_rejected() {
    let src = edit("g = 0.3", "g = -1.5");
    rejects(&src, "g = -1.5", "materials.wax.g", "(-1, 1)");
}

#[test]
fn eta_of_zero_is_rejected() {
    let src = edit("g = 0.3", "g = 0.3\neta = 0.0");
    rejects(&src, "eta", "materials.wax.eta", "> 0");
}

#[test]
fn negative_eta_is_rejected() {
    let src = edit("g = 0.3", "g = 0.3\neta = -1.3");
    rejects(&src, "eta", "materials.wax.eta", "> 0");
}

#[test]
fn zero_resolution() {
    let src = edit("resolution = [8, 8]", "resolution = [0, 8]");
    rejects(&src, "resolution", "camera.resolution", "between 1 and");
}

#[test]
fn nan_field_of_view() {
    let src = edit("resolution = [8, 8]", "resolution = [8, 8]\nfov = nan");
    rejects(&src, "fov", "camera.fov", "finite");
}

#[test]
fn nan_coefficient() {
    let src = edit("sigma_s = [1.0, 1.0, 1.0]", "sigma_s = [1.0, nan, 1.0]");
    rejects(&src, "sigma_s", "materials.wax.sigma_s", "finite");
}

#[test]
fn infinite_light_position() {
    let src = edit("position = [0.0, 3.0, 3.0]", "position = [0.0, inf, 3.0]");
    rejects(&src, "inf", "lights[0].position", "finite");
}

#[test]
fn nan_g() {
    let src = edit("g = 0.3", "g = nan");
    rejects(&src, "g = nan", "materials.wax.g", "finite");
}

#[test]
fn missing_material_reference() {
    let src = edit("material = \"wax\"", "material = \"marble\"");
    let e = rejects(&src, "marble", "objects[0].material", "marble");
    assert!(e.message.contains("floor, wax"), "{}", e.message);
}

#[test]
fn both_view_steps_and_view_step() {
    let src = edit("spp = 1", "spp = 1\nview_steps = 10\nview_step = 0.1");
    rejects(&src, "view_step = 0.1", "render.view_step", "not both");
}

#[test]
fn both_shadow_steps_and_shadow_step() {
    let src = edit("spp = 1", "spp = 1\nshadow_steps = 10\nshadow_step = 0.1");
    rejects(&src, "shadow_step = 0.1", "render.shadow_step", "not both");
}

#[test]
fn plane_with_translucent_material() {
    let src = edit("material = \"floor\"", "material = \"wax\"");
    let line = line_of(&src, "type = \"plane\"") + 3;
    let e = parse_scene(FILE, &src).unwrap_err();
    assert_eq!((e.line, e.key.as_str()), (line, "objects[1].material"), "{e}");
    assert!(e.message.contains("diffuse"), "{e}");
}

#[test]
fn camera_inside_a_medium() {
    let src = edit("position = [0.0, 0.0, 5.0]", "position = [0.0, 0.0, 0.5]");
    rejects(&src, "position = [0.0, 0.0, 0.5]", "camera.position", "inside");
}

/// The example of `docs/scene-format.md`.
fn docs_example() -> (String, String) {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scene-format.md")).unwrap();
    let start = doc.find("## Example").unwrap();
    let body = &doc[start..];
    let toml_start = body.find("```toml\n").unwrap() + "```toml\n".len();
    let toml_len = body[toml_start..].find("```").unwrap();
    (doc.clone(), body[toml_start..toml_start + toml_len].to_string())
}

#[test]
fn the_documented_example_is_valid_and_every_key_it_fills_is_documented() {
    let (doc, example) = docs_example();
    let loaded = parse_scene("scene-format.md", &example).unwrap_or_else(|e| panic!("{e}"));
    // Every key of the complete (defaults filled) scene has a row in the reference.
    let full = toml::to_string(&loaded.desc).unwrap();
    for line in full.lines() {
        let Some((key, _)) = line.split_once(" = ") else {
            continue;
        };
        for k in key.split('.') {
            assert!(doc.contains(&format!("`{}`", k.trim())), "key {k:?} is not documented");
        }
    }
}

// Issue 12, item 3: finite but huge numbers are refused by the documented coordinate,
// length and frequency bounds, before they overflow in the BVH build or the noise crate.

#[test]
fn sphere_centre_near_f32_max() {
    let src = edit("radius = 1.0", "radius = 1.0\ncentre = [3.4e38, 0.0, 0.0]");
    rejects(&src, "3.4e38", "objects[0].centre", "coordinate bound");
}

#[test]
fn huge_radius_beside_another_object() {
    let src = edit("radius = 1.0", "radius = 1e20");
    rejects(&src, "1e20", "objects[0].radius", "length bound");
}

#[test]
fn huge_light_position() {
    let src = edit("position = [0.0, 3.0, 3.0]", "position = [0.0, 3e38, 3.0]");
    rejects(&src, "3e38", "lights[0].position", "coordinate bound");
}

#[test]
fn huge_fbm_frequency() {
    let src = edit("g = 0.3", "g = 0.3\ndensity = { type = \"fbm\", frequency = 1e30 }");
    rejects(&src, "1e30", "materials.wax.density.frequency", "top octave");
}

#[test]
fn huge_fbm_lacunarity() {
    let src = edit("g = 0.3", "g = 0.3\ndensity = { type = \"fbm\", lacunarity = 1e30 }");
    rejects(&src, "1e30", "materials.wax.density.lacunarity", "top octave");
}

#[test]
fn huge_cache_voxel_size() {
    let src = edit("spp = 1", "spp = 1\ncache_voxel_size = 1e30");
    rejects(&src, "1e30", "render.cache_voxel_size", "length bound");
}

// Issue 12, item 5: the work of a render is bounded.

#[test]
fn view_steps_times_shadow_steps_is_bounded() {
    let src = edit("spp = 1", "spp = 1\nview_steps = 1000000\nshadow_steps = 1000000");
    let e = rejects(&src, "shadow_steps", "render.shadow_steps", "view_steps * shadow_steps");
    assert!(e.message.contains("1000000000000"), "{e}");
}

// Issue 12, item 6: over-long arrays in `[camera]` and `[render]` are refused, as in
// `[[lights]]` and `[materials]`, instead of being cut silently.

#[test]
fn over_long_camera_position() {
    let src = edit("position = [0.0, 0.0, 5.0]", "position = [0.0, 0.0, 5.0, 1.0]");
    rejects(&src, "5.0, 1.0", "camera.position", "invalid length 4");
}

#[test]
fn over_long_resolution() {
    let src = edit("resolution = [8, 8]", "resolution = [8, 4, 3, 4]");
    rejects(&src, "resolution", "camera.resolution", "invalid length 4");
}

#[test]
fn over_long_render_background() {
    let src = edit("spp = 1", "spp = 1\nbackground = [0.5, 0.5, 0.5, 0.5]");
    rejects(&src, "background", "render.background", "invalid length 4");
}

#[test]
fn a_colour_given_as_an_array_says_a_table_is_expected() {
    let src = edit("g = 0.3", "g = 0.3\ncolour = [0.9, 0.5, 0.3]");
    let e = rejects(
        &src,
        "colour =",
        "materials.wax.colour",
        "expected a table with a `type`",
    );
    assert!(
        e.message
            .contains("colour = { type = \"constant\", value = [0.9, 0.5, 0.3] }")
            && !e.message.contains("variant"),
        "{e}"
    );
}

#[test]
fn one_number_where_three_are_expected_says_so() {
    let src = edit("intensity = [10.0, 10.0, 10.0]", "intensity = 60");
    let e = rejects(
        &src,
        "intensity = 60",
        "lights[0].intensity",
        "expected an array of 3 numbers",
    );
    assert!(
        e.message.contains("intensity = [60, 60, 60]") && e.message.contains("got `60`"),
        "{e}"
    );
    let src = edit("sigma_a = [0.1, 0.1, 0.1]", "sigma_a = 0.1");
    rejects(
        &src,
        "sigma_a = 0.1",
        "materials.wax.sigma_a",
        "expected an array of 3 numbers",
    );
}
