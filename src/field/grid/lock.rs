//! Concurrent and interrupted bakes in one cache folder: an advisory lock per cache file
//! (per key, since a cache file is named by its key's hash) and the removal of temporaries
//! that killed bakes left behind.
//!
//! [`lock_key`] takes an exclusive advisory lock on `.{name}.lock` beside the cache file
//! `name` (the operating system's `flock`/`LockFileEx` through the maintained `fs4` crate;
//! `std::fs::File::lock` would need Rust 1.89, above this crate's 1.85), so a killed process
//! releases it; it waits while another process holds it. The prepare stage
//! holds it from looking for the file to writing it, so a second render of the same new
//! scene waits and then loads the first one's file instead of baking it again.
//!
//! [`write_grid`](super::file::write_grid) writes `.{name}.tmp.{pid}` and renames it; a bake
//! killed before the rename leaves that file forever (138 MB of a 303 MB cache observed).
//! Every writer holds the key's lock while it writes, so a temporary whose key's lock can be
//! taken has no writer: [`lock_key`] removes the temporaries of its own key (it holds the
//! lock) and those of any other key whose lock is free.
//!
//! Lock files are removed with their caches ([`remove_locked`]: `cache clean`, eviction). A
//! process that opened the lock file before it was unlinked would then hold a lock on a file no
//! one else can open, so [`lock_key`] checks, once it holds the lock, that the path still names
//! the file it locked (same device and inode) and otherwise opens the new one and locks again.
//! Where that cannot be checked (not Unix) lock files stay, as they did before.

use std::fs::{File, OpenOptions};
use std::io::ErrorKind;
use std::path::{Path, PathBuf};

use fs4::fs_std::FileExt;

use super::error::{CacheResult, IoContext};

/// An exclusive advisory lock on one cache file's key, released when dropped.
#[derive(Debug)]
pub struct KeyLock {
    /// `None` in a folder where no lock file can be created (read-only caches): nothing can
    /// be baked there either, so there is nothing to serialise.
    _file: Option<File>,
    /// The lock file.
    pub path: PathBuf,
    /// Stale temporaries removed when the lock was taken.
    pub removed: Vec<PathBuf>,
}

fn lock_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!(".{name}.lock"))
}

/// The lock file of cache file `path` (`.{name}.lock` beside it), for a caller that removes
/// a cache it no longer needs (`translucent bake --format vdb`).
pub fn lock_file_of(path: &Path) -> PathBuf {
    let dir = path.parent().unwrap_or(Path::new(""));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    lock_path(dir, &name)
}

fn open_lock(path: &Path) -> std::io::Result<File> {
    OpenOptions::new().create(true).truncate(false).write(true).open(path)
}

/// The cache file name a temporary `.{name}.tmp.{pid}` belongs to.
fn temporary_of(file_name: &str) -> Option<&str> {
    let rest = file_name.strip_prefix('.')?;
    let (name, pid) = rest.rsplit_once(".tmp.")?;
    (!name.is_empty() && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit())).then_some(name)
}

/// Takes the advisory lock of cache file `path` (creating its folder), waiting while another
/// process or thread holds it, then removes stale temporaries in the folder (see the module
/// docs).
pub fn lock_key(path: &Path) -> CacheResult<KeyLock> {
    let (dir, name) = super::file::folder_and_name(path)?;
    let lp = lock_path(dir, &name);
    let file = match open_lock(&lp) {
        Ok(f) => f,
        // A read-only cache folder (shipped caches) is still readable without a lock.
        Err(e) if matches!(e.kind(), ErrorKind::PermissionDenied | ErrorKind::ReadOnlyFilesystem) => {
            return Ok(KeyLock {
                _file: None,
                path: lp,
                removed: Vec::new(),
            })
        }
        Err(e) => return Err(e).at(|| format!("cannot open the cache lock {}", lp.display())),
    };
    file.lock_exclusive().at(|| format!("cannot lock {}", lp.display()))?;
    if !still_named(&file, &lp) {
        // Removed with its cache while this process waited: lock the file the name has now.
        drop(file);
        return lock_key(path);
    }
    let removed = remove_stale_temporaries(dir, &name);
    Ok(KeyLock {
        _file: Some(file),
        path: lp,
        removed,
    })
}

/// The lock of cache file `path` if no one holds it now (`None` when another process or
/// thread does: the file is in use, being loaded or baked), without waiting.
pub fn try_lock_key(path: &Path) -> CacheResult<Option<KeyLock>> {
    let (dir, name) = super::file::folder_and_name(path)?;
    let lp = lock_path(dir, &name);
    let file = open_lock(&lp).at(|| format!("cannot open the cache lock {}", lp.display()))?;
    if !file.try_lock_exclusive().unwrap_or(false) || !still_named(&file, &lp) {
        return Ok(None);
    }
    Ok(Some(KeyLock {
        _file: Some(file),
        path: lp,
        removed: Vec::new(),
    }))
}

/// Removes cache file `path` and then its lock file, under `lock` (its key's, held): the file
/// first, so a process that takes the lock next finds no cache and bakes it. Returns whether
/// the cache file was there. The lock file stays where it cannot be checked (see the module
/// doc).
pub fn remove_locked(path: &Path, lock: KeyLock) -> std::io::Result<bool> {
    let existed = match std::fs::remove_file(path) {
        Ok(()) => true,
        Err(e) if e.kind() == ErrorKind::NotFound => false,
        Err(e) => return Err(e),
    };
    if cfg!(unix) && lock._file.is_some() {
        let _ = std::fs::remove_file(&lock.path);
    }
    drop(lock);
    Ok(existed)
}

/// Whether `lp` still names the open lock file `file` (not removed or replaced since it was
/// opened). Always true where device and inode are not available.
fn still_named(file: &File, lp: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (file.metadata(), std::fs::metadata(lp)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (file, lp);
        true
    }
}

/// Removes the temporaries in `dir` that no writer holds: those of `held` (whose lock the
/// caller holds) and those of every other key whose lock is free now. Returns what it removed;
/// failures to remove are ignored (another process may have removed the file first).
fn remove_stale_temporaries(dir: &Path, held: &str) -> Vec<PathBuf> {
    let mut removed = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return removed;
    };
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(name) = file_name.to_str().and_then(temporary_of) else {
            continue;
        };
        let stale =
            name == held || open_lock(&lock_path(dir, name)).is_ok_and(|f| f.try_lock_exclusive().unwrap_or(false));
        if stale && std::fs::remove_file(entry.path()).is_ok() {
            removed.push(entry.path());
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    use std::time::Duration;

    #[test]
    fn temporary_names_are_recognised() {
        assert_eq!(temporary_of(".abc.tcache.tmp.123"), Some("abc.tcache"));
        assert_eq!(temporary_of("abc.tcache"), None);
        assert_eq!(temporary_of(".abc.tcache.lock"), None);
        assert_eq!(temporary_of(".abc.tcache.tmp.12x"), None);
    }

    /// Issue 12, item 7: a killed bake's temporary (its writer gone, so its key's lock free)
    /// is removed when any key of the folder is locked; the key's own temporary too.
    #[test]
    fn stale_temporaries_are_removed_when_a_key_is_locked() {
        let dir = tempfile::tempdir().unwrap();
        let own = dir.path().join(".a.tcache.tmp.4000000");
        let other = dir.path().join(".b.tcache.tmp.4000001");
        let unrelated = dir.path().join("b.tcache");
        for p in [&own, &other, &unrelated] {
            std::fs::write(p, b"partial").unwrap();
        }
        let lock = lock_key(&dir.path().join("a.tcache")).unwrap();
        assert!(!own.exists() && !other.exists() && unrelated.exists());
        assert_eq!(lock.removed.len(), 2);
    }

    /// A temporary whose key is locked by a writer is left alone.
    #[test]
    fn a_locked_writers_temporary_is_kept() {
        let dir = tempfile::tempdir().unwrap();
        let _writer = lock_key(&dir.path().join("b.tcache")).unwrap();
        let live = dir.path().join(".b.tcache.tmp.4000001");
        std::fs::write(&live, b"being written").unwrap();
        let _other = lock_key(&dir.path().join("a.tcache")).unwrap();
        assert!(live.exists());
    }

    /// A cache removed with its lock file while a second process waits for the lock: the
    /// waiter ends up holding the lock of the file the name has now, so a third taker waits for
    /// it (one holder per key, never two).
    #[test]
    fn removing_a_lock_file_under_its_lock_keeps_one_holder_per_key() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("k.tcache");
        std::fs::write(&path, b"cache").unwrap();
        let first = lock_key(&path).unwrap();
        let p = path.clone();
        let waiter = std::thread::spawn(move || lock_key(&p).unwrap());
        std::thread::sleep(Duration::from_millis(100));
        assert!(remove_locked(&path, first).unwrap());
        assert!(!path.exists());
        let second = waiter.join().unwrap();
        // The second holds the live lock: no one else can take it.
        assert!(try_lock_key(&path).unwrap().is_none());
        drop(second);
        assert!(try_lock_key(&path).unwrap().is_some());
    }

    /// The second taker of a key's lock waits until the first releases it.
    #[test]
    fn the_second_locker_waits_for_the_first() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("k.tcache");
        let first = lock_key(&path).unwrap();
        let released = Arc::new(AtomicBool::new(false));
        let r = released.clone();
        let p = path.clone();
        let waiter = std::thread::spawn(move || {
            let _second = lock_key(&p).unwrap();
            r.load(Ordering::SeqCst)
        });
        std::thread::sleep(Duration::from_millis(200));
        released.store(true, Ordering::SeqCst);
        drop(first);
        assert!(
            waiter.join().unwrap(),
            "the second lock was taken while the first was held"
        );
    }
}
