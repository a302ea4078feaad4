//! Fuzz target: the command line's overrides as every flag applies them (issue 25, items 7
//! and 9): `--spp` (u32), `--exposure` (f32) and `--frame` (i64), taken from the input's
//! first 16 bytes (little-endian; missing bytes are zero, and the 17th byte's low bits choose
//! which flags are set), applied with `scene::SceneSource::edit` to a camera with keys 2^54
//! frames apart, then built (`build(Some(frame))`). Accepted: spp in 1 to 2^20, exposure
//! finite in [-64, 64], and the camera finite and within its keys (x in [-1, 1]).
//! (`-o` frame patterns are the binary's, `src/cli/frame_pattern.rs`, out of this library's
//! reach: `tests/fuzz` runs the binary for them.)
#![no_main]

use libfuzzer_sys::fuzz_target;
use translucent::scene::SceneSource;

const SCENE: &str = r#"
[camera]
position = [0.0, 0.0, 5.0]
fov = 30.0
[camera.animation]
type = "keyframes"
[[camera.animation.keys]]
frame = -9007199254740992
position = [-1.0, 0.0, 5.0]
[[camera.animation.keys]]
frame = 9007199254740992
position = [1.0, 0.0, 5.0]
"#;

fuzz_target!(|data: &[u8]| {
    let mut b = [0u8; 17];
    let n = data.len().min(17);
    b[..n].copy_from_slice(&data[..n]);
    let spp = u32::from_le_bytes(b[0..4].try_into().unwrap());
    let exposure = f32::from_le_bytes(b[4..8].try_into().unwrap());
    let frame = i64::from_le_bytes(b[8..16].try_into().unwrap());
    let (set_spp, set_exposure) = (b[16] & 1 != 0, b[16] & 2 != 0);
    let mut s = SceneSource::parse("overrides.toml", SCENE).unwrap();
    if set_spp {
        s.edit("--spp", "render.spp", |d| d.render.spp = spp);
    }
    if set_exposure {
        s.edit("--exposure", "render.exposure", |d| d.render.exposure = exposure);
    }
    if let Ok(loaded) = s.build(Some(frame)) {
        assert!(!set_spp || (1..=1 << 20).contains(&spp), "spp {spp} accepted");
        assert!(!set_exposure || (exposure.is_finite() && exposure.abs() <= 64.0), "exposure {exposure} accepted");
        let o = loaded.scene.camera.origin();
        assert!(o.is_finite() && o.x.abs() <= 1.0 + 1e-6, "frame {frame}: camera at {o}");
    }
});
