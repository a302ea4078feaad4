//! Scenes (`scene::parse_scene`: TOML, validation, build): every numeric value of three base
//! scenes replaced in turn by each hostile value, then random combinations with byte
//! mutations. An accepted scene's area lights must have a finite radiance within the bound
//! (issue 25, item 10).

use std::path::Path;

use translucent::sampling::Pcg32;
use translucent::scene::{parse_scene, DEFAULT_SCENE};

use super::{assert_mixed, below, cases, checked, mutate, only_case, Bound, Tally, SEED};

/// Replacements of a numeric value: non-finite, extreme, overflowing and wrongly typed.
const HOSTILE: [&str; 22] = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-308",
    "-0.0",
    "-0",
    "9223372036854775808",
    "-9223372036854775809",
    "18446744073709551616",
    "4294967296",
    "-1",
    "1e999",
    "3.4e38",
    "1e30",
    "\"x\"",
    "true",
    "[1, 2]",
    "[]",
    "{}",
    "0x7fffffff",
];

/// Byte spans of the numeric values in a TOML text (after `=`, `[` or `,`).
fn numeric_spans(src: &str) -> Vec<(usize, usize)> {
    let b = src.as_bytes();
    let mut spans = Vec::new();
    let mut prev = b'\n';
    let mut i = 0;
    let mut comment = false;
    while i < b.len() {
        let c = b[i];
        if c == b'\n' {
            comment = false;
        } else if c == b'#' {
            comment = true;
        }
        let starts = c.is_ascii_digit() || ((c == b'-' || c == b'+') && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        if !comment && starts && matches!(prev, b'=' | b'[' | b',') {
            let s = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || matches!(b[i], b'.' | b'+' | b'-' | b'_')) {
                i += 1;
            }
            spans.push((s, i));
            prev = b[i - 1];
            continue;
        }
        if !c.is_ascii_whitespace() {
            prev = c;
        }
        i += 1;
    }
    spans
}

fn replace_span(src: &str, (s, e): (usize, usize), with: &str) -> String {
    format!("{}{with}{}", &src[..s], &src[e..])
}

#[test]
fn scenes() {
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scene-format.md")).unwrap();
    let body = &docs[docs.find("## Example").unwrap()..];
    let start = body.find("```toml\n").unwrap() + "```toml\n".len();
    let example = body[start..start + body[start..].find("```").unwrap()].to_string();
    // A third base with area lights whose radiance comes from a power over a small size, so
    // hostile values reach `power`, `radius` and the edges (issue 25, item 10).
    let lit = format!(
        "{DEFAULT_SCENE}\n[[lights]]\ntype = \"sphere\"\nposition = [0.0, 8.0, 0.0]\nradius = 0.01\npower = [50.0, 50.0, 50.0]\n\
         [[lights]]\ntype = \"rect\"\nposition = [0.0, -8.0, 0.0]\nedge_u = [0.001, 0.0, 0.0]\nedge_v = [0.0, 0.0, 0.001]\npower = [10.0, 10.0, 10.0]\n"
    );
    if let Err(e) = parse_scene("lit.toml", &lit) {
        panic!("the lit base does not load: {e}");
    }
    let bases = [DEFAULT_SCENE.to_string(), example, lit];
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    // A scene is small; building it makes noise tables, lights and a BVH.
    let bound = Bound {
        ratio: 64,
        slack: 2 << 20,
    };
    let load = |data: &[u8], _: &Path| {
        let Ok(src) = std::str::from_utf8(data) else {
            return false;
        };
        let Ok(loaded) = parse_scene("fuzz.toml", src) else {
            return false;
        };
        // Issue 25, item 10: an accepted area light's radiance is finite and within the bound
        // (a power over a tiny radius, or a huge radiance, was accepted and rendered black).
        for l in &loaded.scene.lights {
            use translucent::light::Light;
            if let Light::Sphere { radiance, .. } | Light::Rect { radiance, .. } = l {
                let max = translucent::scene::build::MAX_RADIANCE;
                assert!(
                    radiance.is_finite() && radiance.max_element() <= max,
                    "accepted radiance {radiance:?}"
                );
            }
        }
        true
    };
    let mut tally = Tally::default();
    let mut rng = Pcg32::new(SEED, 99);
    let only = only_case();
    let n = only.map_or_else(cases, |i| i + 1);
    let mut i = 0;
    // Every numeric value of every base, by each hostile value (always all of them).
    for base in &bases {
        let spans = numeric_spans(base);
        assert!(spans.len() > 20, "too few numeric values found: {spans:?}");
        for &span in &spans {
            for h in HOSTILE {
                let src = replace_span(base, span, h);
                if only.is_none_or(|o| o == i) {
                    checked(
                        src.as_bytes(),
                        &path,
                        &bound,
                        &format!("scene case {i}: {span:?} = {h}"),
                        &mut tally,
                        &load,
                    );
                }
                i += 1;
            }
        }
    }
    let systematic = i;
    // Then combinations: a few hostile values at once, sometimes with byte mutations.
    while i < n {
        let base = &bases[below(&mut rng, bases.len())];
        let mut src = base.clone();
        for _ in 0..1 + below(&mut rng, 3) {
            let spans = numeric_spans(&src);
            if spans.is_empty() {
                break;
            }
            let span = spans[below(&mut rng, spans.len())];
            src = replace_span(&src, span, HOSTILE[below(&mut rng, HOSTILE.len())]);
        }
        let data = if rng.next_u32() % 3 == 0 {
            mutate(&mut rng, src.as_bytes())
        } else {
            src.into_bytes()
        };
        if only.is_none_or(|o| o == i) {
            checked(
                &data,
                &path,
                &bound,
                &format!("scene case {i} (seed {SEED})"),
                &mut tally,
                &load,
            );
        }
        i += 1;
    }
    eprintln!("fuzz scenes: {systematic} systematic, {tally:?}");
    assert!(only.is_some() || tally.cases >= 2000.min(n), "{tally:?}");
    assert_mixed("scenes", &tally);
}
