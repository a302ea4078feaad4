//! Fuzz target: light radiance extremes (issue 25, item 10). The input's first byte picks a
//! sphere, rectangle or constant environment light, the next 16 bytes are four f32 values
//! (little-endian; missing bytes zero): the power (or radiance) of the first channel, the
//! radius (or the edges' lengths), and the environment's scale. The scene is built
//! (`scene::parse_scene`); an accepted sphere or rectangle light's radiance must be finite and
//! at most `MAX_RADIANCE` (an overflowing radiance rendered black with exit 0).
#![no_main]

use libfuzzer_sys::fuzz_target;
use translucent::light::Light;
use translucent::scene::build::MAX_RADIANCE;
use translucent::scene::parse_scene;

fuzz_target!(|data: &[u8]| {
    let mut b = [0u8; 17];
    let n = data.len().min(17);
    b[..n].copy_from_slice(&data[..n]);
    let f = |k: usize| f32::from_le_bytes(b[1 + 4 * k..5 + 4 * k].try_into().unwrap());
    // `{:e}` of an f32 reads back as the same f32; inf and nan as TOML's own words.
    let t = |v: f32| match v {
        v if v.is_nan() => "nan".to_string(),
        v if v.is_infinite() => if v > 0.0 { "inf" } else { "-inf" }.to_string(),
        v => format!("{v:e}"),
    };
    let light = match b[0] % 3 {
        0 => format!(
            "type = \"sphere\"\nposition = [0.0, 1000.0, 0.0]\nradius = {}\npower = [{}, 1.0, 1.0]",
            t(f(1)),
            t(f(0))
        ),
        1 => format!(
            "type = \"rect\"\nposition = [0.0, 1000.0, 0.0]\nedge_u = [{}, 0.0, 0.0]\nedge_v = [0.0, 0.0, {}]\npower = [{}, 1.0, 1.0]",
            t(f(1)),
            t(f(2)),
            t(f(0))
        ),
        _ => format!(
            "type = \"environment\"\nradiance = [{}, 1.0, 1.0]\nscale = {}",
            t(f(0)),
            t(f(3))
        ),
    };
    let src = format!("[camera]\nposition = [0.0, 0.0, 5.0]\nfov = 30.0\n[[lights]]\n{light}\n");
    if let Ok(loaded) = parse_scene("lights.toml", &src) {
        for l in &loaded.scene.lights {
            if let Light::Sphere { radiance, .. } | Light::Rect { radiance, .. } = l {
                assert!(
                    radiance.is_finite() && radiance.max_element() <= MAX_RADIANCE,
                    "{src}: radiance {radiance:?}"
                );
            }
        }
    }
});
