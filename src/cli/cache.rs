//! `translucent cache list [DIR]` and `translucent cache clean [DIR] [--older-than DAYS]`: the
//! cache folder's `.tcache` files, which are named by a hash and so say nothing of themselves
//! (73 MB for the default sphere, in the working folder unless `$TRANSLUCENT_CACHE_DIR` moves
//! them).
//!
//! `list` reads each file's header for its kind (a field cache: its `params` have `field`,
//! `density` or `colour`; a light cache: `cache`, `light`, ...) and what it was baked for (the
//! scene, object and light, format version 3), and says the folder's cap
//! (`TRANSLUCENT_CACHE_MAX`, [`translucent::prepare::cache_folder`]). `clean` removes `.tcache`
//! files and their lock files, each under its key's advisory lock, so a render that is loading
//! or baking that file finishes first; taking a lock also removes the stale temporaries of
//! killed bakes.

use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use anyhow::Context;
use clap::{Args, Subcommand};

use super::thousands;
use translucent::prepare::cache_folder::{
    cache_files, cap_from_env, evict_to, remove_cache_file, CacheFile, CAP_VARIABLE,
};
use translucent::prepare::default_dir;

/// Arguments of `translucent cache`.
#[derive(Debug, Args)]
pub struct CacheArgs {
    /// What to do with the cache folder.
    #[command(subcommand)]
    pub command: CacheCommand,
}

/// `cache` subcommands.
#[derive(Debug, Subcommand)]
pub enum CacheCommand {
    /// List the cache files: name, kind (field or light), size, last used, what it was baked
    /// for (scene, object, light).
    List {
        /// Cache folder (default: $TRANSLUCENT_CACHE_DIR, else ./translucent-cache).
        dir: Option<PathBuf>,
    },
    /// Remove cache files and their lock files (every one, or those older than --older-than).
    Clean {
        /// Cache folder (default: $TRANSLUCENT_CACHE_DIR, else ./translucent-cache).
        dir: Option<PathBuf>,
        /// Remove only files last used (written, or loaded by a render) more than DAYS days ago
        /// (fractions allowed).
        #[arg(long, value_name = "DAYS")]
        older_than: Option<f64>,
    },
}

/// Runs `translucent cache`.
pub fn run(args: CacheArgs) -> anyhow::Result<()> {
    match args.command {
        CacheCommand::List { dir } => list(&dir.unwrap_or_else(default_dir)),
        CacheCommand::Clean { dir, older_than } => {
            let max_age = older_than
                .map(|d| {
                    anyhow::ensure!(
                        (0.0..=1e6).contains(&d),
                        "--older-than must be a number of days in [0, 1000000], got {d}"
                    );
                    Ok(Duration::from_secs_f64(d * 86_400.0))
                })
                .transpose()?;
            clean(&dir.unwrap_or_else(default_dir), max_age)
        }
    }
}

/// `1.5 MB`: decimal units, as `ls -h --si` and file managers show them.
fn size(bytes: u64) -> String {
    const UNITS: [&str; 4] = ["kB", "MB", "GB", "TB"];
    if bytes < 1000 {
        return format!("{bytes} B");
    }
    let mut v = bytes as f64 / 1000.0;
    let mut unit = 0;
    while v >= 1000.0 && unit + 1 < UNITS.len() {
        v /= 1000.0;
        unit += 1;
    }
    format!("{v:.1} {}", UNITS[unit])
}

/// `2026-12-16 16:40 UTC` (the civil date of the Unix day count, Hinnant's algorithm: no date
/// crate for one line).
fn utc(t: SystemTime) -> String {
    let secs = t
        .duration_since(SystemTime::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rest) = (secs / 86_400, secs % 86_400);
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02} UTC",
        rest / 3600,
        rest % 3600 / 60
    )
}

/// The `.tcache` files of `dir`, by name; `None` when the folder does not exist.
fn entries(dir: &Path) -> anyhow::Result<Option<Vec<CacheFile>>> {
    cache_files(dir).with_context(|| format!("cannot read the cache folder {}", dir.display()))
}

/// `scene s.toml, objects[0] (wax), light key`, or `-` when unknown.
fn baked_for(f: &CacheFile) -> String {
    let p = &f.baked_for;
    let parts: Vec<String> = [("scene", &p.scene), ("", &p.object), ("light", &p.light)]
        .iter()
        .filter(|(_, v)| !v.is_empty())
        .map(|(k, v)| {
            if k.is_empty() {
                v.to_string()
            } else {
                format!("{k} {v}")
            }
        })
        .collect();
    if parts.is_empty() {
        "-".into()
    } else {
        parts.join(", ")
    }
}

/// Evicts least-recently-used caches of `dir` past `TRANSLUCENT_CACHE_MAX`, if set (see
/// [`translucent::prepare::cache_folder`]), and says what it did unless `quiet`; after a
/// render or bake has written its caches.
pub fn enforce_cap(dir: &Path, quiet: bool) -> anyhow::Result<()> {
    let Some(cap) = cap_from_env()? else {
        return Ok(());
    };
    let e = evict_to(dir, cap)?;
    if !quiet && (!e.removed.is_empty() || e.in_use > 0) {
        let bytes: u64 = e.removed.iter().map(|f| f.bytes).sum();
        errln!(
            "cache: evicted {} least recently used file{} ({}) to keep {} within {CAP_VARIABLE} = {}{}",
            e.removed.len(),
            if e.removed.len() == 1 { "" } else { "s" },
            size(bytes),
            dir.display(),
            size(cap),
            if e.in_use > 0 {
                format!(
                    "; {} in use by another process kept, {} left",
                    e.in_use,
                    size(e.bytes_after)
                )
            } else {
                String::new()
            }
        );
    }
    Ok(())
}

fn list(dir: &Path) -> anyhow::Result<()> {
    let cap = cap_from_env()?;
    let Some(files) = entries(dir)? else {
        outln!("{}: no cache folder (nothing cached yet)", dir.display());
        return Ok(());
    };
    let total: u64 = files.iter().map(|f| f.bytes).sum();
    outln!(
        "{}: {} cache file{}, {} ({} bytes); {}",
        dir.display(),
        files.len(),
        if files.len() == 1 { "" } else { "s" },
        size(total),
        thousands(total),
        match cap {
            Some(c) => format!("{CAP_VARIABLE} = {}, least recently used evicted past it", size(c)),
            None => format!("no cap ({CAP_VARIABLE} unset)"),
        }
    );
    for f in &files {
        let name = f.path.file_name().unwrap_or_default().to_string_lossy();
        outln!(
            "{name}  {:<13}  {:>9}  used {}  baked for {}",
            f.kind,
            size(f.bytes),
            utc(f.used),
            baked_for(f)
        );
    }
    Ok(())
}

fn clean(dir: &Path, max_age: Option<Duration>) -> anyhow::Result<()> {
    let Some(files) = entries(dir)? else {
        outln!("{}: no cache folder (nothing to remove)", dir.display());
        return Ok(());
    };
    let now = SystemTime::now();
    let (mut removed, mut bytes, mut kept) = (0usize, 0u64, 0usize);
    for f in files {
        // A file modified in the future (clock skew) has age 0: kept by any --older-than.
        let age = now.duration_since(f.used).unwrap_or(Duration::ZERO);
        if max_age.is_some_and(|m| age <= m) {
            kept += 1;
            continue;
        }
        // False: removed meanwhile by another `clean`.
        if remove_cache_file(&f.path)? {
            removed += 1;
            bytes += f.bytes;
        }
    }
    outln!(
        "{}: removed {removed} cache file{} ({}) with their lock files, kept {kept}",
        dir.display(),
        if removed == 1 { "" } else { "s" },
        size(bytes)
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_are_civil_utc() {
        assert_eq!(utc(SystemTime::UNIX_EPOCH), "1970-01-01 00:00 UTC");
        // 2024-02-29 12:34:56 UTC, a leap day.
        assert_eq!(
            utc(SystemTime::UNIX_EPOCH + Duration::from_secs(1_709_210_096)),
            "2024-02-29 12:34 UTC"
        );
        // 2000-03-01 00:00 UTC, after the 400-year leap day.
        assert_eq!(
            utc(SystemTime::UNIX_EPOCH + Duration::from_secs(951_868_800)),
            "2000-03-01 00:00 UTC"
        );
    }

    #[test]
    fn sizes_are_decimal() {
        assert_eq!(size(999), "999 B");
        assert_eq!(size(1500), "1.5 kB");
        assert_eq!(size(73_400_000), "73.4 MB");
        assert_eq!(size(2_000_000_000_000_000), "2000.0 TB");
    }
}
