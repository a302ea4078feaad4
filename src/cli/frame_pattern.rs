//! Frame patterns in output paths: `render.####.exr` with `--frame 7` is `render.0007.exr`.
//!
//! In the file name (not the folders), the last run of `#` is replaced by the frame number
//! zero-padded to the run's length (`#` alone: no padding; a longer number is written whole),
//! or else the last `%d` / `%0Nd` (printf style) by the number padded to N digits. A negative
//! frame's sign takes one of the places, as in printf (`-07` for `###`).

use std::path::{Path, PathBuf};

/// `path` with its frame pattern replaced by `frame`, or `None` when its name has none.
pub fn expand(path: &Path, frame: i64) -> Option<PathBuf> {
    let name = path.file_name()?.to_str()?;
    let expanded = expand_hashes(name, frame).or_else(|| expand_printf(name, frame))?;
    Some(path.with_file_name(expanded))
}

fn expand_hashes(name: &str, frame: i64) -> Option<String> {
    let end = name.rfind('#')? + 1;
    let start = name[..end].trim_end_matches('#').len();
    let width = end - start;
    Some(format!("{}{frame:0width$}{}", &name[..start], &name[end..]))
}

fn expand_printf(name: &str, frame: i64) -> Option<String> {
    let mut search = name.len();
    while let Some(at) = name[..search].rfind('%') {
        let rest = &name[at + 1..];
        let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
        if rest.as_bytes().get(digits) == Some(&b'd') && (digits == 0 || rest.starts_with('0')) {
            let width: usize = if digits == 0 { 0 } else { rest[..digits].parse().ok()? };
            return Some(format!("{}{frame:0width$}{}", &name[..at], &rest[digits + 1..]));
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
        let e = |p: &str, f| expand(Path::new(p), f).map(|p| p.display().to_string());
        assert_eq!(e("out/render.####.exr", 7).as_deref(), Some("out/render.0007.exr"));
        assert_eq!(e("render.#.exr", 12).as_deref(), Some("render.12.exr"));
        assert_eq!(e("render.##.exr", 123).as_deref(), Some("render.123.exr"));
        assert_eq!(e("r.%04d.png", 42).as_deref(), Some("r.0042.png"));
        assert_eq!(e("r.%d.png", 42).as_deref(), Some("r.42.png"));
        assert_eq!(e("a#b/r.exr", 1), None, "folders are not patterns");
        assert_eq!(e("render.exr", 1), None);
        assert_eq!(e("r.%4d.exr", 1), None, "only zero padding");
    }
}
