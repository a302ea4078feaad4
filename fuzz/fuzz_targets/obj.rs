//! Fuzz target: a Wavefront OBJ mesh (`geometry::obj::load_obj`), then the mesh built from it
//! (`Mesh::new`: validation, normals, BVH), as a scene's `mesh = "*.obj"` loads it.
#![no_main]

use glam::Vec3;
use libfuzzer_sys::fuzz_target;
use translucent::geometry::mesh::Mesh;
use translucent::geometry::obj::load_obj;

fuzz_target!(|data: &[u8]| {
    let path = translucent_fuzz::scratch_file("obj", data);
    if let Ok(d) = load_obj(&path) {
        let _ = Mesh::new(d, Vec3::ZERO);
    }
});
