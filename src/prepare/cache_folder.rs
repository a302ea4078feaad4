//! The cache folder as a whole: its `.tcache` files with what their headers say (kind and
//! provenance), their last use, their removal with their lock files, and the size cap with
//! least-recently-used eviction (issue 31).
//!
//! - **Last use** is the file's modification time: a bake writes it, and a render that loads a
//!   cache sets it to now ([`touch`]), as ccache does (access times are unreliable under
//!   `noatime` and `relatime` mounts). `cache clean --older-than` reads the same time.
//! - **The cap** is `TRANSLUCENT_CACHE_MAX` ([`CAP_VARIABLE`]), a size as ccache's
//!   `max_size` takes it ([`parse_size`]: `500M`, `5G`, `2Gi`; a bare number is gigabytes; `0`
//!   is no cap). After a render or a bake has written its caches, [`evict_to`] removes files
//!   until the folder is within the cap: first the light caches of superseded poses (a light
//!   cache set whose provenance names the same scene, object and light as a set used more
//!   recently: the light or the object has moved since), oldest first, then every file in
//!   order of last use, oldest first.
//! - **In use** means its key's lock is held ([`crate::field::grid::lock`]): a render holds it
//!   while it loads or bakes that file. Such a file is never evicted (the lock is tried, not
//!   waited for); a render that has loaded a file holds it in memory and needs it no more.
//!   The folder may then stay above the cap, which the report says.
//! - **Removal** takes the key's lock and removes the file, then its lock file
//!   ([`remove_locked`]), so `cache clean` leaves no `.lock` files behind.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use crate::field::grid::error::{CacheResult, IoContext};
use crate::field::grid::file::{read_header, Provenance};
use crate::field::grid::lock::{lock_key, remove_locked, try_lock_key};
use crate::prepare::field_cache::EXTENSION;
use crate::scene::Scene;

/// The environment variable of the cache folder's size cap.
pub const CAP_VARIABLE: &str = "TRANSLUCENT_CACHE_MAX";

/// One `.tcache` file of a cache folder.
#[derive(Clone, Debug, PartialEq)]
pub struct CacheFile {
    /// Its path.
    pub path: PathBuf,
    /// Its length.
    pub bytes: u64,
    /// Its last use (modification time).
    pub used: SystemTime,
    /// What it holds, from its header: `field density`, `field colour`, `light`, `sh`, ...,
    /// or `unreadable: WHY`.
    pub kind: String,
    /// What it was baked for (empty when unknown or unreadable).
    pub baked_for: Provenance,
}

impl CacheFile {
    /// Whether it is a light cache (any kind but a field's).
    pub fn is_light(&self) -> bool {
        !self.kind.starts_with("field") && !self.kind.starts_with("unreadable") && self.kind != "unknown"
    }

    /// The set it belongs to: the hash its name starts with (the parts of an SH or exact light
    /// cache, `HASH-sh1.tcache` and `HASH-dir.tcache`, belong to `HASH`'s).
    fn set(&self) -> String {
        let stem = self
            .path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        stem.split('-').next().unwrap_or_default().to_string()
    }
}

/// The provenance of a cache of object `object` of `scene` (and of light `light`, for a light
/// cache): the scene file, `objects[I] (MATERIAL)` and the light's name.
pub fn provenance(scene: &Scene, object: usize, light: Option<usize>) -> Provenance {
    let material = scene
        .objects()
        .get(object)
        .and_then(|o| scene.material_names.get(o.material()))
        .map_or("?", String::as_str);
    Provenance {
        scene: scene.file.clone(),
        object: format!("{} ({material})", scene.object_name(object)),
        light: light.map(|l| scene.light_name(l)).unwrap_or_default(),
    }
}

/// Marks cache file `path` used now (its modification time); failures are ignored (a
/// read-only shipped cache is used all the same).
pub fn touch(path: &Path) {
    if let Ok(f) = std::fs::OpenOptions::new().append(true).open(path) {
        let _ = f.set_modified(SystemTime::now());
    }
}

/// The `.tcache` files of `dir` by name (temporaries and lock files, which start with a dot,
/// left out); `None` when the folder does not exist.
pub fn cache_files(dir: &Path) -> std::io::Result<Option<Vec<CacheFile>>> {
    if !dir.exists() {
        return Ok(None);
    }
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir)? {
        let e = e?;
        let path = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') || path.extension().is_none_or(|x| x != EXTENSION) {
            continue;
        }
        let meta = e.metadata()?;
        if !meta.is_file() {
            continue;
        }
        let (kind, baked_for) = describe(&path);
        out.push(CacheFile {
            path,
            bytes: meta.len(),
            used: meta.modified().unwrap_or(SystemTime::UNIX_EPOCH),
            kind,
            baked_for,
        });
    }
    out.sort_by(|a, b| a.path.cmp(&b.path));
    Ok(Some(out))
}

/// What a cache file holds and was baked for, from its header.
fn describe(path: &Path) -> (String, Provenance) {
    let read = || -> CacheResult<(String, Provenance)> {
        let mut file = std::fs::File::open(path).at(|| format!("cannot open {}", path.display()))?;
        let len = file.metadata().map(|m| m.len()).unwrap_or(0);
        let (header, _, _) = read_header(path, &mut file, len)?;
        // Parameter values are written with `{:?}`: strings are quoted.
        let value = |k: &str| header.params.get(k).map(|v| v.trim_matches('"').to_string());
        let kind = match (value("field"), value("cache")) {
            (Some(role), _) => format!("field {role}"),
            (None, Some(c)) => c,
            (None, None) => "unknown".to_string(),
        };
        Ok((kind, header.baked_for))
    };
    read().unwrap_or_else(|e| {
        (
            format!("unreadable: {}", crate::error::chain(&e)),
            Provenance::default(),
        )
    })
}

/// A size that cannot be read (the message names the text and what a size is).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct BadSize(pub String);

/// A size as ccache's `max_size` takes it: a number with an optional suffix, `k`, `M`, `G`,
/// `T` (powers of 1000) or `Ki`, `Mi`, `Gi`, `Ti` (powers of 1024), each optionally followed
/// by `B`; a bare number is gigabytes (ccache's default unit). `0` is no cap.
pub fn parse_size(text: &str) -> Result<u64, BadSize> {
    parse_bytes(text).map_err(BadSize)
}

fn parse_bytes(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let t = t.strip_suffix('B').unwrap_or(t);
    let split = t.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(t.len());
    let (number, suffix) = t.split_at(split);
    let unit: f64 = match suffix.trim() {
        "" | "G" => 1e9,
        "k" | "K" => 1e3,
        "M" => 1e6,
        "T" => 1e12,
        "Ki" => 1024.0,
        "Mi" => 1024.0 * 1024.0,
        "Gi" => 1024.0 * 1024.0 * 1024.0,
        "Ti" => 1024.0f64.powi(4),
        other => {
            return Err(format!(
                "{text:?}: unknown size suffix {other:?} (k, M, G, T, Ki, Mi, Gi, Ti)"
            ))
        }
    };
    let n: f64 = number
        .parse()
        .map_err(|_| format!("{text:?}: not a size (a number with an optional suffix, such as 500M or 5G)"))?;
    let bytes = n * unit;
    if !bytes.is_finite() || bytes >= u64::MAX as f64 {
        return Err(format!("{text:?}: too large"));
    }
    Ok(bytes.round() as u64)
}

/// The cap `TRANSLUCENT_CACHE_MAX` sets (`None`: unset, empty or `0`, no cap); an error
/// naming the variable when its value is not a size.
pub fn cap_from_env() -> Result<Option<u64>, BadSize> {
    match std::env::var(CAP_VARIABLE) {
        Ok(v) if v.trim().is_empty() => Ok(None),
        Ok(v) => parse_bytes(&v)
            .map(|b| (b > 0).then_some(b))
            .map_err(|e| BadSize(format!("{CAP_VARIABLE}={e}"))),
        Err(_) => Ok(None),
    }
}

/// What [`evict_to`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Eviction {
    /// The files removed, in the order they were.
    pub removed: Vec<CacheFile>,
    /// Files that would have been removed but were in use (their lock held).
    pub in_use: usize,
    /// The folder's cache bytes afterwards.
    pub bytes_after: u64,
}

/// Removes cache files of `dir` until their bytes are at most `cap` (see the module doc for
/// the order), never one whose key's lock another holder has.
pub fn evict_to(dir: &Path, cap: u64) -> CacheResult<Eviction> {
    let Some(files) = cache_files(dir).at(|| format!("cannot read the cache folder {}", dir.display()))? else {
        return Ok(Eviction::default());
    };
    let mut total: u64 = files.iter().map(|f| f.bytes).sum();
    let mut out = Eviction::default();
    for f in eviction_order(files) {
        if total <= cap {
            break;
        }
        let Some(lock) = try_lock_key(&f.path)? else {
            out.in_use += 1;
            continue;
        };
        let removed = remove_locked(&f.path, lock).at(|| format!("cannot remove {}", f.path.display()))?;
        total = total.saturating_sub(f.bytes);
        if removed {
            out.removed.push(f);
        }
    }
    out.bytes_after = total;
    Ok(out)
}

/// `files` in the order eviction takes them: superseded light-cache sets first, then all by
/// last use; oldest first in each, ties by name.
fn eviction_order(files: Vec<CacheFile>) -> Vec<CacheFile> {
    use std::collections::BTreeMap;
    // The newest set of each (scene, object, light) a light cache was baked for.
    let mut newest: BTreeMap<(String, String, String), (SystemTime, String)> = BTreeMap::new();
    let mut set_used: BTreeMap<String, SystemTime> = BTreeMap::new();
    for f in files.iter().filter(|f| f.is_light()) {
        let u = set_used.entry(f.set()).or_insert(f.used);
        *u = (*u).max(f.used);
    }
    for f in files.iter().filter(|f| f.is_light() && !f.baked_for.light.is_empty()) {
        let p = &f.baked_for;
        let id = (p.scene.clone(), p.object.clone(), p.light.clone());
        let used = set_used[&f.set()];
        let e = newest.entry(id).or_insert((used, f.set()));
        if (used, f.set()) > *e {
            *e = (used, f.set());
        }
    }
    let superseded = |f: &CacheFile| {
        let p = &f.baked_for;
        f.is_light()
            && !p.light.is_empty()
            && newest
                .get(&(p.scene.clone(), p.object.clone(), p.light.clone()))
                .is_some_and(|(_, set)| *set != f.set())
    };
    let mut files: Vec<(bool, CacheFile)> = files.into_iter().map(|f| (!superseded(&f), f)).collect();
    files.sort_by(|(a_current, a), (b_current, b)| {
        a_current
            .cmp(b_current)
            .then(a.used.cmp(&b.used))
            .then(a.path.cmp(&b.path))
    });
    files.into_iter().map(|(_, f)| f).collect()
}

/// Removes cache file `path` and its lock file under the key's lock, waiting while a render
/// loads or bakes it (`cache clean`); whether it was there.
pub fn remove_cache_file(path: &Path) -> CacheResult<bool> {
    let lock = lock_key(path)?;
    remove_locked(path, lock).at(|| format!("cannot remove {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::grid::bake::bake;
    use crate::field::grid::file::write_grid_for;
    use crate::field::grid::CacheKey;
    use crate::geometry::Aabb;
    use glam::Vec3;
    use std::time::Duration;

    #[test]
    fn sizes_parse_as_ccache_does() {
        assert_eq!(parse_size("500M"), Ok(500_000_000));
        assert_eq!(parse_size("5G"), Ok(5_000_000_000));
        assert_eq!(parse_size("5"), Ok(5_000_000_000));
        assert_eq!(parse_size("2.5GB"), Ok(2_500_000_000));
        assert_eq!(parse_size("1Ki"), Ok(1024));
        assert_eq!(parse_size("10k"), Ok(10_000));
        assert_eq!(parse_size("0"), Ok(0));
        assert!(parse_size("5X").unwrap_err().0.contains("suffix"));
        assert!(parse_size("lots").is_err());
    }

    /// A small light cache file `name` in `dir`, baked for light `light` of `objects[0]` of
    /// `s.toml`, last used `age` seconds ago.
    fn cache(dir: &Path, name: &str, light: &str, age: u64) -> PathBuf {
        let path = dir.join(name);
        let bounds = Aabb::new(Vec3::ZERO, Vec3::ONE);
        let (g, _) = bake::<[f32; 4]>(
            &bounds,
            0.25,
            glam::Vec4::ZERO,
            |_| glam::Vec4::splat(0.5),
            |_| true,
            None,
        )
        .unwrap();
        let mut key = CacheKey::default();
        key.set("cache", "light");
        let baked_for = Provenance {
            scene: "s.toml".into(),
            object: "objects[0] (wax)".into(),
            light: light.into(),
        };
        write_grid_for(&path, &g, &key, &baked_for).unwrap();
        let f = std::fs::OpenOptions::new().append(true).open(&path).unwrap();
        f.set_modified(SystemTime::now() - Duration::from_secs(age)).unwrap();
        path
    }

    /// Filling past the cap evicts the least recently used first, never a file whose lock is
    /// held (a concurrent render loading it), and removes the evicted files' lock files.
    #[test]
    fn filling_past_the_cap_evicts_the_least_recently_used_never_a_locked_file() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        // Four files for four different lights (none superseded), oldest first: a, b, c, d.
        let paths: Vec<PathBuf> = ["a", "b", "c", "d"]
            .iter()
            .enumerate()
            .map(|(i, n)| cache(d, &format!("{n}.tcache"), n, 400 - 100 * i as u64))
            .collect();
        let size = std::fs::metadata(&paths[0]).unwrap().len();
        // `a` is in use.
        let held = lock_key(&paths[0]).unwrap();
        let e = evict_to(d, 2 * size).unwrap();
        let removed: Vec<&Path> = e.removed.iter().map(|f| f.path.as_path()).collect();
        assert_eq!(removed, [paths[1].as_path(), paths[2].as_path()]);
        assert_eq!(e.in_use, 1);
        assert!(paths[0].exists() && paths[3].exists());
        assert_eq!(e.bytes_after, 2 * size);
        // The evicted files' lock files went with them.
        let left: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".lock"))
            .collect();
        assert_eq!(left, [".a.tcache.lock"]);
        drop(held);
        // Once free, `a`, now the least recently used, goes first.
        let e = evict_to(d, size).unwrap();
        assert_eq!(e.removed.len(), 1);
        assert_eq!(e.removed[0].path, paths[0]);
    }

    /// The light caches of a light's superseded poses go before any older file; the pose used
    /// last stays.
    #[test]
    fn superseded_poses_of_a_light_are_evicted_first() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let unnamed = cache(d, "f.tcache", "", 1000);
        let pose1 = cache(d, "p1.tcache", "key", 300);
        let pose2 = cache(d, "p2-sh0.tcache", "key", 200);
        let pose2b = cache(d, "p2-sh1.tcache", "key", 200);
        let pose3 = cache(d, "p3.tcache", "key", 100);
        let size = std::fs::metadata(&pose1).unwrap().len();
        let e = evict_to(d, 4 * size).unwrap();
        assert_eq!(e.removed.len(), 1);
        assert_eq!(e.removed[0].path, pose1);
        let e = evict_to(d, 2 * size).unwrap();
        let removed: Vec<&Path> = e.removed.iter().map(|f| f.path.as_path()).collect();
        assert_eq!(removed, [pose2.as_path(), pose2b.as_path()]);
        assert!(unnamed.exists() && pose3.exists());
    }

    #[test]
    fn clean_removes_the_lock_file_with_the_cache() {
        let dir = tempfile::tempdir().unwrap();
        let p = cache(dir.path(), "x.tcache", "key", 0);
        drop(lock_key(&p).unwrap());
        assert!(dir.path().join(".x.tcache.lock").exists());
        assert!(remove_cache_file(&p).unwrap());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
