//! Fuzz target: a scene file (TOML) parsed, validated and built (`scene::parse_scene`), as
//! `render`, `bake` and `info` read it. Accepted scenes get their density fields probed.
#![no_main]

use libfuzzer_sys::fuzz_target;
use translucent::scene::parse_scene;

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    // Meshes and volumes a scene names resolve against the working folder: tools/checks/fuzz.sh
    // runs from the repository root, so the seeds' `volumes/...` paths load.
    if let Ok(loaded) = parse_scene("fuzz.toml", src) {
        for o in loaded.scene.objects() {
            if let Some(m) = o.medium() {
                translucent_fuzz::probe_density(m.density());
                translucent_fuzz::probe_colour(m.colour());
            }
        }
    }
});
