//! Frame patterns in output paths: `render.####.exr` with `--frame 7` is `render.0007.exr`.
//!
//! In the file name (not the folders), the last run of `#` is replaced by the frame number
//! zero-padded to the run's length (`#` alone: no padding; a longer number is written whole),
//! or else the last `%d` / `%0Nd` (printf style) by the number padded to N digits. A negative
//! frame's sign takes one of the places, as in printf (`-07` for `###`). A pattern wider than
//! [`MAX_WIDTH`] (64) digits is refused.

use std::path::{Path, PathBuf};

/// The widest padding a pattern may ask for, digits: far more than any frame number (an i64
/// has at most 19 digits and a sign), far less than the formatter's limit (a width of 65,536
/// or more panicked) or a file name's 255 bytes.
pub const MAX_WIDTH: usize = 64;

/// `path` with its frame pattern replaced by `frame`, or `None` when its name has none; an
/// error for a pattern wider than [`MAX_WIDTH`] digits.
pub fn expand(path: &Path, frame: i64) -> anyhow::Result<Option<PathBuf>> {
    let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
        return Ok(None);
    };
    let Some((start, end, width)) = hashes(name).or_else(|| printf(name)) else {
        return Ok(None);
    };
    // The path and the pattern quoted shortened: they may be 65,536 characters long.
    let short = |t: &str| match t.char_indices().nth(40) {
        Some((i, _)) => format!("{}...", &t[..i]),
        None => t.to_string(),
    };
    anyhow::ensure!(
        width <= MAX_WIDTH,
        "{}: the frame pattern {:?} pads to {} digits; at most {MAX_WIDTH}",
        short(&path.display().to_string()),
        short(&name[start..end]),
        if width == usize::MAX {
            "too many".to_string()
        } else {
            width.to_string()
        }
    );
    let expanded = format!("{}{frame:0width$}{}", &name[..start], &name[end..]);
    Ok(Some(path.with_file_name(expanded)))
}

/// The byte range of the last run of `#` and its width.
fn hashes(name: &str) -> Option<(usize, usize, usize)> {
    let end = name.rfind('#')? + 1;
    let start = name[..end].trim_end_matches('#').len();
    Some((start, end, end - start))
}

/// The byte range of the last `%d` or `%0Nd` and its width (`usize::MAX` for a number of
/// digits too large to parse).
fn printf(name: &str) -> Option<(usize, usize, usize)> {
    let mut search = name.len();
    while let Some(at) = name[..search].rfind('%') {
        let rest = &name[at + 1..];
        let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
        if rest.as_bytes().get(digits) == Some(&b'd') && (digits == 0 || rest.starts_with('0')) {
            let width = if digits == 0 {
                0
            } else {
                rest[..digits].parse().unwrap_or(usize::MAX)
            };
            return Some((at, at + digits + 2, width));
        }
        search = at;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hashes_and_printf_patterns_expand() {
        let e = |p: &str, f| expand(Path::new(p), f).unwrap().map(|p| p.display().to_string());
        assert_eq!(e("out/render.####.exr", 7).as_deref(), Some("out/render.0007.exr"));
        assert_eq!(e("render.#.exr", 12).as_deref(), Some("render.12.exr"));
        assert_eq!(e("render.##.exr", 123).as_deref(), Some("render.123.exr"));
        assert_eq!(e("r.%04d.png", 42).as_deref(), Some("r.0042.png"));
        assert_eq!(e("r.%d.png", 42).as_deref(), Some("r.42.png"));
        assert_eq!(e("a#b/r.exr", 1), None, "folders are not patterns");
        assert_eq!(e("render.exr", 1), None);
        assert_eq!(e("r.%4d.exr", 1), None, "only zero padding");
        assert_eq!(e("r.%064d.exr", -3).map(|n| n.len()), Some(2 + 64 + 4));
    }

    /// Generated patterns (runs of `#`, `%`, zeros, digits and `d` of any length, 2,000 from a
    /// fixed seed, frames from i64::MIN to i64::MAX): an expansion or an error, never a panic;
    /// an expansion keeps the rest of the name and is at most the bound wider per pattern.
    #[test]
    fn generated_patterns_expand_or_are_refused() {
        let mut rng = translucent::sampling::Pcg32::new(25, 8);
        let pieces = ["#", "%", "0", "7", "d", "%0", "%d", ".", "a"];
        for _ in 0..2000 {
            let mut name = String::from("r");
            for _ in 0..rng.next_u32() % 8 {
                let piece = pieces[(rng.next_u32() as usize) % pieces.len()];
                let repeat = [1usize, 2, 63, 64, 65, 70_000][(rng.next_u32() % 6) as usize];
                name += &piece.repeat(if piece.len() == 1 { repeat } else { 1 });
            }
            name += ".exr";
            let frame = [i64::MIN, -1, 0, 7, i64::MAX][(rng.next_u32() % 5) as usize];
            if let Ok(Some(p)) = expand(Path::new(&name), frame) {
                let n = p.file_name().unwrap().to_str().unwrap().len();
                assert!(n <= name.len() + MAX_WIDTH + 20, "{} -> {n} bytes", name.len());
                assert!(p.to_str().unwrap().ends_with(".exr"));
            }
        }
    }

    /// Issue 25, item 8: a pattern of 65,536 or more digits panicked in the formatter; any
    /// pattern wider than the bound is an error naming it, never a panic.
    #[test]
    fn patterns_wider_than_the_bound_are_refused() {
        let hashes = format!("r.{}.exr", "#".repeat(65_536));
        for p in [
            "r.%065536d.exr".to_string(),
            "r.%0100000000000000000000000000d.exr".to_string(),
            "r.%065d.exr".to_string(),
            hashes,
            format!("r.{}.exr", "#".repeat(MAX_WIDTH + 1)),
        ] {
            let e = expand(Path::new(&p), 7).unwrap_err().to_string();
            assert!(e.contains("frame pattern") && e.contains("at most 64"), "{e}");
            assert!(e.len() < 200, "the error quotes the pattern shortened: {e}");
        }
    }
}
