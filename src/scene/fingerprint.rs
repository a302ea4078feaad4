//! The identity of a render's inputs: a scene description's canonical text plus the content
//! hash of every file it references (Cargo's fingerprints and content-addressed build caches
//! work the same way).
//!
//! [`Fingerprint::of`] takes the description as the build reads it (every default filled in,
//! every command-line override applied: see [`super::load::SceneSource`]) and replaces each
//! path it names (meshes, VDB files, named density, colour and light caches, environment
//! maps) by `xxh3:` and the 128-bit XXH3 of the file's bytes, read in 1 MiB chunks and hashed
//! once per file however many keys name it. The result, serialised as TOML, is the canonical
//! text. So two descriptions that differ only in where their files are (a renamed or moved but
//! identical file, another folder for the scene file) have one fingerprint, and a file edited
//! anywhere (one vertex of a mesh, one voxel of a VDB, one texel of a map) has another. A
//! named file that does not exist (a light cache that `bake` is to write) is `absent`.
//!
//! The frame of an animation and the window of a tile are not in the description, so every
//! frame and tile of one job shares the fingerprint (`translucent merge` refuses tiles of other
//! frames by the header's `frame` and camera matrices). Nothing here formats a built value:
//! loaded grids, meshes and maps are never read, only their files' bytes.
//!
//! [`Fingerprint::light`] is the part of one light that a light cache baked from it depends on:
//! its description without its name and cache file, its map by content.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};

use thiserror::Error;
use xxhash_rust::xxh3::Xxh3;

use super::desc::{LightDesc, SceneDesc};

/// Version of the canonical form: bump it when the text or what it covers changes, so that
/// hashes of two versions never compare equal by accident.
pub const FINGERPRINT_VERSION: u32 = 2;

/// Why a fingerprint could not be taken.
#[derive(Debug, Error)]
pub enum FingerprintError {
    /// A referenced file exists but could not be read.
    #[error("cannot read {} (`{key}`) to fingerprint it", path.display())]
    Read {
        /// The key that names the file (`objects[0].path`).
        key: String,
        /// The file as resolved against the scene's folder.
        path: PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// The description could not be serialised (a bug: every description serialises).
    #[error("cannot write the scene description as TOML: {0}")]
    Serialise(#[from] toml::ser::Error),
}

/// The identity of a scene's inputs (see the module doc).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fingerprint {
    canonical: String,
    lights: Vec<String>,
}

/// The content hashes of the files of one description, each file hashed once.
struct FileHashes<'a> {
    base: &'a Path,
    seen: BTreeMap<PathBuf, String>,
}

impl FileHashes<'_> {
    /// `xxh3:HEX` of the file `name` (relative to the scene's folder), `absent` when it does
    /// not exist.
    fn of(&mut self, key: String, name: &str) -> Result<String, FingerprintError> {
        let path = self.base.join(name);
        // One entry per file, whatever path names it (`a.vdb`, `./a.vdb`, a link).
        let id = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
        if let Some(h) = self.seen.get(&id) {
            return Ok(h.clone());
        }
        let h = match hash_file(&path) {
            Ok(h) => format!("xxh3:{h:032x}"),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => "absent".to_string(),
            Err(source) => return Err(FingerprintError::Read { key, path, source }),
        };
        self.seen.insert(id, h.clone());
        Ok(h)
    }

    /// Replaces `name` by its file's hash.
    fn replace(&mut self, key: String, name: &mut String) -> Result<(), FingerprintError> {
        *name = self.of(key, name)?;
        Ok(())
    }
}

/// The 128-bit XXH3 of a file's bytes, streamed.
pub fn hash_file(path: &Path) -> std::io::Result<u128> {
    let mut f = std::fs::File::open(path)?;
    let mut h = Xxh3::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = match f.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        h.update(&buf[..n]);
    }
    Ok(h.digest128())
}

impl Fingerprint {
    /// The fingerprint of `desc`, whose relative paths resolve against `base` (the scene
    /// file's folder).
    pub fn of(desc: &SceneDesc, base: &Path) -> Result<Fingerprint, FingerprintError> {
        let mut files = FileHashes {
            base,
            seen: BTreeMap::new(),
        };
        let mut d = desc.clone();
        for (i, l) in d.lights.iter_mut().enumerate() {
            if let Some((k, file)) = l.file_mut() {
                files.replace(format!("lights[{i}].{k}"), file)?;
            }
        }
        for (name, m) in d.materials.iter_mut() {
            for (k, file) in m.files_mut() {
                files.replace(format!("materials.{name}.{k}"), file)?;
            }
        }
        for (i, o) in d.objects.iter_mut().enumerate() {
            if let Some((k, file)) = o.file_mut() {
                files.replace(format!("objects[{i}].{k}"), file)?;
            }
        }
        let lights = d
            .lights
            .iter()
            .map(|l| {
                let l = l.identity();
                let text = toml::to_string(&Tagged { light: l })?;
                Ok(format!("{:032x}", xxhash_rust::xxh3::xxh3_128(text.as_bytes())))
            })
            .collect::<Result<Vec<_>, FingerprintError>>()?;
        Ok(Fingerprint {
            canonical: toml::to_string(&d)?,
            lights,
        })
    }

    /// The canonical text: the description with every path replaced by its file's hash.
    pub fn canonical(&self) -> &str {
        &self.canonical
    }

    /// The 128-bit identity of the inputs: the canonical text, [`FINGERPRINT_VERSION`] and
    /// the crate version.
    pub fn hash(&self) -> u128 {
        let mut h = Xxh3::new();
        h.update(
            format!(
                "translucent fingerprint v{FINGERPRINT_VERSION}\n{}\n",
                env!("CARGO_PKG_VERSION")
            )
            .as_bytes(),
        );
        h.update(self.canonical.as_bytes());
        h.digest128()
    }

    /// The identity of light `i` (32 hex digits) for light-cache keys: its description less
    /// its name and cache file, its map by content; `None` past the last light.
    pub fn light(&self, i: usize) -> Option<&str> {
        self.lights.get(i).map(String::as_str)
    }
}

/// A light as a TOML table (a bare enum serialises only inside a table).
#[derive(serde::Serialize)]
struct Tagged {
    light: LightDesc,
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = r#"
[camera]
position = [0, 0, 5]
resolution = [8, 8]
[[lights]]
type = "environment"
map = "sky.bin"
name = "sky"
[materials.m]
type = "translucent"
sigma_a = [1, 1, 1]
sigma_s = [1, 1, 1]
density = { type = "grid", path = "d.bin" }
colour = { type = "grid", path = "./d.bin" }
[[objects]]
type = "mesh"
path = "m.bin"
material = "m"
"#;

    fn fingerprint(dir: &Path, src: &str) -> Fingerprint {
        let desc: SceneDesc = toml::from_str(src).unwrap();
        Fingerprint::of(&desc, dir).unwrap()
    }

    fn write(dir: &Path, name: &str, bytes: &[u8]) {
        std::fs::write(dir.join(name), bytes).unwrap();
    }

    /// Paths become hashes; a file named twice is the same hash; an edit to any byte of any
    /// file, and a changed value, change the fingerprint; moved files and names do not.
    #[test]
    fn files_enter_by_content_not_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for f in ["sky.bin", "d.bin", "m.bin"] {
            write(d, f, f.as_bytes());
        }
        let a = fingerprint(d, SCENE);
        assert!(!a.canonical().contains(".bin"), "{}", a.canonical());
        assert_eq!(
            a.canonical()
                .matches(&format!("xxh3:{:032x}", hash_file(&d.join("d.bin")).unwrap()))
                .count(),
            2
        );
        assert_eq!(a, fingerprint(d, SCENE), "not a function of its inputs");

        // Renamed files, in another folder.
        let other = tempfile::tempdir().unwrap();
        let o = other.path();
        std::fs::create_dir(o.join("sub")).unwrap();
        for (from, to) in [("sky.bin", "sub/sky2.bin"), ("d.bin", "d2.bin"), ("m.bin", "m2.bin")] {
            std::fs::copy(d.join(from), o.join(to)).unwrap();
        }
        let renamed = SCENE
            .replace("sky.bin", "sub/sky2.bin")
            .replace("d.bin", "d2.bin")
            .replace("m.bin", "m2.bin");
        assert_eq!(fingerprint(o, &renamed).hash(), a.hash());

        for f in ["sky.bin", "d.bin", "m.bin"] {
            let mut bytes = std::fs::read(d.join(f)).unwrap();
            bytes[0] ^= 1;
            write(d, f, &bytes);
            assert_ne!(fingerprint(d, SCENE).hash(), a.hash(), "{f} edited");
            bytes[0] ^= 1;
            write(d, f, &bytes);
        }
        assert_eq!(fingerprint(d, SCENE).hash(), a.hash());
        assert_ne!(fingerprint(d, &SCENE.replace("[8, 8]", "[8, 9]")).hash(), a.hash());
    }

    /// A light's identity ignores its name and follows its map's content.
    #[test]
    fn a_light_is_its_emission_and_placement() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for f in ["sky.bin", "d.bin", "m.bin"] {
            write(d, f, f.as_bytes());
        }
        let a = fingerprint(d, SCENE);
        let renamed = fingerprint(d, &SCENE.replace("name = \"sky\"", "name = \"dome\""));
        assert_eq!(a.light(0), renamed.light(0));
        assert_ne!(
            a.hash(),
            renamed.hash(),
            "the name is a layer's: in the scene's identity"
        );
        write(d, "sky.bin", b"another sky");
        assert_ne!(fingerprint(d, SCENE).light(0), a.light(0));
        assert_eq!(a.light(1), None);
    }

    /// A named file that does not exist yet is `absent`, not an error.
    #[test]
    fn a_missing_file_is_absent() {
        let dir = tempfile::tempdir().unwrap();
        let f = fingerprint(dir.path(), SCENE);
        assert_eq!(f.canonical().matches("\"absent\"").count(), 4, "{}", f.canonical());
    }
}
