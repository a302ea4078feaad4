//! Atomic file writes, and the one rule for what a file translucent writes may replace.
//!
//! **Atomic.** A file is written under a temporary name in its own folder and renamed into
//! place, so a reader (a farm's merge, a compositor) sees the old file or the whole new one,
//! never part of one. Images (EXR, PNG, heatmaps, merged images) and OpenVDB exports go through
//! [`write_atomically`]; cache files, which stream their payload, through
//! [`create_temporary`] and [`replace_with`] with the temporary name of their own module.
//!
//! **What may be replaced.** An output path must name a regular file or nothing: a folder, a
//! device, a FIFO or a socket is refused ([`check_replaceable`]), so `compare --heatmap
//! /dev/sda` can never put a PNG in place of a device node. A **symbolic link is refused**, not
//! followed: renaming onto a link replaces the link, not its target, and following it would
//! let a link decide where a file lands; name the target instead. (Links among the folders
//! above the file are followed as usual.) The check runs before the work where a command
//! knows its outputs (`render` checks before rendering) and again just before the rename.
//!
//! **Leftovers.** A killed writer leaves its temporary (`.NAME.tmp-PID` for images). The
//! writer holds an advisory lock on the temporary while it writes, so a temporary whose lock
//! can be taken has no writer: before writing `NAME`, [`write_atomically`] removes the stale
//! temporaries of `NAME` in its folder (the caches' temporaries are cleaned the same way, by
//! their keys' locks: [`crate::field::grid::lock`]).

use std::fs::{File, OpenOptions};
use std::io::{Error, ErrorKind, Write};
use std::path::{Path, PathBuf};

use fs4::fs_std::FileExt;

/// The temporary name beside `path` that [`write_atomically`] writes first.
pub fn temporary_path(path: &Path) -> PathBuf {
    path.with_file_name(format!(".{}.tmp-{}", file_name(path), std::process::id()))
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Checks that `path` names a regular file or nothing, the only things an output may replace
/// (module docs: a symbolic link is refused, not followed). The error says what is there.
pub fn check_replaceable(path: &Path) -> std::io::Result<()> {
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e),
    };
    let t = meta.file_type();
    if t.is_file() {
        return Ok(());
    }
    let what = if t.is_symlink() {
        "a symbolic link (translucent does not write through links: name its target)"
    } else if t.is_dir() {
        "a folder"
    } else {
        "not a regular file (a device, FIFO or socket)"
    };
    Err(Error::new(
        ErrorKind::AlreadyExists,
        format!(
            "{} is {what}; an output may replace only a regular file",
            path.display()
        ),
    ))
}

/// Checks, before any work, that `path` can be written: it may be replaced
/// ([`check_replaceable`]) and its folder takes a new file (a temporary is created there and
/// removed), so an unwritable or read-only folder is found before a render, not after it.
pub fn check_writable(path: &Path) -> std::io::Result<()> {
    check_replaceable(path)?;
    let probe = path.with_file_name(format!(".{}.probe-{}", file_name(path), std::process::id()));
    create_temporary(&probe).map_err(|e| {
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        Error::new(e.kind(), format!("cannot write in the folder {}: {e}", dir.display()))
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Creates temporary file `tmp` for writing, locked (advisory, exclusive) until it is closed:
/// whatever is at that name first is removed (a stale temporary of a dead process with this
/// process's id, or a link planted there), and the file is created new, never opened through
/// a link.
pub fn create_temporary(tmp: &Path) -> std::io::Result<File> {
    match std::fs::remove_file(tmp) {
        Err(e) if e.kind() != ErrorKind::NotFound => return Err(e),
        _ => {}
    }
    let f = OpenOptions::new().write(true).create_new(true).open(tmp)?;
    // Locking can fail on file systems without locks; the write goes on unlocked (its
    // temporary may then be taken for stale by a concurrent writer of the same name).
    let _ = f.try_lock_exclusive();
    Ok(f)
}

/// Moves the written temporary `tmp` to `path` when `path` may be replaced
/// ([`check_replaceable`]); removes `tmp` on failure.
pub fn replace_with(tmp: &Path, path: &Path) -> std::io::Result<()> {
    let result = check_replaceable(path).and_then(|()| std::fs::rename(tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(tmp);
    }
    result
}

/// Removes the temporaries `.NAME.tmp-PID` of `path` in its folder that no writer holds
/// (their lock can be taken); returns what it removed. Failures are ignored: another process
/// may have removed the file first.
pub fn remove_stale_temporaries(path: &Path) -> Vec<PathBuf> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let prefix = format!(".{}.tmp-", file_name(path));
    let own = temporary_path(path);
    let mut removed = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return removed;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(|n| n.strip_prefix(&prefix)) else {
            continue;
        };
        let p = entry.path();
        if pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) || p.file_name() == own.file_name() {
            continue;
        }
        // Only regular files, opened without following a link.
        if !entry.file_type().is_ok_and(|t| t.is_file()) {
            continue;
        }
        let free = File::open(&p).is_ok_and(|f| f.try_lock_exclusive().unwrap_or(false));
        if free && std::fs::remove_file(&p).is_ok() {
            removed.push(p);
        }
    }
    removed
}

/// Writes `bytes` to `path` through a locked temporary file in the same folder and a rename
/// (atomic on POSIX file systems, NFS included, when both names are in one folder). `path`
/// must name a regular file or nothing ([`check_replaceable`]); stale temporaries of `path`
/// are removed first.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    check_replaceable(path)?;
    remove_stale_temporaries(path);
    let tmp = temporary_path(path);
    let written = create_temporary(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    match written {
        Ok(()) => replace_with(&tmp, path),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.exr");
        std::fs::write(&p, b"old").unwrap();
        write_atomically(&p, b"new").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        assert!(write_atomically(&dir.path().join("no/such/dir.exr"), b"x").is_err());
    }

    /// Only a regular file or nothing is replaced: a folder, a symbolic link (to a file or
    /// dangling) and a device are refused and left as they were.
    #[test]
    fn folders_links_and_devices_are_never_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let folder = dir.path().join("out.png");
        std::fs::create_dir(&folder).unwrap();
        let e = write_atomically(&folder, b"x").unwrap_err().to_string();
        assert!(e.contains("a folder"), "{e}");
        assert!(folder.is_dir());
        #[cfg(unix)]
        {
            let target = dir.path().join("target.exr");
            std::fs::write(&target, b"kept").unwrap();
            let link = dir.path().join("link.exr");
            std::os::unix::fs::symlink(&target, &link).unwrap();
            let e = write_atomically(&link, b"x").unwrap_err().to_string();
            assert!(e.contains("symbolic link"), "{e}");
            assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
            assert_eq!(std::fs::read(&target).unwrap(), b"kept");
            let e = check_replaceable(Path::new("/dev/null")).unwrap_err().to_string();
            assert!(e.contains("not a regular file"), "{e}");
        }
        // Nothing but the folder, the target and the link is left.
        assert!(std::fs::read_dir(dir.path())
            .unwrap()
            .flatten()
            .all(|e| !e.file_name().to_string_lossy().contains(".tmp-")));
    }

    /// A folder that takes no new file is found by the check before the work, and the
    /// check leaves nothing behind where it can write.
    #[test]
    fn an_unwritable_folder_is_found_before_writing() {
        let dir = tempfile::tempdir().unwrap();
        check_writable(&dir.path().join("a.exr")).unwrap();
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        #[cfg(target_os = "linux")]
        {
            let e = check_writable(Path::new("/proc/a.exr")).unwrap_err().to_string();
            assert!(e.contains("cannot write in the folder /proc"), "{e}");
        }
    }

    /// A killed writer's temporary (its lock free) is removed by the next write of the same
    /// name; one whose writer still holds its lock stays.
    #[test]
    fn stale_temporaries_are_removed_and_live_ones_kept() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.exr");
        let stale = dir.path().join(".a.exr.tmp-999999991");
        std::fs::write(&stale, b"partial").unwrap();
        let live = dir.path().join(".a.exr.tmp-999999992");
        let held = create_temporary(&live).unwrap();
        let other = dir.path().join(".b.exr.tmp-999999993");
        std::fs::write(&other, b"another name's").unwrap();
        write_atomically(&p, b"new").unwrap();
        assert!(!stale.exists(), "the killed writer's temporary is removed");
        assert!(live.exists(), "a temporary being written stays");
        assert!(
            other.exists(),
            "another file's temporaries are its own writer's to clean"
        );
        drop(held);
    }
}
