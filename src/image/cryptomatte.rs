//! Cryptomatte (Psyop's Cryptomatte specification 1.1.0, Friedman and Jones 2015): ID mattes
//! of objects and materials with anti-aliased coverage, as Nuke's, Blender's and Fusion's
//! Cryptomatte nodes read them.
//!
//! - **IDs.** A name's id is the 32-bit MurmurHash3 (`MurmurHash3_x86_32`, seed 0) of its UTF-8
//!   bytes, turned into an `f32` bit for bit except that the exponent bits are clamped to
//!   `[1, 254]`: the id is never a NaN, an infinity, zero or a denormal, so every tool keeps
//!   it exactly ([`id_of_hash`]).
//! - **Channels.** A type `T` (`CryptoObject`, `CryptoMaterial`) has [`RANKS`] ranked
//!   `(id, coverage)` pairs per pixel in `T00.R/G/B/A`, `T01.R/G/B/A`, ...: rank 0's id and
//!   coverage in `T00.R` and `T00.G`, rank 1's in `T00.B` and `T00.A`, and so on (six ranks,
//!   the specification's suggested default: three layers). Ranks are ordered by coverage,
//!   highest first (ties: the smaller id bits first); unused ranks are `(0, 0)`.
//! - **Coverage.** The summed pixel-filter weight of the samples whose first hit is the name,
//!   divided by the pixel's total weight; background samples have no id, so a pixel's
//!   coverages sum to its alpha.
//! - **Preview.** `T.R`, `T.G`, `T.B` (the layer named by the type alone): the specification's
//!   "normally filtered" keyable image, each pixel the coverage-weighted sum over every name
//!   it holds of that name's [`preview_rgb`], the specification's `hash_name_rgb`: the id in R
//!   and two colours from the hash's low bits in G and B (`(hash << 8) / (2^32 - 1)` and
//!   `(hash << 16) / (2^32 - 1)`), so a viewer shows each matte as its own flat colour with
//!   anti-aliased edges (the colour-coded preview of Nuke's Cryptomatte node). Decoders do not
//!   read it; the ranked layers stay the mattes.
//! - **Metadata.** For each type, under the key `K` = the first 7 hex digits of the MurmurHash3
//!   of the type's name: `cryptomatte/K/name` (the type name), `cryptomatte/K/hash`
//!   (`MurmurHash3_32`), `cryptomatte/K/conversion` (`uint32_to_float32`) and
//!   `cryptomatte/K/manifest`, a JSON object from each name to the 8 hex digits of its id's
//!   `f32` bits ([`manifest`]). Attribute names stay within OpenEXR's 31 characters.
//!
//! Nothing here knows the scene: the renderer gives names and per-pixel coverages
//! ([`crate::integrator::aovs`]).

use std::collections::BTreeMap;
use std::fmt::Write;

/// The ranks (id and coverage pairs) written per pixel and type: three RGBA layers.
pub const RANKS: usize = 6;

/// The `hash` metadata: the only hash the specification defines.
pub const HASH: &str = "MurmurHash3_32";

/// The `conversion` metadata: the only conversion the specification defines.
pub const CONVERSION: &str = "uint32_to_float32";

/// The type name of object mattes.
pub const OBJECT_TYPE: &str = "CryptoObject";

/// The type name of material mattes.
pub const MATERIAL_TYPE: &str = "CryptoMaterial";

/// MurmurHash3's 32-bit x86 variant (Appleby, SMHasher `MurmurHash3_x86_32`) of `data` with
/// `seed`.
pub fn murmur3_x86_32(data: &[u8], seed: u32) -> u32 {
    const C1: u32 = 0xcc9e_2d51;
    const C2: u32 = 0x1b87_3593;
    let scramble = |k: u32| k.wrapping_mul(C1).rotate_left(15).wrapping_mul(C2);
    let mut h = seed;
    let mut blocks = data.chunks_exact(4);
    for b in &mut blocks {
        h ^= scramble(u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        h = h.rotate_left(13).wrapping_mul(5).wrapping_add(0xe654_6b64);
    }
    let tail = blocks.remainder();
    if !tail.is_empty() {
        let k = tail.iter().rev().fold(0u32, |k, &b| (k << 8) | b as u32);
        h ^= scramble(k);
    }
    // The length is mixed in modulo 2^32, as the reference's `int len` does for inputs it takes.
    h ^= data.len() as u32;
    h ^= h >> 16;
    h = h.wrapping_mul(0x85eb_ca6b);
    h ^= h >> 13;
    h = h.wrapping_mul(0xc2b2_ae35);
    h ^ (h >> 16)
}

/// The id of hash `hash` (`uint32_to_float32`): its bits with the exponent clamped to
/// `[1, 254]`, so never NaN, infinite, zero or denormal.
pub fn id_of_hash(hash: u32) -> f32 {
    let exponent = ((hash >> 23) & 0xff).clamp(1, 254);
    f32::from_bits((hash & 0x807f_ffff) | (exponent << 23))
}

/// The id of `name`: [`id_of_hash`] of its MurmurHash3 with seed 0.
pub fn id_of_name(name: &str) -> f32 {
    id_of_hash(murmur3_x86_32(name.as_bytes(), 0))
}

/// The preview colour of a name of hash `hash` (the specification's `hash_name_rgb`): its id
/// ([`id_of_hash`]) in R, `(hash << 8) / (2^32 - 1)` in G and `(hash << 16) / (2^32 - 1)` in B
/// (shifts in 32 bits, so G and B come from the hash's low 24 and 16 bits), G and B in [0, 1].
pub fn preview_rgb(hash: u32) -> [f32; 3] {
    let unit = |h: u32| (h as f64 / u32::MAX as f64) as f32;
    [id_of_hash(hash), unit(hash << 8), unit(hash << 16)]
}

/// The preview channels of type `type_name` (see the module doc) for per-pixel colours
/// `pixels` (each the coverage-weighted sum of its names' [`preview_rgb`]): `T.R`, `T.G`,
/// `T.B` as `(EXR name, values)`.
pub fn preview_channels(type_name: &str, pixels: &[[f32; 3]]) -> Vec<(String, Vec<f32>)> {
    ["R", "G", "B"]
        .iter()
        .enumerate()
        .map(|(c, name)| (format!("{type_name}.{name}"), pixels.iter().map(|p| p[c]).collect()))
        .collect()
}

/// The metadata key of type `type_name`: the first 7 hex digits of its MurmurHash3.
pub fn type_key(type_name: &str) -> String {
    let mut s = format!("{:08x}", murmur3_x86_32(type_name.as_bytes(), 0));
    s.truncate(7);
    s
}

/// The manifest of `names`: a JSON object from each distinct name to the 8 lower-case hex
/// digits of its id's bits, in name order. Non-ASCII characters are written as `\u` escapes, so
/// the attribute is ASCII (every EXR reader keeps it) and decodes to the UTF-8 name hashed.
pub fn manifest<S: AsRef<str>>(names: &[S]) -> String {
    let by_name: BTreeMap<&str, u32> = names
        .iter()
        .map(|n| (n.as_ref(), id_of_name(n.as_ref()).to_bits()))
        .collect();
    let mut s = String::from("{");
    for (i, (name, bits)) in by_name.iter().enumerate() {
        if i > 0 {
            s.push(',');
        }
        json_string(&mut s, name);
        let _ = write!(s, ":\"{bits:08x}\"");
    }
    s.push('}');
    s
}

/// Appends `v` to `out` as a JSON string literal, ASCII only.
fn json_string(out: &mut String, v: &str) {
    out.push('"');
    for c in v.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            ' '..='~' => out.push(c),
            _ => {
                let mut units = [0u16; 2];
                for u in c.encode_utf16(&mut units) {
                    let _ = write!(out, "\\u{u:04x}");
                }
            }
        }
    }
    out.push('"');
}

/// The header attributes of type `type_name` over `names`: `(full attribute name, text)` for
/// `name`, `hash`, `conversion` and `manifest` (see the module doc).
pub fn metadata<S: AsRef<str>>(type_name: &str, names: &[S]) -> Vec<(String, String)> {
    let key = type_key(type_name);
    [
        ("name", type_name.to_string()),
        ("hash", HASH.to_string()),
        ("conversion", CONVERSION.to_string()),
        ("manifest", manifest(names)),
    ]
    .into_iter()
    .map(|(k, v)| (format!("cryptomatte/{key}/{k}"), v))
    .collect()
}

/// `(id, coverage)` pairs with equal ids merged (coverage summed), ranked highest coverage
/// first (ties: smaller id bits first), the first [`RANKS`] kept and the rest padded with
/// `(0, 0)`.
pub fn ranked(pairs: impl IntoIterator<Item = (f32, f32)>) -> [(f32, f32); RANKS] {
    let mut merged: Vec<(f32, f32)> = Vec::new();
    for (id, c) in pairs {
        match merged.iter_mut().find(|(i, _)| i.to_bits() == id.to_bits()) {
            Some((_, sum)) => *sum += c,
            None => merged.push((id, c)),
        }
    }
    merged.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.to_bits().cmp(&b.0.to_bits())));
    let mut out = [(0.0, 0.0); RANKS];
    for (o, p) in out.iter_mut().zip(merged) {
        *o = p;
    }
    out
}

/// The channels of type `type_name` for per-pixel ranked pairs `pixels` (see [`ranked`]):
/// `T00.R`, `T00.G`, `T00.B`, `T00.A`, `T01.R`, ... as `(EXR name, values)`.
pub fn channels(type_name: &str, pixels: &[[(f32, f32); RANKS]]) -> Vec<(String, Vec<f32>)> {
    let mut out = Vec::with_capacity(RANKS * 2);
    for layer in 0..RANKS.div_ceil(2) {
        for (c, name) in ["R", "G", "B", "A"].iter().enumerate() {
            let rank = layer * 2 + c / 2;
            let values = pixels
                .iter()
                .map(|p| p.get(rank).map_or(0.0, |&(id, cov)| if c % 2 == 0 { id } else { cov }))
                .collect();
            out.push((format!("{type_name}{layer:02}.{name}"), values));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Published MurmurHash3_x86_32 vectors (SMHasher's verification values as listed with
    /// the reference implementation's ports), including every tail length.
    #[test]
    fn murmur3_matches_published_vectors() {
        let cases: [(&[u8], u32, u32); 11] = [
            (b"", 0, 0),
            (b"", 1, 0x514e_28b7),
            (b"", 0xffff_ffff, 0x81f1_6f39),
            (&[0, 0, 0, 0], 0, 0x2362_f9de),
            (b"a", 0x9747_b28c, 0x7fa0_9ea6),
            (b"aa", 0x9747_b28c, 0x5d21_1726),
            (b"aaa", 0x9747_b28c, 0x283e_0130),
            (b"aaaa", 0x9747_b28c, 0x5a97_808a),
            (b"abcd", 0x9747_b28c, 0xf047_8627),
            (b"Hello, world!", 0x9747_b28c, 0x2488_4cba),
            (b"The quick brown fox jumps over the lazy dog", 0x9747_b28c, 0x2fa8_26cd),
        ];
        for (data, seed, want) in cases {
            assert_eq!(murmur3_x86_32(data, seed), want, "{data:?} seed {seed:#x}");
        }
    }

    /// The specification's own manifest examples: names to the hex of their ids' bits.
    #[test]
    fn ids_match_the_specification_examples() {
        for (name, hex) in [
            ("bunny", "13851a76"),
            ("default", "42c9679f"),
            ("bunny_porcelain_mat", "b24b26d4"),
        ] {
            assert_eq!(format!("{:08x}", id_of_name(name).to_bits()), hex, "{name}");
        }
    }

    #[test]
    fn ids_are_never_nan_infinite_zero_or_denormal() {
        for h in [
            0u32,
            0x7f80_0000,
            0xff80_0001,
            0x0000_0001,
            0x8000_0000,
            u32::MAX,
            0x7fff_ffff,
        ] {
            let f = id_of_hash(h);
            assert!(f.is_normal(), "{h:#x} -> {f}");
            // Only the exponent may change.
            assert_eq!(f.to_bits() & 0x807f_ffff, h & 0x807f_ffff);
        }
    }

    #[test]
    fn keys_are_seven_hex_digits_of_the_type_hash() {
        let k = type_key(OBJECT_TYPE);
        assert_eq!(k.len(), 7);
        assert!(format!("{:08x}", murmur3_x86_32(OBJECT_TYPE.as_bytes(), 0)).starts_with(&k));
        assert_ne!(k, type_key(MATERIAL_TYPE));
        let attrs = metadata(OBJECT_TYPE, &["a"]);
        assert!(attrs.iter().all(|(n, _)| n.len() <= 31), "{attrs:?}");
        assert!(attrs.contains(&(format!("cryptomatte/{k}/hash"), "MurmurHash3_32".into())));
    }

    /// The manifest is JSON whose values are the hex of each name's id, escapes included.
    #[test]
    fn the_manifest_decodes_to_each_names_id() {
        let names = ["wax", "objects[0]", "quo\"te", "back\\slash", "jadé", "wax"];
        let m: BTreeMap<String, String> = serde_json::from_str(&manifest(&names)).unwrap();
        assert_eq!(m.len(), 5);
        for n in names {
            let bits = u32::from_str_radix(&m[n], 16).unwrap();
            assert_eq!(f32::from_bits(bits).to_bits(), id_of_name(n).to_bits(), "{n}");
        }
        assert!(manifest(&names).is_ascii());
    }

    /// The preview colour is the specification's `hash_name_rgb`: the id, then the hash's low
    /// bits shifted to the top over 2^32 - 1; distinct names get distinct colours.
    #[test]
    fn preview_colours_follow_the_specification() {
        let h = murmur3_x86_32(b"bunny", 0);
        let [r, g, b] = preview_rgb(h);
        assert_eq!(r.to_bits(), id_of_name("bunny").to_bits());
        assert_eq!(g, ((h << 8) as f64 / 4_294_967_295.0) as f32);
        assert_eq!(b, ((h & 0xffff) as f64 * 65536.0 / 4_294_967_295.0) as f32);
        assert_eq!(
            preview_rgb(0xffff_ffff)[1..],
            [
                ((0xffff_ff00u32) as f64 / 4_294_967_295.0) as f32,
                ((0xffff_0000u32) as f64 / 4_294_967_295.0) as f32
            ]
        );
        let names = ["objects[0]", "objects[1]", "objects[2]", "wax", "floor"];
        for (i, a) in names.iter().enumerate() {
            for b in &names[i + 1..] {
                let (pa, pb) = (
                    preview_rgb(murmur3_x86_32(a.as_bytes(), 0)),
                    preview_rgb(murmur3_x86_32(b.as_bytes(), 0)),
                );
                assert!((pa[1] - pb[1]).abs() + (pa[2] - pb[2]).abs() > 1e-3, "{a} {b}");
            }
        }
        let ch = preview_channels(OBJECT_TYPE, &[[1.0, 0.5, 0.25]]);
        let names: Vec<&str> = ch.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["CryptoObject.R", "CryptoObject.G", "CryptoObject.B"]);
        assert_eq!(ch[2].1, [0.25]);
    }

    #[test]
    fn ranking_merges_equal_ids_orders_by_coverage_and_pads() {
        let (a, b, c) = (id_of_name("a"), id_of_name("b"), id_of_name("c"));
        let r = ranked([(a, 0.25), (b, 0.5), (a, 0.125), (c, 0.0625)]);
        assert_eq!(r[0], (b, 0.5));
        assert_eq!(r[1], (a, 0.375));
        assert_eq!(r[2], (c, 0.0625));
        assert_eq!(r[3..], [(0.0, 0.0); 3]);
        let ch = channels(OBJECT_TYPE, &[r]);
        let names: Vec<&str> = ch.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names[..5],
            [
                "CryptoObject00.R",
                "CryptoObject00.G",
                "CryptoObject00.B",
                "CryptoObject00.A",
                "CryptoObject01.R"
            ]
        );
        assert_eq!(ch.len(), 12);
        assert_eq!((ch[0].1[0], ch[1].1[0], ch[2].1[0], ch[3].1[0]), (b, 0.5, a, 0.375));
        assert_eq!((ch[4].1[0], ch[5].1[0]), (c, 0.0625));
    }
}
