//! TOML parse and deserialisation errors turned into [`SceneError`]s that name the key: the
//! `toml` crate's span refined to the assignment a syntax error occurs in, and narrowed inside
//! internally tagged enums to the key or value the message names (split from
//! [`super::error`], which owns key paths and their positions).

use std::ops::Range;

use toml::de::{DeTable, DeValue};

use super::error::{line_col, path_at, KeyPath, PathSeg, SceneError};

/// Builds a [`SceneError`] from a TOML parse or deserialisation error.
///
/// Three refinements over the `toml` crate's span, so that the error names the offending key:
/// - syntax errors (no document to walk) get the key of the assignment they occur in from
///   [`syntax_context`]; an unclosed multi-line value points at its key's line;
/// - errors inside internally tagged enums (lights, materials, fields, objects: serde
///   buffers their content and the span degrades to the whole table) are narrowed to the key
///   the message names (`unknown field `x``) or the value it quotes (`invalid type: string "x"`)
///   by [`narrow`].
pub fn from_toml(file: &str, src: &str, err: &toml::de::Error) -> SceneError {
    let message = err.message().trim().to_string();
    let Some(span) = err.span() else {
        return SceneError {
            file: file.to_string(),
            line: 0,
            col: 0,
            key: String::new(),
            message,
        };
    };
    let (mut line, mut col) = line_col(src, span.start);
    let mut message = message;
    let key = if DeTable::parse(src).is_err() {
        match syntax_context(src, span.start) {
            Some(ctx) => {
                if ctx.line != line {
                    message = format!("{message} (found at line {line}, column {col}; is a closing bracket missing?)");
                    (line, col) = (ctx.line, ctx.col);
                }
                ctx.path.to_string()
            }
            None => String::new(),
        }
    } else {
        let path = path_at(src, span.start);
        if let Some((p, r, words)) = in_scene_words(src, &path, &message) {
            (line, col) = line_col(src, r.start);
            return SceneError {
                file: file.to_string(),
                line,
                col,
                key: p.to_string(),
                message: words,
            };
        }
        match narrow(src, &path, &message) {
            Some((p, r)) => {
                (line, col) = line_col(src, r.start);
                p.to_string()
            }
            None => path.to_string(),
        }
    };
    SceneError {
        file: file.to_string(),
        line,
        col,
        key,
        message,
    }
}

/// The text between the first pair of backticks (or double quotes) after `prefix` in `msg`.
fn quoted_after<'m>(msg: &'m str, prefix: &str, quote: char) -> Option<&'m str> {
    let rest = &msg[msg.find(prefix)? + prefix.len()..];
    let rest = rest.strip_prefix(quote)?;
    Some(&rest[..rest.find(quote)?])
}

/// The value text and the expectation of a serde type error: "invalid type: integer `60`,
/// expected an array of length 3" gives ("60", "an array of length 3").
fn invalid_type(msg: &str) -> Option<(&str, &str)> {
    let rest = msg.strip_prefix("invalid type: ")?;
    let (found, expected) = rest.split_once(", expected ")?;
    let text = match found.find('`') {
        Some(i) => found[i + 1..].strip_suffix('`')?,
        None => found,
    };
    Some((text, expected))
}

/// Two serde messages said in the scene's words, with the key they are about (issue 16): a
/// number where three are expected ("expected an array of length 3") and an array where a
/// field table is expected ("expected variant identifier", serde reading the array's first
/// element as the `type`).
fn in_scene_words(src: &str, path: &KeyPath, msg: &str) -> Option<(KeyPath, Range<usize>, String)> {
    let (text, expected) = invalid_type(msg)?;
    let doc = DeTable::parse(src).ok()?;
    let mut value = DeValue::Table(doc.get_ref().clone());
    for seg in &path.0 {
        let next = match (seg, &value) {
            (PathSeg::Key(k), DeValue::Table(t)) => t.iter().find(|(key, _)| key.get_ref() == k)?.1.get_ref().clone(),
            (PathSeg::Index(i), DeValue::Array(a)) => a.get(*i)?.get_ref().clone(),
            _ => return None,
        };
        value = next;
    }
    let source = |r: &Range<usize>| src.get(r.clone()).unwrap_or("").trim();
    if let Some(n) = expected.strip_prefix("an array of length ") {
        // The key holding the scalar the message quotes.
        let quoted = |k: &str, v: &DeValue, parent: &DeTable| {
            !matches!(v, DeValue::Array(_) | DeValue::Table(_))
                && parent
                    .iter()
                    .find(|(key, _)| key.get_ref() == k)
                    .is_some_and(|(_, v)| source(&v.span()) == text)
        };
        let (p, r) = find_in(&value, path, &quoted, false)?;
        let key = match p.0.last() {
            Some(PathSeg::Key(k)) => k.clone(),
            _ => return None,
        };
        let example = if n == "3" {
            format!(" (linear RGB or x, y, z), e.g. `{key} = [{text}, {text}, {text}]`")
        } else {
            String::new()
        };
        return Some((p, r, format!("expected an array of {n} numbers{example}, got `{text}`")));
    }
    if expected == "variant identifier" {
        // The key whose value is an array starting with the quoted element.
        let (p, r) = find_in(
            &value,
            path,
            &|_, v, _| matches!(v, DeValue::Array(a) if a.first().is_some_and(|f| src.get(f.span()).is_some_and(|t| t.trim() == text))),
            false,
        )?;
        let key = match p.0.last() {
            Some(PathSeg::Key(k)) => k.clone(),
            _ => return None,
        };
        let arr = source(&r).to_string();
        return Some((
            p,
            r,
            format!(
                "expected a table with a `type` (e.g. `{key} = {{ type = \"constant\", value = {arr} }}`), got the array `{arr}`"
            ),
        ));
    }
    None
}

/// Narrows an error at table `path` to the key or value inside it that `msg` names.
pub fn narrow(src: &str, path: &KeyPath, msg: &str) -> Option<(KeyPath, Range<usize>)> {
    let doc = DeTable::parse(src).ok()?;
    let mut value = DeValue::Table(doc.get_ref().clone());
    for seg in &path.0 {
        let next = match (seg, &value) {
            (PathSeg::Key(k), DeValue::Table(t)) => t.iter().find(|(key, _)| key.get_ref() == k)?.1.get_ref().clone(),
            (PathSeg::Index(i), DeValue::Array(a)) => a.get(*i)?.get_ref().clone(),
            _ => return None,
        };
        value = next;
    }
    if let Some(field) = quoted_after(msg, "unknown field ", '`') {
        // Several tables below `path` may hold a key of that name (a valid `value` in the
        // density, an unknown one in the colour): prefer the table whose other keys are all
        // among the fields the message lists as expected.
        let expected: Vec<&str> = msg
            .split_once("expected")
            .map_or("", |(_, e)| e)
            .split('`')
            .skip(1)
            .step_by(2)
            .collect();
        let fits = |t: &DeTable| {
            t.iter()
                .map(|(k, _)| k.get_ref().as_ref())
                .all(|k: &str| k == field || k == "type" || expected.contains(&k))
        };
        let in_fitting_table = |k: &str, _: &DeValue, parent: &DeTable| k == field && fits(parent);
        return find_in(&value, path, &in_fitting_table, true)
            .or_else(|| find_in(&value, path, &|k, _, _| k == field, true));
    }
    if let Some(text) = quoted_after(msg, "invalid type: string ", '"') {
        return find_in(&value, path, &|_, v, _| v.as_str() == Some(text), false);
    }
    None
}

/// Depth-first search under `v` (at `path`) for the first entry for which
/// `pred(key, value, parent table)` holds; returns its path and the span of its key
/// (`key_span`) or of its value.
fn find_in(
    v: &DeValue,
    path: &KeyPath,
    pred: &dyn Fn(&str, &DeValue, &DeTable) -> bool,
    key_span: bool,
) -> Option<(KeyPath, Range<usize>)> {
    match v {
        DeValue::Table(t) => {
            for (k, val) in t.iter() {
                let p = path.key(k.get_ref());
                if pred(k.get_ref(), val.get_ref(), t) {
                    return Some((p, if key_span { k.span() } else { val.span() }));
                }
                if let Some(found) = find_in(val.get_ref(), &p, pred, key_span) {
                    return Some(found);
                }
            }
            None
        }
        DeValue::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, item)| find_in(item.get_ref(), &path.index(i), pred, key_span)),
        _ => None,
    }
}

/// Where a syntax error sits: the key of the assignment around it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SyntaxContext {
    /// Table path plus the assignment's key.
    pub path: KeyPath,
    /// 1-based line of the assignment's key.
    pub line: usize,
    /// 1-based column of the assignment's key.
    pub col: usize,
}

/// Splits a dotted TOML key (`a.b`, `"a b".c`) into its parts.
fn split_key(k: &str) -> Vec<String> {
    k.split('.')
        .map(|p| p.trim().trim_matches('"').trim_matches('\'').to_string())
        .collect()
}

/// The code part of a line (up to a `#` outside strings) and its bracket balance.
fn code_and_depth(line: &str) -> (&str, i32) {
    let (mut in_str, mut quote, mut depth) = (false, ' ', 0);
    for (i, ch) in line.char_indices() {
        match ch {
            '"' | '\'' if !in_str => (in_str, quote) = (true, ch),
            c if in_str && c == quote => in_str = false,
            '#' if !in_str => return (&line[..i], depth),
            '[' | '{' if !in_str => depth += 1,
            ']' | '}' if !in_str => depth -= 1,
            _ => {}
        }
    }
    (line, depth)
}

/// A textual scan for documents that do not parse: the table headers and assignments up to
/// `offset` give the key of the assignment the error is in (on its line, or inside its
/// unclosed multi-line value). `None` when the error is outside any assignment.
pub fn syntax_context(src: &str, offset: usize) -> Option<SyntaxContext> {
    let (err_line, _) = line_col(src, offset);
    let mut table = KeyPath::default();
    let mut array_counts: std::collections::BTreeMap<String, usize> = Default::default();
    let mut open: Option<(SyntaxContext, i32)> = None;
    for (i, raw) in src.lines().enumerate().take(err_line) {
        let n = i + 1;
        let (code, depth) = code_and_depth(raw);
        if let Some((ctx, d)) = open.take() {
            // A continuation line of an unclosed value.
            if n == err_line {
                return Some(ctx);
            }
            if d + depth > 0 {
                open = Some((ctx, d + depth));
            }
            continue;
        }
        let trimmed = code.trim_start();
        let indent = code.len() - trimmed.len();
        if let Some(h) = trimmed.strip_prefix("[[") {
            let name = h.split("]]").next().unwrap_or("").trim().to_string();
            let count = array_counts.entry(name.clone()).or_insert(0);
            table = KeyPath(split_key(&name).into_iter().map(PathSeg::Key).collect()).index(*count);
            *count += 1;
        } else if let Some(h) = trimmed.strip_prefix('[') {
            let name = h.split(']').next().unwrap_or("").trim();
            table = KeyPath(split_key(name).into_iter().map(PathSeg::Key).collect());
        } else if let Some(eq) = trimmed.find('=') {
            let mut path = table.clone();
            for k in split_key(&trimmed[..eq]) {
                path = path.key(&k);
            }
            let ctx = SyntaxContext {
                path,
                line: n,
                col: indent + 1,
            };
            let (_, value_depth) = code_and_depth(&trimmed[eq + 1..]);
            if n == err_line {
                return Some(ctx);
            }
            if value_depth > 0 {
                open = Some((ctx, value_depth));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn syntax_context_names_the_assignment_and_skips_comments_and_strings() {
        let src = "[camera] # a [comment\nfov = 30 deg\n\n[[lights]]\n[[lights]]\nname = \"[x\"\nintensity = [1,\n  2\n[materials.wax]\n";
        let ctx = syntax_context(src, src.find("deg").unwrap()).unwrap();
        assert_eq!((ctx.path.to_string(), ctx.line, ctx.col), ("camera.fov".into(), 2, 1));
        let ctx = syntax_context(src, src.find("[materials").unwrap()).unwrap();
        assert_eq!((ctx.path.to_string(), ctx.line), ("lights[1].intensity".into(), 7));
        assert_eq!(syntax_context("[a]\n[b\n", 5), None);
    }
}
