//! The command line's frame patterns and overrides (issue 25, items 7 to 9), from the fixed
//! seed:
//!
//! - overrides through the library path every flag takes (`SceneSource::edit`, then `build`
//!   with the frame): `--spp` over the whole u32 range, `--exposure` over extremes and
//!   non-finite values, `--frame` over the i64 range on a camera with keys 2^54 frames apart.
//!   Accepted exactly when spp is in 1 to 2^20 and exposure finite in [-64, 64] (any frame:
//!   before the first key and after the last the end key holds); then the camera's position
//!   is finite and within the keys' box. A refusal names its flag.
//! - the binary itself (`translucent render`), as a user runs it: `-o` names with runs of `#`
//!   and `%0Nd` of 1 to 70,000 digits and `--frame` at the i64 ends, or `--spp`, `--exposure`
//!   and `--frame` as text (out of range, negative, non-numeric, beyond u32 and i64). The scene
//!   named does not exist for the patterns, so an accepted pattern stops at the scene with
//!   "cannot read scene" and a refused one names its frame pattern (more than 64 digits) or
//!   the flag; the overrides' scene renders with `reference_lights = "hit"`, which the fast
//!   integrator refuses right after the build, so an accepted override ends there. Every run
//!   exits 2 with an `error:` line (never 101, a panic, or a signal), under a 4 GiB
//!   address-space limit (`ulimit -v`) and with one worker thread.

use std::path::Path;
use std::process::Command;

use translucent::sampling::Pcg32;
use translucent::scene::SceneSource;

use super::{below, cases, checked, only_case, Bound, Tally, SEED};

/// A camera whose keys are 2^54 frames apart, at x = -1 and x = 1.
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
[render]
spp = 1
reference_lights = "hit"
[[lights]]
type = "point"
position = [0.0, 4.0, 0.0]
intensity = [1.0, 1.0, 1.0]
"#;

const SPP: [u32; 8] = [0, 1, 4, 1 << 20, (1 << 20) + 1, 1 << 31, u32::MAX, 65_536];
const EXPOSURE: [f32; 10] = [
    0.0,
    -64.0,
    64.0,
    64.001,
    -65.0,
    1e30,
    f32::MAX,
    f32::INFINITY,
    f32::NAN,
    -0.0,
];
const FRAME: [i64; 8] = [0, 1, -1, 1 << 53, (1 << 53) + 1, -(1 << 53) - 1, i64::MAX, i64::MIN];

/// The override class through the library (see the module doc).
#[test]
fn overrides_are_refused_by_flag_or_give_a_camera_within_the_keys() {
    let source = SceneSource::parse("cli.toml", SCENE).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Pcg32::new(SEED, 7);
    let bound = Bound {
        ratio: 64,
        slack: 2 << 20,
    };
    let mut tally = Tally::default();
    let only = only_case();
    for i in 0..only.map_or_else(cases, |i| i + 1) {
        let spp = if below(&mut rng, 2) == 0 {
            SPP[below(&mut rng, SPP.len())]
        } else {
            rng.next_u32() >> below(&mut rng, 32)
        };
        let exposure = EXPOSURE[below(&mut rng, EXPOSURE.len())];
        let frame = if below(&mut rng, 2) == 0 {
            FRAME[below(&mut rng, FRAME.len())]
        } else {
            (rng.next_u32() as i64) << below(&mut rng, 32) | rng.next_u32() as i64
        };
        let which = below(&mut rng, 8);
        if only.is_some_and(|o| o != i) {
            continue;
        }
        let (set_spp, set_exposure) = (which & 1 != 0, which & 2 != 0);
        let spp_ok = !set_spp || (1..=1 << 20).contains(&spp);
        let exposure_ok = !set_exposure || (exposure.is_finite() && exposure.abs() <= 64.0);
        let what = format!(
            "override case {i} (seed {SEED}): spp {set_spp} {spp}, exposure {set_exposure} {exposure}, frame {frame}"
        );
        let load = |_: &[u8], _: &Path| {
            let mut s = source.clone();
            if set_spp {
                s.edit(&format!("--spp {spp}"), "render.spp", |d| d.render.spp = spp);
            }
            if set_exposure {
                s.edit(&format!("--exposure {exposure}"), "render.exposure", |d| {
                    d.render.exposure = exposure
                });
            }
            match s.build(Some(frame)) {
                Ok(loaded) => {
                    assert!(spp_ok && exposure_ok, "{what}: accepted");
                    let o = loaded.scene.camera.origin();
                    assert!(o.is_finite() && o.x.abs() <= 1.0 + 1e-6, "{what}: camera at {o}");
                    true
                }
                Err(e) => {
                    let e = e.to_string();
                    assert!(!(spp_ok && exposure_ok), "{what}: refused: {e}");
                    let named = (!spp_ok && e.contains("--spp")) || (!exposure_ok && e.contains("--exposure"));
                    assert!(named, "{what}: the error names no flag: {e}");
                    false
                }
            }
        };
        checked(
            SCENE.as_bytes(),
            &dir.path().join("cli.toml"),
            &bound,
            &what,
            &mut tally,
            &load,
        );
    }
    eprintln!("fuzz overrides: {tally:?}");
    if only.is_none() {
        assert!(tally.accepted > 0 && tally.errors > 0, "{tally:?}");
    }
}

/// The width `-o NAME`'s frame pattern pads to, as docs/scene-format.md and the CLI's
/// `frame_pattern` module state it: the last run of `#`, or else the last `%d` / `%0Nd`.
fn pattern_width(name: &str) -> Option<usize> {
    if let Some(end) = name.rfind('#').map(|e| e + 1) {
        return Some(end - name[..end].trim_end_matches('#').len());
    }
    let mut search = name.len();
    while let Some(at) = name[..search].rfind('%') {
        let rest = &name[at + 1..];
        let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
        if rest.as_bytes().get(digits) == Some(&b'd') && (digits == 0 || rest.starts_with('0')) {
            // Leading zeros are the flag; the rest the width (too many digits: too wide).
            let n = rest[..digits].trim_start_matches('0');
            return Some(if n.len() > 6 {
                usize::MAX
            } else {
                n.parse().unwrap_or(0)
            });
        }
        search = at;
    }
    None
}

/// Runs `translucent ARGS` in `dir` under the address-space limit; (exit code, stderr).
fn run(dir: &Path, args: &[String]) -> (Option<i32>, String) {
    let out = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 4194304 && exec \"$@\"")
        .arg("sh")
        .arg(env!("CARGO_BIN_EXE_translucent"))
        .args(args)
        .current_dir(dir)
        .env("MALLOC_ARENA_MAX", "2")
        .output()
        .unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// The binary's class (see the module doc): one run per 20 of the loaders' cases.
#[test]
fn the_binary_refuses_bad_patterns_and_overrides_by_flag() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), SCENE).unwrap();
    let mut rng = Pcg32::new(SEED, 8);
    let pieces = ["#", "%0", "%", "0", "7", "d", "%d", ".", "a"];
    let texts = [
        "0",
        "1",
        "-1",
        "1048576",
        "1048577",
        "4294967295",
        "4294967296",
        "-4294967296",
        "64",
        "-64",
        "64.5",
        "1e39",
        "inf",
        "nan",
        "-0",
        "9007199254740993",
        "9223372036854775807",
        "9223372036854775808",
        "-9223372036854775809",
        "x",
        "",
        "0x10",
    ];
    let (mut refused, mut reached) = (0, 0);
    let only = only_case();
    for i in 0..only.map_or_else(|| (cases() / 20).max(40), |i| i + 1) {
        let mut name = String::from("r");
        for _ in 0..1 + below(&mut rng, 3) {
            let piece = pieces[below(&mut rng, pieces.len())];
            let repeat = [1, 2, 63, 64, 65, 70_000][below(&mut rng, 6)];
            // One argument may hold at most 128 KiB (Linux's MAX_ARG_STRLEN).
            let repeat = if piece.len() > 1 || name.len() + repeat > 100_000 {
                1
            } else {
                repeat
            };
            name += &piece.repeat(repeat);
        }
        name += ".exr";
        let frame = FRAME[below(&mut rng, FRAME.len())];
        let flag = ["--spp", "--exposure", "--frame"][below(&mut rng, 3)];
        let text = texts[below(&mut rng, texts.len())];
        let patterns = below(&mut rng, 2) == 0;
        if only.is_some_and(|o| o != i) {
            continue;
        }
        let what = format!("binary case {i} (seed {SEED})");
        let args: Vec<String> = if patterns {
            let v = [
                "render",
                "missing.toml",
                "-o",
                &name,
                "--frame",
                &frame.to_string(),
                "--threads",
                "1",
            ];
            v.map(String::from).to_vec()
        } else {
            // `--spp=-64`: with a space, clap reads `-64` as a flag of its own (an error too, but
            // naming `-6`, not `--spp`).
            let set = format!("{flag}={text}");
            ["render", "s.toml", "-o", "o.exr", "--threads", "1", &set]
                .map(String::from)
                .to_vec()
        };
        let (code, err) = run(dir.path(), &args);
        let short = |s: &str| s.chars().take(300).collect::<String>();
        assert_eq!(
            code,
            Some(2),
            "{what}: {:?}: exit {code:?}: {}",
            short(&args.join(" ")),
            short(&err)
        );
        assert!(err.starts_with("error"), "{what}: {}", short(&err));
        if patterns {
            let width = pattern_width(&name);
            let at_scene = err.contains("cannot read scene");
            // A name past 255 bytes after expansion may be refused where the output is checked.
            let long = name.len() + 20 > 255;
            match width {
                Some(w) if w > 64 => assert!(
                    !at_scene && err.contains("frame pattern"),
                    "{what}: width {w}: {}",
                    short(&err)
                ),
                _ if long => {}
                _ => assert!(at_scene, "{what}: width {width:?}: {}", short(&err)),
            }
            reached += at_scene as usize;
            refused += !at_scene as usize;
        } else {
            // Accepted overrides end at the integrator check after the build.
            let accepted = err.contains("reference_lights");
            let ok = match flag {
                "--spp" => text.parse::<u32>().is_ok_and(|v| (1..=1 << 20).contains(&v)),
                "--exposure" => text.parse::<f32>().is_ok_and(|v| v.is_finite() && v.abs() <= 64.0),
                _ => text.parse::<i64>().is_ok(),
            };
            assert_eq!(accepted, ok, "{what}: {flag} {text:?}: {}", short(&err));
            assert!(
                accepted || err.contains(flag),
                "{what}: {flag} {text:?}: {}",
                short(&err)
            );
            reached += accepted as usize;
            refused += !accepted as usize;
        }
    }
    eprintln!("fuzz binary: {reached} accepted, {refused} refused");
    if only.is_none() {
        assert!(reached > 0 && refused > 0);
    }
}
