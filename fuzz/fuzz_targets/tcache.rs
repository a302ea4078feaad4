//! Fuzz target: a `.tcache` cache file read as a density field and as a colour field
//! (`field::cache_file`), as `render` loads a baked or named cache. Accepted grids are sampled
//! and marched (both kernels).
#![no_main]

use libfuzzer_sys::fuzz_target;
use translucent::field::cache_file::{load_colour_grid, load_density_grid};

fuzz_target!(|data: &[u8]| {
    let path = translucent_fuzz::scratch_file("tcache", data);
    if let Ok(f) = load_density_grid(&path) {
        translucent_fuzz::probe_density(&f);
    }
    if let Ok(f) = load_colour_grid(&path) {
        translucent_fuzz::probe_colour(&f);
    }
});
