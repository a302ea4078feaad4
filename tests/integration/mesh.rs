//! Triangle meshes end to end: the bunny with a procedural fbm density, rendered procedurally
//! and from a baked cache. The cache holds bricks only inside the bunny (far fewer than its
//! bounding box), and the cached render agrees with the procedural one within the bounds the
//! cache tests state for the default sphere (relative RMSE < 0.5 %, max relative error < 5 %).

use translucent::image::metrics::compare;
use translucent::prepare::{prepare_fields, CacheMode, PrepareOptions, Prepared};
use translucent::render::render;
use translucent::scene::{parse_scene, LoadedScene};

/// The bunny at scale 0.2 with an fbm density; its frequency is per model-file unit (0.3 per
/// file unit is 1.5 per scene unit), since fields follow the object's scale.
fn bunny_scene(translate: &str, rotate: &str) -> LoadedScene {
    let obj = concat!(env!("CARGO_MANIFEST_DIR"), "/volumes/bunny.obj");
    let src = format!(
        "[camera]\nposition = [0, 0.6, 6.5]\nfov = 30\nresolution = [40, 40]\n\
         [render]\nview_steps = 24\nshadow_steps = 16\nspp = 1\nseed = 3\ncache_resolution = 96\n\
         [[lights]]\ntype = \"point\"\nposition = [-3, 3, 4]\nintensity = [30, 30, 30]\n\
         [materials.marble]\ntype = \"translucent\"\nsigma_s = [2.6, 2.7, 2.9]\nsigma_a = [0.03, 0.05, 0.09]\n\
         density = {{ type = \"fbm\", octaves = 4, frequency = 0.3, seed = 7, offset = 0.6, scale = 0.8, min = 0.05, max = 1.5 }}\n\
         [[objects]]\ntype = \"mesh\"\npath = \"{obj}\"\ntranslate = {translate}\nrotate = {rotate}\nscale = 0.2\nmaterial = \"marble\"\n"
    );
    parse_scene("bunny-test.toml", &src).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn bunny_cache_is_sparse_and_renders_like_the_procedural_density() {
    let dir = tempfile::tempdir().unwrap();
    let procedural = bunny_scene("[0.1, -1, 0]", "[0, 20, 0]");
    let reference = render(&Prepared::procedural(procedural.scene.clone()), None);
    assert!(reference.stats.noise_evals > 0);

    let mut cached = bunny_scene("[0.1, -1, 0]", "[0, 20, 0]");
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        force_bake: false,
        ..Default::default()
    };
    let reports = prepare_fields(&mut cached.scene, &opts).unwrap();
    assert_eq!(reports.len(), 1, "the density is baked");
    let r = &reports[0];
    let needed = r.allocated_bricks + r.tile_bricks;
    assert!(needed * 2 < r.table_bricks, "{needed} of {} bricks", r.table_bricks);

    let out = render(&Prepared::procedural(cached.scene.clone()), None);
    assert_eq!(out.stats.noise_evals, 0, "a cached render evaluates no noise");
    let e = compare(
        out.film.layer("single").unwrap(),
        reference.film.layer("single").unwrap(),
    );
    assert!(
        e.relative_rmse < 0.005,
        "relative RMSE {:.4} %",
        e.relative_rmse * 100.0
    );
    assert!(e.max_rel < 0.05, "max relative error {:.3} %", e.max_rel * 100.0);

    // Moving or turning the bunny reuses the cache: its field turns with it, so its object
    // space (the model file's) is unchanged (issue 16).
    let mut moved = bunny_scene("[0.5, -1, 0.3]", "[0, 20, 0]");
    let reports = prepare_fields(&mut moved.scene, &opts).unwrap();
    assert!(reports.iter().all(|r| r.baked.is_none()), "moved: {reports:?}");
    let mut turned = bunny_scene("[0.1, -1, 0]", "[0, 30, 0]");
    let reports = prepare_fields(&mut turned.scene, &opts).unwrap();
    assert!(reports.iter().all(|r| r.baked.is_none()), "turned: {reports:?}");
}
