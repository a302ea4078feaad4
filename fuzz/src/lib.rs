//! Helpers shared by the fuzz targets in `fuzz_targets/` (docs/fuzzing.md): each target hands
//! libFuzzer's bytes to one loader through a scratch file (the loaders read paths, as the CLI
//! does), then probes whatever loaded: an accepted grid is sampled and marched, an accepted
//! mesh is built, so "loads" also means "is safe to use". Coordinates are world units.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use glam::Vec3;
use translucent::field::{ColourField, DensityField};

/// Writes `data` to this process's scratch file with extension `ext` and returns its path
/// (one file per process and extension, in a folder of the system's temporary directory
/// named by the process id, so parallel fuzz jobs do not share files).
pub fn scratch_file(ext: &str, data: &[u8]) -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    let dir = DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("translucent-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("scratch folder");
        d
    });
    let path = dir.join(format!("input.{ext}"));
    std::fs::write(&path, data).expect("scratch file");
    path
}

/// Points inside, on the edge of and far outside the unit cube, where seeds place their grids.
const PROBES: [Vec3; 5] = [
    Vec3::ZERO,
    Vec3::new(0.3, -0.2, 0.7),
    Vec3::splat(0.999),
    Vec3::new(-1.0, 1.0, -1.0),
    Vec3::splat(1e6),
];

/// Samples an accepted density field at the probes, and marches a few rays through it when it
/// is a grid (the scalar and, where the CPU has it, the AVX2 kernel).
pub fn probe_density(field: &DensityField) {
    for p in PROBES {
        std::hint::black_box(field.eval(p));
    }
    let march = |g: &dyn Fn(Vec3, Vec3, bool) -> (f32, u32)| {
        for (o, d) in [
            (Vec3::splat(-2.0), Vec3::splat(0.05)),
            (Vec3::new(-1.5, 0.1, 0.2), Vec3::new(0.031, 0.0, 0.0)),
            (Vec3::new(0.0, 2.0, 0.0), Vec3::new(0.0, -0.07, 0.001)),
        ] {
            for vector in [false, true] {
                std::hint::black_box(g(o, d, vector));
            }
        }
    };
    match field {
        DensityField::Grid(g) => march(&|o, d, v| g.march_sum_with(o, d, 0.5, 96, f32::INFINITY, v)),
        DensityField::GridHalf(g) => march(&|o, d, v| g.march_sum_with(o, d, 0.5, 96, f32::INFINITY, v)),
        _ => {}
    }
}

/// Samples an accepted colour field at the probes.
pub fn probe_colour(field: &ColourField) {
    for p in PROBES {
        std::hint::black_box(field.eval(p));
    }
}

/// The repository root (scene seeds name meshes and volumes relative to it).
pub fn repo_root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}
