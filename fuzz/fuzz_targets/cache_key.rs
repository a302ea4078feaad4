//! Fuzz target: a density cache against its key (issue 25, item 11). The input is written
//! where `prepare` looks for the cache of a fixed small scene (a sphere of fbm density), and
//! the scene is prepared (`prepare::prepare`, cache folder mode). Under `--cfg fuzzing` the
//! checksums are not compared (`CHECKSUMS_OFF`), so a forged header reaches the checks of the
//! key: when `prepare` uses the file instead of re-baking it, its header (transform, first
//! index, brick layout, background) must be the bake's, the values finite and >= 0.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use translucent::field::grid::file::read_grid;
use translucent::prepare::{prepare, CacheMode, PrepareOptions, Prepared};
use translucent::scene::parse_scene;

const SCENE: &str = r#"
[camera]
position = [0.0, 0.0, 5.0]
fov = 30.0
[render]
cache_voxel_size = 0.25
[[lights]]
type = "point"
position = [0.3, 4.0, 0.5]
intensity = [40.0, 40.0, 40.0]
[materials.wax]
type = "translucent"
sigma_s = [2.0, 2.2, 2.4]
sigma_a = [0.05, 0.1, 0.2]
density = { type = "fbm", octaves = 2, frequency = 1.0, seed = 2, offset = 0.7, scale = 0.6, min = 0.1, max = 1.4 }
[[objects]]
type = "sphere"
radius = 1.0
material = "wax"
"#;

fn prepared(dir: &std::path::Path) -> Prepared {
    let scene = parse_scene("cache_key.toml", SCENE).unwrap().scene;
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.to_path_buf()),
        light_cache: CacheMode::Off,
        ..Default::default()
    };
    prepare(scene, &opts).unwrap()
}

/// The cache folder, the cache's path in it, and the header fields a bake gives.
fn reference() -> &'static (PathBuf, PathBuf, String) {
    static REF: OnceLock<(PathBuf, PathBuf, String)> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("translucent-fuzz-key-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = prepared(&dir).field_reports()[0].path.clone();
        let header = header(&path).unwrap();
        (dir, path, header)
    })
}

/// The header fields the key determines, as text; `None` when the file does not load.
fn header(path: &std::path::Path) -> Option<String> {
    let (g, _) = read_grid::<f32>(path).ok()?;
    Some(format!("{:?} {} {} {:?}", g.transform(), g.index_min(), g.bricks(), g.tiles().first()))
}

fuzz_target!(|data: &[u8]| {
    let (dir, path, want) = reference();
    std::fs::write(path, data).unwrap();
    let p = prepared(dir);
    if p.field_reports()[0].baked.is_none() {
        // Used as it is: it must be what a bake of this key gives.
        std::fs::write(path, data).unwrap();
        assert_eq!(header(path).as_ref(), Some(want), "a cache of another layout was used");
        let (g, _) = read_grid::<f32>(path).unwrap();
        assert!(g.data().iter().all(|v| v.is_finite() && *v >= 0.0), "a cache out of its bounds was used");
    }
});
