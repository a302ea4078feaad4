//! The integration test binary: analytic scenes, bad input, occlusion, determinism, finiteness
//! and the built executable end to end (one binary, submodules by topic, as ripgrep does).
//!
//! Scenes are written inline as TOML so that each test states its whole set-up.

mod adaptive;
mod aovs;
mod bad_input;
mod cache;
mod cli;
mod closed_form;
mod cryptomatte;
mod determinism;
mod docs_defaults;
mod env_map;
mod environment;
mod error_style;
mod exact_connection;
mod exact_single_scatter;
mod example_scenes;
mod farm;
mod field_transform;
mod finite;
mod guard_rails;
mod light_cache;
mod light_cache_bias;
mod light_cache_info;
mod light_cache_matrix;
mod light_samples;
mod memory;
mod mesh;
mod ms_cache;
mod object_animation;
mod occlusion;
mod outputs;
mod preview;
mod profile_choice;
mod rect_light;
mod reference;
mod reference_hit;
mod reference_tracking;
mod rough_connection;
mod rough_light_cache;
mod sampling;
mod scene_identity;
mod sh_cache_bias;
mod sh_light_cache;
mod smooth_reflection;
mod sphere_light;
mod tabulated;
mod tiles;
mod tracking_scenes;
mod util;
mod vdb_scene;

use translucent::scene::{parse_scene, LoadedScene};

/// Parses an inline scene that must be valid.
pub fn scene(src: &str) -> LoadedScene {
    parse_scene("test.toml", src).unwrap_or_else(|e| panic!("test scene rejected: {e}"))
}
