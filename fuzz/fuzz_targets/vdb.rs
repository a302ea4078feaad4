//! Fuzz target: an OpenVDB file, through the `translucent-vdb` crate's whole-file parser
//! (`VdbFile::parse`) and through the import a scene's `vdb = "..."` field uses
//! (`field::vdb_import::load_density` and `load_colour`, the streamed reader). Accepted grids
//! are sampled and marched.
#![no_main]

use std::sync::Arc;

use glam::Vec3;
use libfuzzer_sys::fuzz_target;
use translucent::field::vdb_import::{load_colour, load_density, Placement};
use translucent::field::{ColourField, DensityField};
use translucent::vdb::VdbFile;

fuzz_target!(|data: &[u8]| {
    let _ = VdbFile::parse(data);
    let path = translucent_fuzz::scratch_file("vdb", data);
    let placement = Placement {
        scale: 1.0,
        rotate_deg: Vec3::ZERO,
        translate: Vec3::ZERO,
    };
    if let Ok(g) = load_density::<f32>(&path, "density", &placement) {
        translucent_fuzz::probe_density(&DensityField::Grid(Arc::new(g)));
    }
    if let Ok(g) = load_colour::<[f32; 3]>(&path, "Cd", &placement) {
        translucent_fuzz::probe_colour(&ColourField::Grid(Arc::new(g)));
    }
});
