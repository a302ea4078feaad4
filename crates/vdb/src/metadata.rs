//! The `.vdb` file header and metadata maps (OpenVDB `io/Archive.cc` `readHeader`,
//! `MetaMap::readMeta`; format notes §1-§2 in `shared/reference/openvdb-format.md`).
//!
//! Header: magic `0x56444220` as an `i64`, file version (222-224 supported), library
//! major/minor, a "has grid offsets" byte, a 36-character ASCII UUID without length prefix,
//! the file-level metadata map, and an `i32` grid count.
//!
//! A metadata map is a `u32` count of `(str name, str type, u32 nbytes, value)` entries. Known
//! types are decoded; a known type with the wrong byte count is an error, an unknown type is
//! kept as raw bytes (the reference library does the same).

use glam::{DVec3, IVec3, Vec3};

use super::bytes::{Cursor, PutLe, VdbResult};

/// The file magic, `" BDV"` followed by four zero bytes, read as a little-endian `i64`.
pub const MAGIC: i64 = 0x5644_4220;
/// Oldest file format version read: per-grid compression and the per-block metadata byte.
pub const MIN_VERSION: u32 = 222;
/// Newest file format version read (OpenVDB 6 to 12 write it).
pub const MAX_VERSION: u32 = 224;

/// The file header.
#[derive(Clone, Debug, PartialEq)]
pub struct FileHeader {
    /// File format version (222-224).
    pub version: u32,
    /// Library version that wrote the file (informational).
    pub library: (u32, u32),
    /// Whether grid descriptors hold valid byte offsets (1 for files, 0 for streams).
    pub has_grid_offsets: bool,
    /// The file's UUID, as written.
    pub uuid: String,
    /// File-level metadata.
    pub metadata: Vec<(String, MetaValue)>,
}

/// One metadata value.
#[derive(Clone, Debug, PartialEq)]
pub enum MetaValue {
    /// `string`.
    String(String),
    /// `bool`.
    Bool(bool),
    /// `int32`.
    Int32(i32),
    /// `int64`.
    Int64(i64),
    /// `float`.
    Float(f32),
    /// `double`.
    Double(f64),
    /// `vec3i`.
    Vec3i(IVec3),
    /// `vec3s`.
    Vec3s(Vec3),
    /// `vec3d`.
    Vec3d(DVec3),
    /// Any other type, kept as its type name and raw bytes.
    Other {
        /// The type name in the file.
        type_name: String,
        /// The raw value bytes.
        bytes: Vec<u8>,
    },
}

impl MetaValue {
    /// The OpenVDB type name.
    pub fn type_name(&self) -> &str {
        match self {
            MetaValue::String(_) => "string",
            MetaValue::Bool(_) => "bool",
            MetaValue::Int32(_) => "int32",
            MetaValue::Int64(_) => "int64",
            MetaValue::Float(_) => "float",
            MetaValue::Double(_) => "double",
            MetaValue::Vec3i(_) => "vec3i",
            MetaValue::Vec3s(_) => "vec3s",
            MetaValue::Vec3d(_) => "vec3d",
            MetaValue::Other { type_name, .. } => type_name,
        }
    }

    /// The value's bytes as stored in the file.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::new();
        match self {
            MetaValue::String(s) => b.extend_from_slice(s.as_bytes()),
            MetaValue::Bool(v) => b.push(*v as u8),
            MetaValue::Int32(v) => b.put_i32(*v),
            MetaValue::Int64(v) => b.put_i64(*v),
            MetaValue::Float(v) => b.extend_from_slice(&v.to_le_bytes()),
            MetaValue::Double(v) => b.put_f64(*v),
            MetaValue::Vec3i(v) => v.to_array().iter().for_each(|c| b.put_i32(*c)),
            MetaValue::Vec3s(v) => v.to_array().iter().for_each(|c| b.extend_from_slice(&c.to_le_bytes())),
            MetaValue::Vec3d(v) => v.to_array().iter().for_each(|c| b.put_f64(*c)),
            MetaValue::Other { bytes, .. } => b.extend_from_slice(bytes),
        }
        b
    }

    fn decode(type_name: &str, raw: &[u8], c: &Cursor) -> VdbResult<MetaValue> {
        let fixed = |n: usize| {
            if raw.len() == n {
                Ok(())
            } else {
                Err(c.err(format!(
                    "metadata of type {type_name} has {} bytes, expected {n}",
                    raw.len()
                )))
            }
        };
        let mut r = Cursor::new(raw);
        Ok(match type_name {
            "string" => MetaValue::String(String::from_utf8_lossy(raw).into_owned()),
            "bool" => {
                fixed(1)?;
                MetaValue::Bool(raw[0] != 0)
            }
            "int32" => {
                fixed(4)?;
                MetaValue::Int32(r.i32("int32")?)
            }
            "int64" => {
                fixed(8)?;
                MetaValue::Int64(r.i64("int64")?)
            }
            "float" => {
                fixed(4)?;
                MetaValue::Float(r.f32("float")?)
            }
            "double" => {
                fixed(8)?;
                MetaValue::Double(r.f64("double")?)
            }
            "vec3i" => {
                fixed(12)?;
                MetaValue::Vec3i(r.vec3i("vec3i")?)
            }
            "vec3s" => {
                fixed(12)?;
                MetaValue::Vec3s(Vec3::new(r.f32("vec3s")?, r.f32("vec3s")?, r.f32("vec3s")?))
            }
            "vec3d" => {
                fixed(24)?;
                MetaValue::Vec3d(r.vec3d("vec3d")?)
            }
            _ => MetaValue::Other {
                type_name: type_name.to_string(),
                bytes: raw.to_vec(),
            },
        })
    }
}

/// Reads a metadata map. Each entry takes at least 12 bytes, so the entry list is bounded by
/// the file length; it grows as entries are read, never from the stored count.
pub fn read_meta_map(c: &mut Cursor) -> VdbResult<Vec<(String, MetaValue)>> {
    let count = c.u32("metadata count")? as usize;
    c.need(count.saturating_mul(12), "metadata entries")?;
    let mut out = Vec::new();
    for _ in 0..count {
        let name = c.string("metadata name")?;
        let type_name = c.string("metadata type name")?;
        let raw = c.bytes_u32("metadata value")?;
        let value = MetaValue::decode(&type_name, raw, c)?;
        out.push((name, value));
    }
    Ok(out)
}

/// Writes a metadata map, entries sorted by name as the reference library does.
pub fn write_meta_map(out: &mut Vec<u8>, entries: &[(String, MetaValue)]) {
    let mut sorted: Vec<&(String, MetaValue)> = entries.iter().collect();
    sorted.sort_by(|a, b| a.0.cmp(&b.0));
    out.put_u32(sorted.len() as u32);
    for (name, value) in sorted {
        out.put_str(name);
        out.put_str(value.type_name());
        let bytes = value.to_bytes();
        out.put_u32(bytes.len() as u32);
        out.extend_from_slice(&bytes);
    }
}

/// Looks up a metadata entry by name.
pub fn meta_get<'a>(entries: &'a [(String, MetaValue)], key: &str) -> Option<&'a MetaValue> {
    entries.iter().find(|(k, _)| k == key).map(|(_, v)| v)
}

/// Reads the file header up to and including the file metadata; returns it and the grid count.
pub fn read_header(c: &mut Cursor) -> VdbResult<(FileHeader, usize)> {
    let magic = c.i64("file magic")?;
    if magic != MAGIC {
        return Err(c.err(format!("not a VDB file (magic {magic:#x}, expected {MAGIC:#x})")));
    }
    let version = c.u32("file version")?;
    if !(MIN_VERSION..=MAX_VERSION).contains(&version) {
        return Err(c.err(format!(
            "VDB file format version {version} is not supported (this reader handles {MIN_VERSION}-{MAX_VERSION})"
        )));
    }
    let library = (c.u32("library major version")?, c.u32("library minor version")?);
    let has_grid_offsets = match c.u8("has-grid-offsets flag")? {
        0 => false,
        1 => true,
        b => return Err(c.err(format!("has-grid-offsets flag is {b}, expected 0 or 1"))),
    };
    let uuid_bytes = c.take(36, "file UUID")?;
    if !uuid_bytes.iter().all(|b| b.is_ascii_graphic()) {
        return Err(c.err("file UUID is not 36 printable ASCII characters"));
    }
    let uuid = String::from_utf8_lossy(uuid_bytes).into_owned();
    let metadata = read_meta_map(c)?;
    let count = c.i32("grid count")?;
    if count < 0 {
        return Err(c.err(format!("negative grid count {count}")));
    }
    Ok((
        FileHeader {
            version,
            library,
            has_grid_offsets,
            uuid,
            metadata,
        },
        count as usize,
    ))
}

/// Writes the file header (version 224, library 10.0, with grid offsets) and the grid count.
pub fn write_header(out: &mut Vec<u8>, uuid: &str, metadata: &[(String, MetaValue)], grid_count: usize) {
    out.put_i64(MAGIC);
    out.put_u32(MAX_VERSION);
    out.put_u32(10);
    out.put_u32(0);
    out.push(1);
    let mut id = uuid.as_bytes().to_vec();
    id.resize(36, b'0');
    out.extend_from_slice(&id);
    write_meta_map(out, metadata);
    out.put_i32(grid_count as i32);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_round_trips_and_checks_magic() {
        let meta = vec![
            ("b".to_string(), MetaValue::Int32(-3)),
            ("a".to_string(), MetaValue::String("x".into())),
        ];
        let mut out = Vec::new();
        write_header(&mut out, "12345678-1234-1234-1234-123456789abc", &meta, 2);
        let (h, n) = read_header(&mut Cursor::new(&out)).unwrap();
        assert_eq!((h.version, n), (224, 2));
        assert_eq!(meta_get(&h.metadata, "b"), Some(&MetaValue::Int32(-3)));
        assert_eq!(h.metadata[0].0, "a", "entries are written sorted by name");
        out[0] ^= 1;
        assert!(read_header(&mut Cursor::new(&out))
            .unwrap_err()
            .message
            .contains("not a VDB"));
    }
}
