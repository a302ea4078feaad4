//! Cache keys: everything that determines a baked grid's values, as named parameters and a
//! 128-bit hash of them (xxh3-128).
//!
//! The parameters are kept by name (`density.octaves = 6`, `grid.voxel_size = 0.015625`) in
//! the cache file's header, so a mismatch can name the parameter that differs. Floats are
//! written with Rust's shortest round-trip formatting, so equal values give equal text.

use std::collections::BTreeMap;

use xxhash_rust::xxh3::xxh3_128;

/// Named parameters that determine a grid's values.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CacheKey {
    /// Parameter name to value text, sorted by name.
    pub params: BTreeMap<String, String>,
}

impl CacheKey {
    /// Adds a parameter.
    pub fn set(&mut self, name: &str, value: impl std::fmt::Debug) -> &mut Self {
        self.params.insert(name.to_string(), format!("{value:?}"));
        self
    }

    /// The 128-bit hash, as 32 hex digits.
    pub fn hash_hex(&self) -> String {
        let mut text = String::new();
        for (k, v) in &self.params {
            text.push_str(k);
            text.push('=');
            text.push_str(v);
            text.push('\n');
        }
        format!("{:032x}", xxh3_128(text.as_bytes()))
    }

    /// The first parameter whose value differs between `self` (expected) and `found`, as a
    /// sentence, or `None` when the keys are equal.
    pub fn mismatch(&self, found: &CacheKey) -> Option<String> {
        for (k, v) in &self.params {
            match found.params.get(k) {
                None => return Some(format!("parameter {k} is missing from the cache (scene has {v})")),
                Some(f) if f != v => return Some(format!("parameter {k} differs: scene has {v}, cache has {f}")),
                _ => {}
            }
        }
        found
            .params
            .keys()
            .find(|k| !self.params.contains_key(*k))
            .map(|k| format!("parameter {k} is in the cache but not in the scene"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_params_equal_hash_and_mismatch_names_the_parameter() {
        let mut a = CacheKey::default();
        a.set("density.octaves", 6).set("grid.voxel_size", 0.015625f32);
        let mut b = a.clone();
        assert_eq!(a.hash_hex(), b.hash_hex());
        assert!(a.mismatch(&b).is_none());
        b.set("density.octaves", 5);
        assert_ne!(a.hash_hex(), b.hash_hex());
        let m = a.mismatch(&b).unwrap();
        assert!(
            m.contains("density.octaves") && m.contains('6') && m.contains('5'),
            "{m}"
        );
    }
}
