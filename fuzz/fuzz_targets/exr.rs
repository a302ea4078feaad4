//! Fuzz target: an OpenEXR image read as `compare` reads its two inputs
//! (`image::exr_io::read_exr`: size checked against the file and memory, then decoded).
#![no_main]

use libfuzzer_sys::fuzz_target;
use translucent::image::exr_io::read_exr;

fuzz_target!(|data: &[u8]| {
    let path = translucent_fuzz::scratch_file("exr", data);
    let _ = read_exr(&path);
});
