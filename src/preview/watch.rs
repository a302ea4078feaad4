//! The preview's reload decision: the files a scene reads, stamped and polled.
//!
//! [`input_files`] lists the scene file and every input it names: meshes, grid and VDB
//! fields, textures and painted maps, environment maps (the paths the fingerprint hashes,
//! [`crate::scene::Fingerprint`], less the `cache` files, which the renderer itself may write:
//! watching them would restart the preview after its own bake). [`Watch`] keeps each file's
//! [`Stamp`] (modification time and length, or absence) and [`Watch::poll`] says which changed.
//! [`Debounce`] turns those polls into reloads: an editor that writes a file in several steps
//! (truncate, then write; write a backup, then the file; save the scene, then the mesh) is
//! answered by one reload, once a poll finds nothing new, not by one per step (the first of
//! which would often read a half-written file).
//!
//! Polling, not the `notify` crate: a stat of a handful of files every 150 ms costs
//! microseconds, works the same on every file system (network mounts and containers, where
//! inotify events may not arrive) and sees editors' atomic saves (a new file renamed over the
//! old: a new inode and time) without following renames, with no new dependency.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use crate::scene::desc::SceneDesc;

/// How often the preview polls the stamps, in milliseconds.
pub const POLL_MS: u64 = 150;

/// What decides that a file changed: its modification time and length (`None`: it does not
/// exist or cannot be read).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stamp(Option<(SystemTime, u64)>);

impl Stamp {
    /// The stamp of `path` now.
    pub fn of(path: &Path) -> Stamp {
        Stamp(
            std::fs::metadata(path)
                .ok()
                .and_then(|m| Some((m.modified().ok()?, m.len()))),
        )
    }

    /// When the file was last modified, if it exists.
    pub fn modified(self) -> Option<SystemTime> {
        self.0.map(|(t, _)| t)
    }
}

/// The scene file `scene` and the input files its description `desc` names, resolved against
/// the scene's folder, each once, the scene file first.
pub fn input_files(scene: &Path, desc: &SceneDesc) -> Vec<PathBuf> {
    let base = scene.parent().unwrap_or(Path::new(""));
    let mut d = desc.clone();
    let mut names: Vec<String> = Vec::new();
    let mut keep = |key: &str, name: &mut String| {
        // A `cache` file is written by the renderer (see the module doc).
        if key != "cache" && !key.ends_with(".cache") {
            names.push(name.clone());
        }
    };
    for l in &mut d.lights {
        if let Some((k, f)) = l.file_mut() {
            keep(k, f);
        }
    }
    for m in d.materials.values_mut() {
        for (k, f) in m.files_mut() {
            keep(&k, f);
        }
    }
    for o in &mut d.objects {
        if let Some((k, f)) = o.file_mut() {
            keep(k, f);
        }
    }
    let mut files = vec![scene.to_path_buf()];
    for n in names {
        let p = base.join(n);
        if !files.contains(&p) {
            files.push(p);
        }
    }
    files
}

/// Files and their stamps as last seen.
#[derive(Clone, Debug, Default)]
pub struct Watch {
    files: Vec<(PathBuf, Stamp)>,
}

impl Watch {
    /// Watches `files`, stamped now.
    pub fn new(files: Vec<PathBuf>) -> Watch {
        let mut w = Watch::default();
        w.set_files(files);
        w
    }

    /// Watches `files` from now on: a file already watched keeps its stamp (a change since
    /// the last poll is still seen), a new one is stamped now, one no longer named is dropped.
    pub fn set_files(&mut self, files: Vec<PathBuf>) {
        let old = std::mem::take(&mut self.files);
        self.files = files
            .into_iter()
            .map(|p| {
                let stamp = old
                    .iter()
                    .find(|(q, _)| *q == p)
                    .map_or_else(|| Stamp::of(&p), |(_, s)| *s);
                (p, stamp)
            })
            .collect();
    }

    /// The files watched.
    pub fn files(&self) -> impl Iterator<Item = &Path> {
        self.files.iter().map(|(p, _)| p.as_path())
    }

    /// The files whose stamp changed since the last poll (or since they were first watched),
    /// with their new stamps, which become the ones the next poll compares with.
    pub fn poll(&mut self) -> Vec<(PathBuf, Stamp)> {
        let mut changed = Vec::new();
        for (p, s) in &mut self.files {
            let now = Stamp::of(p);
            if now != *s {
                *s = now;
                changed.push((p.clone(), now));
            }
        }
        changed
    }
}

/// How long the watched files must stay unchanged after a change before it reloads, in
/// milliseconds: one poll interval, so a save in several steps is one reload if each step
/// follows the last within a poll, and a reload waits one poll (150 ms) for the save's end.
pub const QUIET_MS: u64 = POLL_MS;

/// The changes seen since the last reload and when the latest came: polls in, reloads out
/// (see the module doc). Time is the caller's, so tests step it.
#[derive(Clone, Debug, Default)]
pub struct Debounce {
    pending: Vec<(PathBuf, Stamp)>,
    last_change: Option<Instant>,
}

impl Debounce {
    /// Takes the changes of a poll made at `now`; returns every change since the last reload
    /// (each file once, with its newest stamp) once a poll at least [`QUIET_MS`] after the
    /// latest change finds nothing new, else `None`.
    pub fn update(&mut self, changed: Vec<(PathBuf, Stamp)>, now: Instant) -> Option<Vec<(PathBuf, Stamp)>> {
        if !changed.is_empty() {
            for (p, s) in changed {
                match self.pending.iter_mut().find(|(q, _)| *q == p) {
                    Some(e) => e.1 = s,
                    None => self.pending.push((p, s)),
                }
            }
            self.last_change = Some(now);
            return None;
        }
        let last = self.last_change?;
        if now.saturating_duration_since(last) < Duration::from_millis(QUIET_MS) {
            return None;
        }
        self.last_change = None;
        Some(std::mem::take(&mut self.pending))
    }

    /// Whether changes wait for the files to settle.
    pub fn is_pending(&self) -> bool {
        self.last_change.is_some()
    }
}

/// The latest modification time among `changed`: when the save that a reload answers was made.
pub fn saved_at(changed: &[(PathBuf, Stamp)]) -> Option<SystemTime> {
    changed.iter().filter_map(|(_, s)| s.modified()).max()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each file once, relative to the scene's folder, without the `cache` files.
    #[test]
    fn the_inputs_are_the_scene_and_the_files_it_reads() {
        let src = r#"
[camera]
position = [0, 0, 5]
[[lights]]
type = "environment"
map = "sky.exr"
[[lights]]
type = "point"
position = [0, 3, 0]
intensity = [1, 1, 1]
cache = "light.bin"
[materials.m]
type = "translucent"
sigma_a = [1, 1, 1]
sigma_s = [1, 1, 1]
density = { type = "vdb", path = "cloud.vdb" }
colour = { type = "fbm_blend", a = [1, 0, 0], b = [0, 1, 0], cache = "c.bin" }
[[objects]]
type = "mesh"
path = "meshes/bunny.obj"
material = "m"
[[objects]]
type = "mesh"
path = "meshes/bunny.obj"
material = "m"
"#;
        let desc: SceneDesc = toml::from_str(src).unwrap();
        let files = input_files(Path::new("dir/scene.toml"), &desc);
        let names: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
        assert_eq!(
            names,
            ["dir/scene.toml", "dir/sky.exr", "dir/cloud.vdb", "dir/meshes/bunny.obj"]
        );
    }

    /// A save in three steps, each within a poll of the last, is one reload, made by the first
    /// poll a quiet interval after the last step, with every file it touched; a poll finding
    /// nothing before that reloads nothing, and nothing is reloaded twice.
    #[test]
    fn a_save_in_several_steps_is_one_reload() {
        let t0 = Instant::now();
        let at = |ms: u64| t0 + Duration::from_millis(ms);
        let (scene, mesh) = (PathBuf::from("a.toml"), PathBuf::from("b.obj"));
        let stamp = |len: u64| Stamp(Some((SystemTime::UNIX_EPOCH + Duration::from_secs(len), len)));
        let mut d = Debounce::default();
        assert_eq!(d.update(Vec::new(), at(0)), None);
        // Truncated, then written, then the mesh saved: three polls in a row see a change.
        assert_eq!(d.update(vec![(scene.clone(), stamp(0))], at(POLL_MS)), None);
        assert_eq!(d.update(vec![(scene.clone(), stamp(40))], at(2 * POLL_MS)), None);
        assert_eq!(d.update(vec![(mesh.clone(), stamp(9))], at(3 * POLL_MS)), None);
        assert!(d.is_pending());
        // A poll sooner than the quiet interval (a caller polling faster) waits on.
        assert_eq!(d.update(Vec::new(), at(3 * POLL_MS + QUIET_MS / 2)), None);
        let reload = d.update(Vec::new(), at(3 * POLL_MS + QUIET_MS)).expect("one reload");
        assert_eq!(reload, vec![(scene.clone(), stamp(40)), (mesh, stamp(9))]);
        assert_eq!(saved_at(&reload), stamp(40).modified());
        assert!(!d.is_pending());
        assert_eq!(d.update(Vec::new(), at(10 * POLL_MS)), None, "reloaded twice");
        // The next save is a reload of its own.
        assert_eq!(d.update(vec![(scene.clone(), stamp(41))], at(11 * POLL_MS)), None);
        assert_eq!(d.update(Vec::new(), at(12 * POLL_MS)), Some(vec![(scene, stamp(41))]));
    }

    /// A rewrite (new length or time), a removal and a creation are each seen once; an
    /// untouched file never; a file watched again keeps its stamp.
    #[test]
    fn a_changed_stamp_is_seen_once() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.toml"), dir.path().join("b.obj"));
        std::fs::write(&a, "x = 1\n").unwrap();
        let mut w = Watch::new(vec![a.clone(), b.clone()]);
        assert!(w.poll().is_empty());
        std::fs::write(&a, "x = 22\n").unwrap();
        let changed = w.poll();
        assert_eq!(changed.len(), 1);
        assert_eq!(changed[0].0, a);
        assert!(saved_at(&changed).is_some());
        assert!(w.poll().is_empty(), "seen twice");
        std::fs::write(&b, "v 0 0 0\n").unwrap();
        w.set_files(vec![a.clone(), b.clone()]);
        assert_eq!(w.poll().len(), 1, "a creation before set_files is still seen");
        std::fs::remove_file(&a).unwrap();
        assert_eq!(w.poll(), vec![(a.clone(), Stamp(None))]);
        w.set_files(vec![b.clone()]);
        assert_eq!(w.files().count(), 1);
        assert!(w.poll().is_empty());
    }
}
