//! A render's identity (issue 23; issue 25's items 2 and 7): the header's scene hash is the
//! fingerprint of the scene's description and the bytes of every file it names, so `merge`
//! refuses tiles rendered before and after an edit of a mesh, a VDB grid, an environment map
//! or a named cache file, even one inside the same bounds; and it is the same for identical
//! inputs across runs, thread counts, tiles, frames and renamed files. The command line's
//! overrides go through the description, so an override out of the file's range is refused
//! naming the flag.

use std::path::Path;

use glam::IVec3;
use translucent::field::grid::file::write_grid;
use translucent::field::grid::CacheKey;
use translucent::field::DensityField;
use translucent::image::exr_io::read_exr_meta;
use translucent::scene::load_scene;
use translucent::spectrum::Rgb;
use translucent::vdb::{GridTree, Transform, Tree, VdbFile, VdbGrid};

use crate::util::{fails, ok};

/// A cube of side 2 about the origin whose +z face is a fan around a centre vertex (`v 0 0
/// CENTRE_Z`): moving that vertex inward edits the mesh inside the same bounds.
fn cube_obj(centre_z: f32) -> String {
    format!(
        "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\nv 0 0 {centre_z}\n\
         f 1 3 2\nf 1 4 3\nf 5 6 9\nf 6 7 9\nf 7 8 9\nf 8 5 9\nf 1 2 6\nf 1 6 5\n\
         f 4 8 7\nf 4 7 3\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n"
    )
}

/// A small VDB density grid; voxel (0, 0, 0) holds `centre`.
fn write_vdb(path: &Path, centre: f32) {
    let mut voxels = Vec::new();
    for z in -3..3 {
        for y in -3..3 {
            for x in -3..3 {
                let p = IVec3::new(x, y, z);
                let v = if p == IVec3::ZERO {
                    centre
                } else {
                    0.5 + 0.01 * (x + y + z) as f32
                };
                voxels.push((p, v));
            }
        }
    }
    let transform = Transform::ScaleTranslate {
        scale: glam::DVec3::splat(0.1),
        translation: glam::DVec3::ZERO,
    };
    let tree = Tree::from_active_voxels(0.0f32, voxels);
    let grid = VdbGrid::new("density", transform, GridTree::Float(tree.into()));
    VdbFile::new(vec![grid]).write(path).unwrap();
}

/// A 16 x 8 sky whose texel (3, 2) is `bright`.
fn write_sky(path: &Path, bright: f32) {
    crate::environment::write_map(path, 16, 8, |i, j| {
        if (i, j) == (3, 2) {
            Rgb::splat(bright)
        } else {
            Rgb::new(0.2, 0.3, 0.5) * (1.0 + 0.1 * j as f32)
        }
    });
}

/// The grid of a VDB with centre `centre`, as a `.tcache` file (a named cache: `type =
/// "grid"`).
fn write_named_cache(dir: &Path, path: &Path, centre: f32) {
    write_vdb(&dir.join("for-cache.vdb"), centre);
    let src = "[camera]\nposition = [0, 0, 9]\n[materials.m]\ntype = \"translucent\"\nsigma_t = [1, 1, 1]\n\
               albedo = [0.5, 0.5, 0.5]\ndensity = { type = \"vdb\", path = \"for-cache.vdb\" }\n\
               [[objects]]\ntype = \"volume\"\nmaterial = \"m\"\n";
    let file = dir.join("for-cache.toml");
    std::fs::write(&file, src).unwrap();
    let loaded = load_scene(&file).unwrap_or_else(|e| panic!("{e:#}"));
    let medium = loaded.scene.objects()[0].medium().unwrap();
    let DensityField::Grid(g) = medium.density() else {
        panic!("a VDB density loads as a grid")
    };
    write_grid(path, g.as_ref(), &CacheKey::default()).unwrap();
}

/// The scene: a VDB volume, a volume of a named density cache, a diffuse mesh, lit by an
/// environment map and a point light; 8 x 6 pixels.
fn scene_toml(vdb: &str, cache: &str, mesh: &str, map: &str) -> String {
    format!(
        r#"
[camera]
position = [0, 0.5, 9]
look_at = [0, 0, 0]
fov = 40
resolution = [8, 6]
[render]
spp = 1
view_steps = 4
shadow_steps = 4
[[lights]]
type = "environment"
map = "{map}"
[[lights]]
type = "point"
position = [2, 3, 4]
intensity = [10, 10, 10]
[materials.cloud]
type = "translucent"
sigma_t = [4, 4, 4]
albedo = [0.9, 0.9, 0.9]
density = {{ type = "vdb", path = "{vdb}" }}
[materials.cached]
type = "translucent"
sigma_t = [4, 4, 4]
albedo = [0.9, 0.9, 0.9]
eta = 1.0
density = {{ type = "grid", path = "{cache}" }}
[materials.grey]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
[[objects]]
type = "volume"
translate = [-2, 0, 0]
material = "cloud"
[[objects]]
type = "volume"
translate = [0, 1.5, 0]
material = "cached"
[[objects]]
type = "mesh"
path = "{mesh}"
translate = [2, 0, 0]
scale = 0.6
material = "grey"
"#
    )
}

/// A folder with the scene `s.toml` and its four files.
fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_vdb(&d.join("cloud.vdb"), 0.9);
    write_named_cache(d, &d.join("named.tcache"), 0.7);
    std::fs::write(d.join("cube.obj"), cube_obj(1.0)).unwrap();
    write_sky(&d.join("sky.exr"), 8.0);
    std::fs::write(
        d.join("s.toml"),
        scene_toml("cloud.vdb", "named.tcache", "cube.obj", "sky.exr"),
    )
    .unwrap();
    dir
}

/// Renders tile `tile` of 2 of `scene` into `out` (procedural, reproducible) with `extra`.
fn render_tile(dir: &Path, scene: &str, tile: u32, out: &str, extra: &[&str]) {
    let t = format!("{tile}/2");
    let mut args = vec![
        "render",
        scene,
        "--tile",
        &t,
        "--cache",
        "off",
        "--light-cache",
        "off",
        "--no-png",
        "--reproducible",
        "-q",
        "-o",
        out,
    ];
    args.extend_from_slice(extra);
    ok(dir, &args);
}

fn scene_hash(dir: &Path, exr: &str) -> String {
    let meta = read_exr_meta(&dir.join(exr)).unwrap();
    assert_eq!(
        meta.attributes.get("sceneHashVersion").map(|v| format!("{v:?}")),
        Some("Int(2)".into())
    );
    meta.text("sceneHash").unwrap().to_string()
}

fn fingerprint(dir: &Path) -> u128 {
    load_scene(&dir.join("s.toml"))
        .unwrap_or_else(|e| panic!("{e:#}"))
        .fingerprint
        .hash()
}

/// Tile 0, then `edit` of one file, then tile 1: the fingerprint changes and merge refuses
/// tile 1 by name.
fn edit_between_tiles(edit: impl FnOnce(&Path)) {
    let dir = setup();
    let d = dir.path();
    let before = fingerprint(d);
    render_tile(d, "s.toml", 0, "t0.exr", &[]);
    edit(d);
    assert_ne!(fingerprint(d), before, "the edit is not in the fingerprint");
    render_tile(d, "s.toml", 1, "t1.exr", &[]);
    let err = fails(d, &["merge", "t0.exr", "t1.exr", "-o", "m.exr", "--no-png"]);
    assert!(
        err.contains("t1.exr: a tile of another scene or other settings"),
        "{err}"
    );
    assert!(!d.join("m.exr").exists());
}

#[test]
fn a_mesh_edited_inside_its_bounds_is_another_scene() {
    edit_between_tiles(|d| std::fs::write(d.join("cube.obj"), cube_obj(0.8)).unwrap());
}

#[test]
fn a_vdb_with_one_voxel_edited_is_another_scene() {
    edit_between_tiles(|d| write_vdb(&d.join("cloud.vdb"), 0.95));
}

#[test]
fn an_edited_environment_map_is_another_scene() {
    edit_between_tiles(|d| write_sky(&d.join("sky.exr"), 8.5));
}

#[test]
fn an_edited_named_cache_is_another_scene() {
    edit_between_tiles(|d| write_named_cache(d, &d.join("named.tcache"), 0.75));
}

/// Identical inputs: one hash for two runs, 1 and 2 threads, both tiles, renamed and moved
/// files and the scene file elsewhere; the tiles merge.
#[test]
fn identical_inputs_have_one_identity() {
    let dir = setup();
    let d = dir.path();
    render_tile(d, "s.toml", 0, "t0.exr", &["-j", "1"]);
    render_tile(d, "s.toml", 1, "t1.exr", &["-j", "2"]);
    render_tile(d, "s.toml", 1, "again.exr", &["-j", "1"]);
    let h = scene_hash(d, "t0.exr");
    assert_eq!(scene_hash(d, "t1.exr"), h);
    assert_eq!(scene_hash(d, "again.exr"), h);
    assert_eq!(
        std::fs::read(d.join("t1.exr")).unwrap(),
        std::fs::read(d.join("again.exr")).unwrap()
    );
    ok(d, &["merge", "t0.exr", "t1.exr", "-o", "m.exr", "--no-png"]);

    // Every file renamed, into a subfolder, and the scene file in another folder.
    std::fs::create_dir_all(d.join("moved/assets")).unwrap();
    for (from, to) in [
        ("cloud.vdb", "fog.vdb"),
        ("named.tcache", "c2.tcache"),
        ("cube.obj", "box.obj"),
        ("sky.exr", "env.exr"),
    ] {
        std::fs::copy(d.join(from), d.join("moved/assets").join(to)).unwrap();
    }
    let moved = scene_toml("assets/fog.vdb", "assets/c2.tcache", "assets/box.obj", "assets/env.exr");
    std::fs::write(d.join("moved/elsewhere.toml"), moved).unwrap();
    render_tile(d, "moved/elsewhere.toml", 1, "moved.exr", &[]);
    assert_eq!(scene_hash(d, "moved.exr"), h);
    ok(d, &["merge", "t0.exr", "moved.exr", "-o", "m2.exr", "--no-png"]);
}

/// Every frame of an animation has one scene hash (the frame is the header's `frame`), and
/// merge still refuses tiles of two frames (by that header).
#[test]
fn the_frames_of_one_job_share_the_hash_and_do_not_merge() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.toml"), crate::tiles::TURNTABLE).unwrap();
    render_tile(d, "s.toml", 0, "f1.exr", &["--frame", "1"]);
    render_tile(d, "s.toml", 1, "f2.exr", &["--frame", "2"]);
    render_tile(d, "s.toml", 1, "f1b.exr", &["--frame", "1"]);
    assert_eq!(scene_hash(d, "f1.exr"), scene_hash(d, "f2.exr"));
    let err = fails(d, &["merge", "f1.exr", "f2.exr", "-o", "m.exr", "--no-png"]);
    assert!(err.contains("f2.exr") && err.contains("header"), "{err}");
    ok(d, &["merge", "f1.exr", "f1b.exr", "-o", "m.exr", "--no-png"]);
}

/// Each flag that stands for a scene key, out of the file's range, is refused naming the flag
/// and the key, before anything is rendered.
#[test]
fn every_override_out_of_range_is_refused_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.toml"), crate::tiles::TURNTABLE).unwrap();
    let cases: [(&[&str], &str); 12] = [
        // A negative value with a space is the flag's value, not a short flag `-6`.
        (&["--spp", "-64"], "invalid value '-64' for '--spp <SPP>'"),
        (
            &["--spp", "4294967295"],
            "--spp 4294967295: render.spp: must be in [1, 1048576]",
        ),
        (&["--spp", "0"], "--spp 0: render.spp: must be in [1, 1048576]"),
        (
            &["--exposure", "65"],
            "--exposure 65: render.exposure: must be in [-64, 64] stops",
        ),
        (
            &["--exposure", "-inf"],
            "--exposure -inf: render.exposure: must be a finite number",
        ),
        (
            &["--exposure", "NaN"],
            "--exposure NaN: render.exposure: must be a finite number",
        ),
        (
            &["--size", "0x4"],
            "--size 0x4: camera.resolution: must be between 1 and 32768",
        ),
        (
            &["--size", "4x40000"],
            "--size 4x40000: camera.resolution: must be between 1 and 32768",
        ),
        (
            &["--cache-resolution", "1"],
            "--cache-resolution 1: render.cache_resolution: must be in [2, 4096]",
        ),
        (
            &["--cache-voxel-size", "0"],
            "--cache-voxel-size 0: render.cache_voxel_size:",
        ),
        (
            &["--light-cache-resolution", "1025"],
            "--light-cache-resolution 1025: render.light_cache_resolution: must be in [2, 1024]",
        ),
        (&["--aov", "Q"], "--aov: no AOV \"Q\""),
    ];
    for (flags, want) in cases {
        let mut args = vec!["render", "s.toml", "-o", "x.exr", "-q"];
        args.extend_from_slice(flags);
        let err = fails(d, &args);
        assert!(err.contains(want), "{flags:?}: {err}");
        assert!(!d.join("x.exr").exists());
    }
    // bake's own names for the cache flags.
    for (flags, want) in [
        (
            ["--resolution", "5000"],
            "--resolution 5000: render.cache_resolution: must be in [2, 4096]",
        ),
        (["--voxel-size", "0"], "--voxel-size 0: render.cache_voxel_size:"),
    ] {
        let mut args = vec!["bake", "s.toml", "-o", "c", "-q"];
        args.extend_from_slice(&flags);
        let err = fails(d, &args);
        assert!(err.contains(want), "{flags:?}: {err}");
    }
}
