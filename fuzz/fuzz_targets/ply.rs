//! Fuzz target: a PLY mesh, ASCII or binary (`geometry::ply::load_ply`), then the mesh built
//! from it (`Mesh::new`), as a scene's `mesh = "*.ply"` loads it.
#![no_main]

use glam::Vec3;
use libfuzzer_sys::fuzz_target;
use translucent::geometry::mesh::Mesh;
use translucent::geometry::ply::load_ply;

fuzz_target!(|data: &[u8]| {
    let path = translucent_fuzz::scratch_file("ply", data);
    if let Ok(d) = load_ply(&path) {
        let _ = Mesh::new(d, Vec3::ZERO);
    }
});
