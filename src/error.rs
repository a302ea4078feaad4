//! Error helpers shared by the library's typed errors.

/// `e` and its chain of sources as one line, `outer: inner: innermost`, the form the scene's
/// error messages embed (what `anyhow`'s `{:#}` prints, for a typed error).
pub fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut out = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        out.push_str(": ");
        out.push_str(&s.to_string());
        source = s.source();
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn chain_joins_every_source() {
        let e = translucent_vdb::FileError::Io {
            path: "a.vdb".into(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
        };
        assert_eq!(super::chain(&e), "cannot access a.vdb: gone");
    }
}
