//! Light caches: light-cached vs marched renders (both from density caches) on the default
//! scene, an opaque occluder whose shadow edge crosses the medium, a translucent coloured
//! occluder and the torus (shadow rays that leave and re-enter); the interpolation error's
//! convergence with the voxel size; staleness of keys; corrupt and truncated files; the
//! counters of a fully cached render.
//!
//! Stated bound (also in docs/light-cache.md): relative RMSE of the single-scattering image at
//! most 0.5 % at the default light-cache resolution on each of the four scenes.

use std::path::Path;

use glam::Vec3;
use translucent::image::metrics::compare;
use translucent::integrator::light_cache::LightCache;
use translucent::integrator::light_connection::{deliver, Marched};
use translucent::integrator::Context;
use translucent::prepare::light_cache::{light_key, LightCacheKind};
use translucent::prepare::{prepare, CacheMode, PrepareOptions, Prepared};
use translucent::render::{render, RenderOutput};
use translucent::sampling::Pcg32;
use translucent::scene::{parse_scene, Scene, DEFAULT_SCENE};
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

/// `scene` prepared with density caches in `dir`, and light caches there too when `lit`.
fn prepared(scene: Scene, dir: &Path, lit: bool) -> Prepared {
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.to_path_buf()),
        light_cache: if lit {
            CacheMode::Dir(dir.to_path_buf())
        } else {
            CacheMode::Off
        },
        ..Default::default()
    };
    prepare(scene, &opts).unwrap_or_else(|e| panic!("{e:#}"))
}

/// Renders `src` marched and light-cached; returns both and the error of the single layer.
fn both(src: &str, size: u32, spp: u32) -> (RenderOutput, RenderOutput, f64) {
    let dir = tempfile::tempdir().unwrap();
    let loaded = parse_scene("test.toml", src).unwrap_or_else(|e| panic!("{e}"));
    let mut scene = loaded.scene;
    let c = &loaded.desc.camera;
    scene.camera =
        translucent::camera::Camera::new(c.position.into(), c.look_at.into(), c.up.into(), c.fov, size, size);
    scene.settings.spp = spp;
    let marched = render(&prepared(scene.clone(), dir.path(), false), None);
    let cached = render(&prepared(scene, dir.path(), true), None);
    let e = compare(
        cached.film.layer("single").unwrap(),
        marched.film.layer("single").unwrap(),
    );
    (marched, cached, e.relative_rmse)
}

fn assert_close(name: &str, src: &str) {
    let (marched, cached, e) = both(src, 48, 2);
    println!("{name}: relative RMSE {:.3} %", e * 100.0);
    assert!(marched.stats.shadow_marches > 0);
    assert!(e <= 0.005, "{name}: relative RMSE {:.3} % > 0.5 %", e * 100.0);
    assert_eq!(cached.stats.shaded_points, marched.stats.shaded_points, "{name}");
}

#[test]
fn default_scene_light_cached_matches_marched_with_no_shadow_march_or_noise() {
    let (marched, cached, e) = both(DEFAULT_SCENE, 48, 2);
    println!("default scene: relative RMSE {:.3} %", e * 100.0);
    assert!(e <= 0.005, "relative RMSE {:.3} %", e * 100.0);
    let s = &cached.stats;
    // Shadow rays are marched only by lookups in cells above the error bound, one each.
    assert_eq!(
        s.shadow_marches, s.light_cache_exact,
        "marches only where the cache's estimate says"
    );
    assert!(
        s.light_cache_exact * 50 < s.light_cache_lookups,
        "{} of {}",
        s.light_cache_exact,
        s.light_cache_lookups
    );
    assert_eq!(s.noise_evals, 0, "and evaluates no noise");
    // One lookup per light per view step and per equiangular point of the light
    // (`view_sampling = "mis"`): 3 lights x (100 view steps + 50 equiangular points).
    let per_point = s.light_cache_lookups as f64 / s.shaded_points as f64;
    assert!((per_point - 450.0).abs() < 1.0, "{per_point}");
    assert!(marched.stats.shadow_marches as f64 / marched.stats.shaded_points as f64 > 449.0);
    // At most 1.5 % of the paper's 30,101 evaluations for the lights.
    assert!(per_point <= 451.0);
}

const SPHERE_SCENE: &str = r#"
[camera]
position = [0.0, 0.0, 5.0]
fov = 30.0
[render]
view_steps = 48
shadow_steps = 48
seed = 3
light_path = "refracted"
[[lights]]
type = "point"
position = [0.3, 4.0, 0.5]
intensity = [40.0, 40.0, 40.0]
[materials.wax]
type = "translucent"
sigma_s = [2.0, 2.2, 2.4]
sigma_a = [0.05, 0.1, 0.2]
g = 0.3
eta = 1.3
roughness = 0.3
density = { type = "fbm", octaves = 3, frequency = 1.0, seed = 2, offset = 0.7, scale = 0.6, min = 0.1, max = 1.4 }
[materials.black]
type = "diffuse"
albedo = [0.0, 0.0, 0.0]
[materials.red_glass]
type = "translucent"
sigma_a = [0.2, 3.0, 3.0]
sigma_s = [0.0, 0.0, 0.0]
eta = 1.2
roughness = 0.0
[[objects]]
type = "sphere"
radius = 1.0
material = "wax"
"#;

#[test]
fn an_opaque_occluder_shadow_edge_across_the_medium() {
    // A small black ball between the light and the sphere: its shadow falls across the medium.
    let src = format!(
        "{SPHERE_SCENE}[[objects]]\ntype = \"sphere\"\ncentre = [0.15, 2.0, 0.25]\nradius = 0.3\nmaterial = \"black\"\n"
    );
    assert_close("opaque occluder", &src);
}

#[test]
fn a_translucent_coloured_occluder() {
    let src = format!(
        "{SPHERE_SCENE}[[objects]]\ntype = \"sphere\"\ncentre = [0.15, 2.2, 0.25]\nradius = 0.45\nmaterial = \"red_glass\"\n"
    );
    assert_close("red glass occluder", &src);
}

/// The exact connection's cache (`light_path = "exact"`, eta 1.3 and the default scene's 1.4)
/// against the exact connection marched: the default scene, the opaque occluder's shadow edge
/// across the medium (the lensed light's fold caustic inside the sphere besides).
#[test]
fn the_exact_connection_cached_matches_marched() {
    // Smooth boundaries: a rough one has no light caches (its connection is marched), and the
    // comparison would be of the march with itself.
    let exact = |src: &str| {
        let s = src.replace("light_path = \"refracted\"", "light_path = \"exact\"");
        let smooth = s
            .replace("roughness = 0.25", "roughness = 0.0")
            .replace("roughness = 0.3", "roughness = 0.0");
        assert_ne!(smooth, s, "a roughness line to replace");
        smooth
    };
    let default = exact(DEFAULT_SCENE);
    assert!(default.contains("light_path = \"exact\""));
    assert_close("default scene, exact connection", &default);
    let occluded = exact(&format!(
        "{SPHERE_SCENE}[[objects]]\ntype = \"sphere\"\ncentre = [0.15, 2.0, 0.25]\nradius = 0.3\nmaterial = \"black\"\n"
    ));
    assert_close("opaque occluder, exact connection", &occluded);
}

#[test]
fn the_torus_with_shadow_rays_that_re_enter() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("volumes/torus.toml");
    let src = std::fs::read_to_string(&path).unwrap();
    let src = src.replace(
        "path = \"torus.obj\"",
        &format!("path = {:?}", path.with_file_name("torus.obj")),
    );
    // A smooth boundary: the rough connection marched is too noisy at 2 samples for a per-pixel
    // bound (the rough cache is measured against it by blocks, in rough_light_cache.rs).
    assert!(src.contains("roughness = 0.15"), "torus.toml's roughness line");
    let src = src.replace("roughness = 0.15", "roughness = 0.0");
    assert_close("torus", &src);
}

/// The cache's value at random interior points against the connection marched exactly (a
/// constant density, where the march has no error). The mean absolute error of the trilinear
/// value falls about 2x per halving of the voxel size (measured 2.1x: most of it is the band of
/// width `h` along the grazing exits, where the Fresnel factor falls to 0 steeply; the smooth
/// part falls 4x); what a lookup delivers, with the cells above the error bound computed
/// (`integrator::cell_error`), is 4 to 6 times closer at every resolution and falls at least
/// 4x from 12 to 48 voxels across. (At 12 voxels across 58 % of the cells a lookup reaches are
/// flagged, so a render marches the light; the baked file is measured all the same.)
#[test]
fn interpolation_error_falls_with_the_voxel_size() {
    let src = SPHERE_SCENE.replace(
        "density = { type = \"fbm\", octaves = 3, frequency = 1.0, seed = 2, offset = 0.7, scale = 0.6, min = 0.1, max = 1.4 }",
        "",
    );
    let dir = tempfile::tempdir().unwrap();
    let (mut errors, mut delivered) = (Vec::new(), Vec::new());
    for res in [12u32, 24, 48] {
        let mut scene = parse_scene("t.toml", &src).unwrap().scene;
        scene.settings.light_cache_resolution = res;
        let p = prepared(scene, dir.path(), true);
        let scene = p.scene();
        let m = scene.objects()[0].medium().unwrap();
        // The baked file itself: at 12 voxels across most cells a lookup reaches are flagged,
        // so the render marches the light (`MAX_FLAGGED_FRACTION`), but the values are measured.
        let r = &p.light_reports()[0];
        println!(
            "resolution {res}: {:?}, {} of {} reached cells flagged",
            r.kind, r.flagged_cells, r.reached_cells
        );
        let (grid, _) = translucent::field::grid::file::read_grid::<[f32; 4]>(&r.path).unwrap();
        let cache = &LightCache::new(std::sync::Arc::new(grid), m.sigma_t(), m.density_bound(), true);
        let mut rng = Pcg32::new(5, 5);
        let (mut sum, mut sum_delivered, mut n) = (0.0f64, 0.0f64, 0);
        while n < 4000 {
            let x = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
            if x.length() >= 0.999 {
                continue;
            }
            n += 1;
            let ls = scene.lights[0].sample(x, glam::Vec2::ZERO).unwrap();
            let (mut r, mut st) = (Pcg32::new(1, 1), Stats::default());
            let ctx = &mut Context::new(scene, &mut r, &mut st);
            let mut exact = Marched {
                density: &translucent::field::ConstantDensity { value: 1.0 },
                cut: f32::INFINITY,
                evals: 0,
                offset: None,
            };
            let light = &scene.lights[0];
            let want = deliver(ctx, 0, m, x, light, &ls, glam::Vec2::ZERO, &mut exact).total();
            let v = cache.grid().sample(x);
            let interpolated = translucent::spectrum::transmittance(m.sigma_t() * v.x.max(0.0))
                * Rgb::new(v.y, v.z, v.w)
                * ls.irradiance;
            sum += ((interpolated - want).abs() / ls.irradiance).max_element() as f64;
            // (The cache marches with `exact` where it computes the connection.)
            let (got, _) = cache.delivered(ctx, 0, m, Vec3::ZERO, x, light, &ls, &mut exact);
            sum_delivered += ((got.total() - want).abs() / ls.irradiance).max_element() as f64;
        }
        errors.push(sum / n as f64);
        delivered.push(sum_delivered / n as f64);
    }
    println!("mean error at resolution 12, 24, 48: trilinear {errors:?}, delivered {delivered:?}");
    assert!(
        errors[0] / errors[1] >= 1.8 && errors[1] / errors[2] >= 1.8,
        "{errors:?}"
    );
    assert!(
        delivered[0] / delivered[1] >= 1.5 && delivered[1] / delivered[2] >= 1.5 && delivered[0] / delivered[2] >= 4.0,
        "{delivered:?}"
    );
    for (d, e) in delivered.iter().zip(&errors) {
        assert!(d <= e, "delivered {delivered:?} against trilinear {errors:?}");
    }
}

/// Edits of the occluded sphere scene that change a light cache's values, and the key
/// parameter each one changes: a moved light, a moved occluder, another density seed, other
/// shadow steps, another light path.
const STALE_CASES: [(&str, &str, &str); 5] = [
    (
        "position = [0.3, 4.0, 0.5]",
        "position = [0.3, 4.5, 0.5]",
        "light.position",
    ),
    (
        "centre = [0.15, 2.0, 0.25]",
        "centre = [0.15, 2.1, 0.25]",
        "scene.object1.origin",
    ),
    ("seed = 2, offset", "seed = 9, offset", "object.density.seed"),
    ("shadow_steps = 48", "shadow_steps = 40", "render.shadow"),
    (
        "light_path = \"refracted\"",
        "light_path = \"straight\"",
        "render.light_path",
    ),
];

fn key_of(src: &str) -> translucent::field::grid::CacheKey {
    let scene = parse_scene("t.toml", src).unwrap().scene;
    light_key(&scene, 0, 0, 0.02)
}

/// Everything that determines a light cache's values is in its key, and a changed parameter
/// is named: a moved light, a moved occluder, another density seed, other shadow steps and
/// another light path. Intensity and colour are not (they are applied at the lookup).
#[test]
fn keys_change_with_every_parameter_that_changes_the_values() {
    let occluded = format!(
        "{SPHERE_SCENE}[[objects]]\ntype = \"sphere\"\ncentre = [0.15, 2.0, 0.25]\nradius = 0.3\nmaterial = \"black\"\n"
    );
    let base = key_of(&occluded);
    for (from, to, param) in STALE_CASES {
        let other = key_of(&occluded.replacen(from, to, 1));
        assert_ne!(other.hash_hex(), base.hash_hex(), "{param}");
        let why = other.mismatch(&base).unwrap();
        assert!(why.contains(param), "{param}: {why}");
    }
    let brighter = key_of(&occluded.replace("intensity = [40.0, 40.0, 40.0]", "intensity = [80.0, 60.0, 40.0]"));
    assert_eq!(brighter.hash_hex(), base.hash_hex());
    let recoloured = key_of(&SPHERE_SCENE.replace(
        "sigma_s = [2.0, 2.2, 2.4]",
        "sigma_s = [2.0, 2.2, 2.4]\ncolour = { type = \"constant\", value = [1, 0.5, 0.5] }",
    ));
    assert_eq!(recoloured.hash_hex(), key_of(SPHERE_SCENE).hash_hex());
}

/// Auto mode: a second preparation loads what the first baked; a corrupted or truncated file
/// is re-baked, saying why, and never used.
#[test]
fn corrupt_and_truncated_light_caches_are_rebaked_not_used() {
    let dir = tempfile::tempdir().unwrap();
    let mut scene = parse_scene("t.toml", SPHERE_SCENE).unwrap().scene;
    scene.settings.light_cache_resolution = 16;
    let first = prepared(scene.clone(), dir.path(), true);
    let r = &first.light_reports()[0];
    assert!(r.baked.is_some() && r.rebake_reason.is_none());
    let again = prepared(scene.clone(), dir.path(), true);
    assert!(again.light_reports()[0].baked.is_none(), "loaded, not baked");
    // Auto mode re-bakes for a moved light (another key, so another file), and the old file
    // stays valid for the old placement.
    let mut moved = parse_scene("t.toml", &SPHERE_SCENE.replace("[0.3, 4.0, 0.5]", "[0.3, 4.5, 0.5]"))
        .unwrap()
        .scene;
    moved.settings.light_cache_resolution = 16;
    let m = prepared(moved, dir.path(), true);
    assert!(m.light_reports()[0].baked.is_some() && m.light_reports()[0].path != r.path);
    let path = r.path.clone();
    let bytes = std::fs::read(&path).unwrap();
    let mut flipped = bytes.clone();
    let n = flipped.len();
    flipped[n - 40] ^= 0x10;
    std::fs::write(&path, &flipped).unwrap();
    let rebaked = prepared(scene.clone(), dir.path(), true);
    let why = rebaked.light_reports()[0].rebake_reason.clone().unwrap();
    assert!(why.contains("checksum"), "{why}");
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let rebaked = prepared(scene, dir.path(), true);
    let why = rebaked.light_reports()[0].rebake_reason.clone().unwrap();
    assert!(why.contains("truncated") || why.contains("corrupt"), "{why}");
    assert_eq!(std::fs::read(&path).unwrap(), bytes, "the re-bake writes the same file");
}

/// A light-cache file named in the scene (`[[lights]] cache`): `bake` writes it, `render`
/// reads it, and once the scene has changed (a moved light, a moved occluder, another density
/// seed, other shadow steps, another light path) it is an error naming the parameter, not a
/// silent re-bake.
#[test]
fn an_explicit_stale_light_cache_is_an_error_naming_the_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("key.tcache");
    let occluded = format!(
        "{}[[objects]]\ntype = \"sphere\"\ncentre = [0.15, 2.0, 0.25]\nradius = 0.3\nmaterial = \"black\"\n",
        SPHERE_SCENE.replace(
            "intensity = [40.0, 40.0, 40.0]",
            &format!(
                "intensity = [40.0, 40.0, 40.0]\ncache = {:?}",
                file.display().to_string()
            ),
        )
    );
    let scene_of = |src: &str| {
        let mut s = parse_scene("t.toml", src).unwrap_or_else(|e| panic!("{e}")).scene;
        s.settings.light_cache_resolution = 12;
        s
    };
    // What `translucent bake` does: bake the density cache, then the light caches from it.
    let bake = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        light_cache: CacheMode::Dir(dir.path().to_path_buf()),
        force_bake: true,
        ..Default::default()
    };
    let baked = prepare(scene_of(&occluded), &bake).unwrap();
    assert_eq!(baked.light_reports()[0].path, file);
    assert!(file.exists(), "bake writes the named file");
    let ok = prepared(scene_of(&occluded), dir.path(), true);
    assert!(ok.light_reports()[0].baked.is_none(), "render reads the named file");
    for (from, to, param) in STALE_CASES {
        let opts = PrepareOptions {
            cache: CacheMode::Dir(dir.path().to_path_buf()),
            light_cache: CacheMode::Dir(dir.path().to_path_buf()),
            ..Default::default()
        };
        let e = format!(
            "{:#}",
            prepare(scene_of(&occluded.replacen(from, to, 1)), &opts).unwrap_err()
        );
        // From the density cache the density enters the key by its voxels' hash.
        let param = if param.starts_with("object.density") {
            "object.density.grid"
        } else {
            param
        };
        assert!(e.contains("lights[0].cache") && e.contains(param), "{param}: {e}");
    }
    // A named light cache needs exactly one translucent object to belong to.
    let two = format!("{occluded}[[objects]]\ntype = \"sphere\"\ncentre = [3, 0, 0]\nmaterial = \"wax\"\n");
    let e = parse_scene("t.toml", &two).unwrap_err().to_string();
    assert!(e.contains("lights[0].cache") && e.contains("has 2"), "{e}");
}

/// A sphere light beside the default scene's three point lights: no cache is baked for it (a
/// cache holds light per direction to a delta light), the point lights keep theirs and are
/// looked up, the sphere light's shadow rays are marched, and the cached render matches the
/// marched one within the stated bound.
#[test]
fn sphere_lights_are_marched_beside_cached_point_lights() {
    let src = DEFAULT_SCENE.replace(
        "[[lights]]\ntype = \"point\"            # key light",
        "[[lights]]\ntype = \"sphere\"\nposition = [-2.5, -1.5, 3.0]\nradius = 0.5\npower = [150.0, 150.0, 150.0]\n\n\
         [[lights]]\ntype = \"point\"            # key light",
    );
    assert_ne!(src, DEFAULT_SCENE);
    // A smooth boundary: a rough one has no light caches (its lights are all marched).
    let smooth = src.replace("roughness = 0.25", "roughness = 0.0");
    assert_ne!(smooth, src);
    let src = smooth;
    let dir = tempfile::tempdir().unwrap();
    let scene = parse_scene("test.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene;
    assert!(matches!(scene.lights[0], translucent::light::Light::Sphere { .. }));
    let p = prepared(scene, dir.path(), true);
    let lights: Vec<usize> = p
        .light_reports()
        .iter()
        .filter(|r| !matches!(r.kind, LightCacheKind::Marched { .. }))
        .map(|r| r.light)
        .collect();
    assert_eq!(lights, vec![1, 2, 3], "caches for the point lights only");
    // A compact sphere light over g = 0.4: the SH rule keeps it marched, and says so.
    let marched = &p.light_reports()[0];
    assert!(
        marched.light == 0 && matches!(marched.kind, LightCacheKind::Marched { choice: Some(c) } if !c.cached),
        "{marched:?}"
    );
    assert_close("sphere light beside point lights", &src);
    let (_, cached, _) = both(&src, 16, 1);
    assert!(cached.stats.light_cache_lookups > 0 && cached.stats.shadow_marches > 0);
}

/// A closed unit cube about the origin as OBJ text, its corners' shading normals all `vn`.
fn cube_obj(vn: [f32; 3]) -> String {
    let mut s = format!("vn {} {} {}\n", vn[0], vn[1], vn[2]);
    for i in 0..8 {
        let c = |bit: i32| if i & bit != 0 { 0.5 } else { -0.5 };
        s += &format!("v {} {} {}\n", c(1), c(2), c(4));
    }
    // Two outward triangles per face (vertex k = x + 2y + 4z, one-based below).
    for [a, b, c, d] in [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ] {
        let f = |x: i32| format!("{}//1", x + 1);
        s += &format!("f {} {} {}\nf {} {} {}\n", f(a), f(b), f(c), f(a), f(c), f(d));
    }
    s
}

/// A mesh's shading normals set the Fresnel factor where a shadow ray leaves it, so edited
/// `vn` lines give another light-cache key (named `shading_normals`), and the second render
/// bakes instead of reading the first's cache.
#[test]
fn edited_shading_normals_give_another_light_cache_key() {
    let dir = tempfile::tempdir().unwrap();
    let key_with = |vn: [f32; 3]| {
        std::fs::write(dir.path().join("cube.obj"), cube_obj(vn)).unwrap();
        let src = SPHERE_SCENE.replace(
            "type = \"sphere\"\nradius = 1.0",
            "type = \"mesh\"\npath = \"cube.obj\"\nsmooth = true",
        );
        std::fs::write(dir.path().join("s.toml"), src).unwrap();
        let scene = translucent::scene::load_scene(&dir.path().join("s.toml"))
            .unwrap_or_else(|e| panic!("{e:#}"))
            .scene;
        light_key(&scene, 0, 0, 0.05)
    };
    let up = key_with([0.0, 1.0, 0.0]);
    let tilted = key_with([0.0, 0.8, 0.6]);
    assert_eq!(
        up.hash_hex(),
        key_with([0.0, 1.0, 0.0]).hash_hex(),
        "the same normals, the same key"
    );
    assert_ne!(up.hash_hex(), tilted.hash_hex());
    let why = tilted.mismatch(&up).unwrap();
    assert!(why.contains("shading_normals"), "{why}");
}

/// Rewrites the grid of cache file `path` through `edit` (transform, first index, voxels and
/// ranges), with the file's own key and fresh checksums: a forged or buggy writer's file.
fn forge<S: translucent::field::grid::Voxel>(
    path: &Path,
    edit: impl Fn(&mut translucent::field::grid::GridTransform, &mut glam::IVec3, &mut Vec<S>, &mut Vec<f32>),
) {
    use translucent::field::grid::file::{read_grid, write_grid};
    let (g, key) = read_grid::<S>(path).unwrap();
    let (mut t, mut lo, mut data, mut ranges) = (g.transform(), g.index_min(), g.data().to_vec(), g.ranges().to_vec());
    edit(&mut t, &mut lo, &mut data, &mut ranges);
    let forged = translucent::field::grid::SparseGrid::new(
        t,
        lo,
        g.bricks(),
        g.table().to_vec(),
        g.tiles().to_vec(),
        data,
        ranges,
    )
    .unwrap();
    write_grid(path, &forged, &key).unwrap();
}

/// A checksum proves the bytes are the ones written, not the ones a key needs: a light cache
/// with another voxel size (another resolution), a shifted first index or transmission
/// factors above 1, and a density cache with a shifted brick layout, each with its own key and
/// valid checksums, are re-baked (auto mode) with the field named, never used; a named light
/// cache so forged is refused.
#[test]
fn caches_whose_contents_do_not_match_their_key_are_rebaked_or_refused() {
    type Rgba = [f32; 4];
    let dir = tempfile::tempdir().unwrap();
    let mut scene = parse_scene("t.toml", SPHERE_SCENE).unwrap().scene;
    scene.settings.light_cache_resolution = 16;
    let first = prepared(scene.clone(), dir.path(), true);
    let light = first.light_reports()[0].path.clone();
    let density = first.field_reports()[0].path.clone();
    let bytes = std::fs::read(&light).unwrap();
    let rebaked_light = |forgery: &str, field: &str| {
        let p = prepared(scene.clone(), dir.path(), true);
        let r = &p.light_reports()[0];
        let why = r.rebake_reason.clone().unwrap_or_default();
        assert!(r.baked.is_some() && why.contains(field), "{forgery}: {why}");
        assert_eq!(
            std::fs::read(&light).unwrap(),
            bytes,
            "{forgery}: the re-bake mends the file"
        );
    };
    forge::<Rgba>(&light, |t, _, _, _| t.voxel_size = t.voxel_size.map(|h| h * 0.5));
    rebaked_light("half the voxel size", "transform");
    forge::<Rgba>(&light, |_, lo, _, _| lo.x += 1);
    rebaked_light("a shifted first index", "index_min");
    // Doubling the transmission factors keeps every brick's range consistent (checksums and
    // ranges hold), but a factor above 1 is impossible.
    forge::<Rgba>(&light, |_, _, data, ranges| {
        for v in data.iter_mut() {
            v[1] *= 2.0;
        }
        for r in ranges.chunks_exact_mut(8) {
            r[1] *= 2.0;
            r[5] *= 2.0;
        }
    });
    rebaked_light("transmission above 1", "channel 1 outside [0, 1]");

    let density_bytes = std::fs::read(&density).unwrap();
    forge::<f32>(&density, |_, lo, _, _| lo.y -= 8);
    let p = prepared(scene.clone(), dir.path(), true);
    let why = p.field_reports()[0].rebake_reason.clone().unwrap_or_default();
    assert!(
        p.field_reports()[0].baked.is_some() && why.contains("index_min"),
        "{why}"
    );
    assert_eq!(std::fs::read(&density).unwrap(), density_bytes);

    // A named light cache: refused, naming the key and the field.
    let named = dir.path().join("named.tcache");
    let src = SPHERE_SCENE.replace(
        "intensity = [40.0, 40.0, 40.0]",
        &format!(
            "intensity = [40.0, 40.0, 40.0]\ncache = {:?}",
            named.display().to_string()
        ),
    );
    let mut scene = parse_scene("t.toml", &src).unwrap().scene;
    scene.settings.light_cache_resolution = 16;
    let bake = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        light_cache: CacheMode::Dir(dir.path().to_path_buf()),
        force_bake: true,
        ..Default::default()
    };
    prepare(scene.clone(), &bake).unwrap();
    forge::<Rgba>(&named, |_, lo, _, _| lo.z += 2);
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        light_cache: CacheMode::Dir(dir.path().to_path_buf()),
        ..Default::default()
    };
    let e = format!("{:#}", prepare(scene, &opts).unwrap_err());
    assert!(e.contains("lights[0].cache") && e.contains("index_min"), "{e}");
}

/// The fuzz class of issue 25, item 11: forgeries drawn from a fixed seed (the voxel size
/// scaled, the first index moved on one axis, one transmission channel scaled above 1), each
/// with the file's key and valid checksums: every one is re-baked, never used.
#[test]
fn generated_forgeries_of_a_light_cache_are_never_used() {
    type Rgba = [f32; 4];
    let dir = tempfile::tempdir().unwrap();
    let mut scene = parse_scene("t.toml", SPHERE_SCENE).unwrap().scene;
    scene.settings.light_cache_resolution = 12;
    let first = prepared(scene.clone(), dir.path(), true);
    let light = first.light_reports()[0].path.clone();
    let mut rng = Pcg32::new(25, 11);
    for case in 0..24 {
        let kind = rng.next_u32() % 3;
        let axis = (rng.next_u32() % 3) as usize;
        let amount = 1 + (rng.next_u32() % 8) as i32;
        let sign = if rng.next_u32() % 2 == 0 { 1 } else { -1 };
        forge::<Rgba>(&light, |t, lo, data, ranges| match kind {
            0 => t.voxel_size[axis] *= [0.5, 2.0, 1.001][amount as usize % 3],
            1 => lo[axis] += sign * amount,
            _ => {
                let k = 1.5 + amount as f32;
                let c = 1 + axis;
                data.iter_mut().for_each(|v| v[c] *= k);
                for r in ranges.chunks_exact_mut(8) {
                    r[c] *= k;
                    r[4 + c] *= k;
                }
            }
        });
        let p = prepared(scene.clone(), dir.path(), true);
        let r = &p.light_reports()[0];
        let why = r.rebake_reason.clone().unwrap_or_default();
        assert!(
            r.baked.is_some() && why.contains("do not match its key"),
            "case {case} (kind {kind}): {why}"
        );
    }
}
