//! The scenes of the reference's estimator checks (issue 28), shared by
//! `tests/integration/reference_tracking.rs` and `benches/reference.rs` (which includes this
//! file by path): the sampling benchmark's sphere (`examples/sampling_convergence.rs`),
//! radius 1, three point lights, camera at z = 4, 36 degrees, with its fbm density baked to a
//! 64^3 grid, or with a constant density and other coefficients; and `volumes/cloud.toml`,
//! the VDB cloud.

use translucent::field::DensityField;
use translucent::prepare::{prepare, CacheMode, IntegratorKind, PrepareOptions};
use translucent::scene::{parse_scene, Scene};

/// The sampling benchmark's sphere (`examples/sampling_convergence.rs`): radius 1, sigma_s
/// 1.5, sigma_a 0.3, g 0.3, three point lights, camera at z = 4, 36 degrees; `material`
/// replaces its coefficients and boundary, `density` its density line.
fn sphere_text(size: u32, material: &str, density: &str) -> String {
    format!(
        "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 36\nresolution = [{size}, {size}]\n\
         [render]\nspp = 1\nseed = 5\ncache_resolution = 64\n\
         [materials.m]\ntype = \"translucent\"\n{material}\n{density}\n\
         [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n\
         [[lights]]\ntype = \"point\"\nposition = [-2, 2, 3]\nintensity = [10, 10, 10]\n\
         [[lights]]\ntype = \"point\"\nposition = [0.9431, -0.2829, 0.8488]\nintensity = [0.6, 0.6, 0.6]\n\
         [[lights]]\ntype = \"point\"\nposition = [1, 1, -2.5]\nintensity = [20, 20, 20]\n"
    )
}

/// The 64^3-grid sphere: the fbm density baked into a temporary cache folder, the
/// coefficients times `thicker` (1: the sampling benchmark's).
pub fn grid_sphere(size: u32, thicker: f32) -> Scene {
    let (s, a) = (1.5 * thicker, 0.3 * thicker);
    let material = format!("sigma_s = [{s}, {s}, {s}]\nsigma_a = [{a}, {a}, {a}]\ng = 0.3\neta = 1.0\nroughness = 0");
    let density = "density = { type = \"fbm\", octaves = 4, frequency = 1.5, seed = 7, offset = 0.6, scale = 1.0, min = 0.05, max = 1.5 }";
    let scene = parse_scene("grid.toml", &sphere_text(size, &material, density))
        .unwrap_or_else(|e| panic!("{e}"))
        .scene;
    let dir = tempfile::tempdir().unwrap();
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        integrator: IntegratorKind::Reference { max_scatter: u32::MAX },
        ..Default::default()
    };
    let scene = prepare(scene, &opts).unwrap().scene().clone();
    let m = scene.objects()[0].medium().unwrap();
    assert!(
        matches!(m.density(), DensityField::Grid(_) | DensityField::GridHalf(_)),
        "the density is baked"
    );
    scene
}

/// A sphere of constant density with coefficients and boundary `material` (TOML lines).
pub fn constant_sphere(size: u32, material: &str) -> Scene {
    parse_scene("constant.toml", &sphere_text(size, material, ""))
        .unwrap_or_else(|e| panic!("{e}"))
        .scene
}

/// `volumes/cloud.toml` (the VDB cloud, two directional lights) at `size` x `size` pixels,
/// its `sigma_t` times `thicker` and its albedo `albedo`.
pub fn cloud(size: u32, thicker: f32, albedo: f32) -> Scene {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/volumes/cloud.toml");
    let mut src = std::fs::read_to_string(file).expect("volumes/cloud.toml");
    let (s, a) = (5.0 * thicker, albedo);
    let edits = [
        ("resolution = [768, 512]", format!("resolution = [{size}, {size}]")),
        ("sigma_t = [5.0, 5.0, 5.0]", format!("sigma_t = [{s}, {s}, {s}]")),
        ("albedo = [0.97, 0.97, 0.97]", format!("albedo = [{a}, {a}, {a}]")),
    ];
    for (from, to) in edits {
        assert!(src.contains(from), "volumes/cloud.toml no longer says {from}");
        src = src.replace(from, &to);
    }
    parse_scene(file, &src).unwrap_or_else(|e| panic!("{e}")).scene
}
