//! Scene errors that name the file, the line and column, and the key.
//!
//! Parse errors come from the `toml` crate with a byte span; validation errors come from
//! [`super::build`] with a key path such as `materials.wax.g` or `lights[1].intensity`. Both
//! are turned into a position by walking the spanned document (`toml::de::DeTable`), so the
//! user sees `scene.toml:14:5: materials.wax.g: must be in (-1, 1), got 1.2`.

use std::fmt;
use std::ops::Range;

use toml::de::{DeTable, DeValue};
use toml::Spanned;

pub use super::toml_error::{from_toml, narrow, syntax_context, SyntaxContext};

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PathSeg {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

/// A dotted key path into the scene document.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct KeyPath(pub Vec<PathSeg>);

impl KeyPath {
    /// The path extended by a key.
    pub fn key(&self, k: &str) -> KeyPath {
        let mut v = self.0.clone();
        v.push(PathSeg::Key(k.to_string()));
        KeyPath(v)
    }

    /// The path extended by an index.
    pub fn index(&self, i: usize) -> KeyPath {
        let mut v = self.0.clone();
        v.push(PathSeg::Index(i));
        KeyPath(v)
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, seg) in self.0.iter().enumerate() {
            match seg {
                PathSeg::Key(k) if i == 0 => write!(f, "{k}")?,
                PathSeg::Key(k) => write!(f, ".{k}")?,
                PathSeg::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// A scene error with its position.
#[derive(Clone, Debug)]
pub struct SceneError {
    /// The file name as given by the user (or `<built-in default scene>`).
    pub file: String,
    /// 1-based line, 0 when unknown.
    pub line: usize,
    /// 1-based column, 0 when unknown.
    pub col: usize,
    /// The key path, empty when the error is not about one key.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if self.line > 0 {
            write!(f, ":{}:{}", self.line, self.col)?;
        }
        if !self.key.is_empty() {
            write!(f, ": {}", self.key)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for SceneError {}

/// 1-based line and column of a byte offset.
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(src.len());
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map_or(offset, |nl| offset - nl - 1) + 1;
    (line, col)
}

/// The span of the deepest element of `path` present in the document: the key itself where
/// the path ends at a key, so the caret points at `g = 1.2`'s `g`.
pub fn locate(src: &str, path: &KeyPath) -> Option<Range<usize>> {
    let doc = DeTable::parse(src).ok()?;
    let mut best: Option<Range<usize>> = None;
    let mut table: Option<&DeTable> = Some(doc.get_ref());
    let mut value: Option<&Spanned<DeValue>> = None;
    for seg in &path.0 {
        match seg {
            PathSeg::Key(k) => {
                let t = match (table, value) {
                    (Some(t), _) => t,
                    (None, Some(v)) => match v.get_ref() {
                        DeValue::Table(t) => t,
                        _ => break,
                    },
                    _ => break,
                };
                let Some((key, v)) = t.iter().find(|(key, _)| key.get_ref() == k) else {
                    break;
                };
                best = Some(key.span());
                value = Some(v);
                table = None;
            }
            PathSeg::Index(i) => {
                let Some(DeValue::Array(a)) = value.map(|v| v.get_ref()) else {
                    break;
                };
                let Some(item) = a.get(*i) else { break };
                best = Some(item.span());
                value = Some(item);
                table = None;
            }
        }
    }
    best
}

/// The key path of the innermost key or value whose span contains `offset`.
pub fn path_at(src: &str, offset: usize) -> KeyPath {
    fn walk(v: &DeValue, offset: usize, path: KeyPath) -> KeyPath {
        match v {
            DeValue::Table(t) => {
                for (k, val) in t.iter() {
                    let (ks, vs) = (k.span(), val.span());
                    if ks.contains(&offset) {
                        return path.key(k.get_ref());
                    }
                    if vs.contains(&offset) || matches!(val.get_ref(), DeValue::Table(_) | DeValue::Array(_)) {
                        let inner = walk(val.get_ref(), offset, path.key(k.get_ref()));
                        if inner.0.len() > path.0.len() + 1 || vs.contains(&offset) {
                            return inner;
                        }
                    }
                }
                path
            }
            DeValue::Array(a) => {
                for (i, item) in a.iter().enumerate() {
                    let inner = walk(item.get_ref(), offset, path.index(i));
                    if item.span().contains(&offset) || inner.0.len() > path.0.len() + 1 {
                        return inner;
                    }
                }
                path
            }
            _ => path,
        }
    }
    match DeTable::parse(src) {
        Ok(doc) => walk(&DeValue::Table(doc.into_inner()), offset, KeyPath::default()),
        Err(_) => KeyPath::default(),
    }
}

/// Builds a [`SceneError`] for a validation problem at `path`.
pub fn at_path(file: &str, src: &str, path: &KeyPath, message: impl Into<String>) -> SceneError {
    let (line, col) = locate(src, path).map_or((0, 0), |r| line_col(src, r.start));
    SceneError {
        file: file.to_string(),
        line,
        col,
        key: path.to_string(),
        message: message.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = "[camera]\nposition = [0, 0, 5]\n\n[materials.wax]\ntype = \"translucent\"\ng = 1.2\n\n[[lights]]\ntype = \"point\"\n\n[[lights]]\nintensity = [1, 2, 3]\n";

    #[test]
    fn locates_nested_keys_and_array_items() {
        let p = KeyPath::default().key("materials").key("wax").key("g");
        let r = locate(SRC, &p).unwrap();
        assert_eq!(line_col(SRC, r.start), (6, 1));
        assert_eq!(p.to_string(), "materials.wax.g");
        let p = KeyPath::default().key("lights").index(1).key("intensity");
        let r = locate(SRC, &p).unwrap();
        assert_eq!(line_col(SRC, r.start).0, 12);
        assert_eq!(p.to_string(), "lights[1].intensity");
    }

    #[test]
    fn path_at_finds_the_innermost_key() {
        let off = SRC.find("g = 1.2").unwrap();
        assert_eq!(path_at(SRC, off).to_string(), "materials.wax.g");
        let off = SRC.find("intensity").unwrap();
        assert_eq!(path_at(SRC, off).to_string(), "lights[1].intensity");
    }
}
