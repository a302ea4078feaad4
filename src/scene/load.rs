//! Loading a scene: the file's description, edited by the command line, built once.
//!
//! [`SceneSource`] is stage one (TOML parsed into a [`SceneDesc`], every default filled in).
//! The binary's flags that stand for a scene key (`--spp` for `render.spp`, `--size` for
//! `camera.resolution`, the cache flags, ...) edit that description through
//! [`SceneSource::edit`], which records the flag; then [`SceneSource::build`] runs the one
//! build, which checks every value with the file's ranges, an override's as well as the
//! file's: an error at a key a flag set names the flag (`--spp: render.spp: must be in [1,
//! 1048576], got 4294967295`), any other names the file, line and key. Settings are checked
//! before any referenced file is read, so a bad flag costs no mesh or grid load.
//!
//! The build's result carries the scene's [`Fingerprint`] (taken from the edited description)
//! and, for an animation's frame K, the camera of frame K and the objects and lights where
//! their animations place them ([`super::object_animation::posed`]; the frame is not in the
//! description, so every frame has one fingerprint). [`load_scene`] and [`parse_scene`] do the three
//! steps for a scene without edits.

use std::path::{Path, PathBuf};

use super::build::build;
use super::desc::{MaterialDesc, SceneDesc};
use super::error::{at_path, from_toml, KeyPath, SceneError};
use super::fingerprint::Fingerprint;
use super::load_error::LoadError;
use super::Scene;

/// A parsed and built scene with its description (defaults filled in) and fingerprint.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    /// The description, every default filled in (and every edit of [`super::SceneSource`]).
    pub desc: SceneDesc,
    /// The render-ready scene.
    pub scene: Scene,
    /// The identity of the description and the files it references.
    pub fingerprint: Fingerprint,
}

/// Reads, parses and builds a scene file (see [`super::SceneSource`] for one edited first).
pub fn load_scene(path: &Path) -> Result<LoadedScene, LoadError> {
    Ok(super::SceneSource::read(path)?.build(None)?)
}

/// Parses and builds a scene from TOML source; `file` names it in errors, and relative paths
/// (meshes, grids) resolve against its folder ([`scene_dir`]).
pub fn parse_scene(file: &str, src: &str) -> Result<LoadedScene, SceneError> {
    super::SceneSource::parse(file, src)?.build(None)
}

/// The folder that relative paths in scene `file` resolve against.
pub fn scene_dir(file: &str) -> std::path::PathBuf {
    match Path::new(file).parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    }
}

/// A parsed scene file whose description may still be edited before the build.
#[derive(Clone, Debug)]
pub struct SceneSource {
    file: String,
    src: String,
    base: PathBuf,
    desc: SceneDesc,
    /// The keys flags have set, each with its flag, in the order they were set.
    edits: Vec<(String, String)>,
}

impl SceneSource {
    /// Reads and parses a scene file.
    pub fn read(path: &Path) -> Result<SceneSource, LoadError> {
        let src = std::fs::read_to_string(path).map_err(|source| LoadError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(SceneSource::parse(&path.display().to_string(), &src)?)
    }

    /// Parses TOML source; `file` names it in errors, and relative paths (meshes, grids)
    /// resolve against its folder ([`scene_dir`]).
    pub fn parse(file: &str, src: &str) -> Result<SceneSource, SceneError> {
        let desc: SceneDesc = toml::from_str(src).map_err(|e| from_toml(file, src, &e))?;
        Ok(SceneSource {
            file: file.to_string(),
            src: src.to_string(),
            base: scene_dir(file),
            desc,
            edits: Vec::new(),
        })
    }

    /// The description, every default filled in and every edit so far applied.
    pub fn desc(&self) -> &SceneDesc {
        &self.desc
    }

    /// Edits the description for `flag` (as the user wrote it, `--spp 64`), which sets the
    /// value at `key` (`render.spp`) and everything below it: the build's errors there name
    /// the flag.
    pub fn edit(&mut self, flag: &str, key: &str, f: impl FnOnce(&mut SceneDesc)) {
        f(&mut self.desc);
        self.edits.push((key.to_string(), flag.to_string()));
    }

    /// The edits so far, each `(key, flag)`, in the order they were made.
    pub fn edits(&self) -> &[(String, String)] {
        &self.edits
    }

    /// The flag that set `key` or a key above it, the latest first.
    fn flag_of(&self, key: &str) -> Option<&str> {
        self.edits
            .iter()
            .rev()
            .find(|(k, _)| key == k || key.strip_prefix(k.as_str()).is_some_and(|r| r.starts_with(['.', '['])))
            .map(|(_, f)| f.as_str())
    }

    fn error(&self, path: &KeyPath, message: String) -> SceneError {
        let key = path.to_string();
        match self.flag_of(&key) {
            Some(flag) => SceneError {
                file: flag.to_string(),
                line: 0,
                col: 0,
                key,
                message,
            },
            None => at_path(&self.file, &self.src, path, message),
        }
    }

    /// Checks and builds the scene, with the camera of `frame` when one is given (see the
    /// module doc), and takes its fingerprint.
    pub fn build(self, frame: Option<i64>) -> Result<LoadedScene, SceneError> {
        let mut desc = self.desc.clone();
        // Frame K of animated objects and lights: their keys at K, checked as written ones
        // (an error there says the frame); the fingerprint stays the description's.
        let posed = match frame {
            Some(k) if super::object_animation::any_animated(&desc) => {
                super::object_animation::check(&desc).map_err(|(path, msg)| self.error(&path, msg))?;
                Some((k, super::object_animation::posed(&desc, k)))
            }
            _ => None,
        };
        let mut scene = match &posed {
            None => build(&desc, &self.base).map_err(|(path, msg)| self.error(&path, msg))?,
            Some((k, d)) => build(d, &self.base).map_err(|(path, msg)| {
                let msg = if super::object_animation::moved_by_animation(&desc, &path.to_string()) {
                    format!("{msg} (at frame {k}, as the animation places it)")
                } else {
                    msg
                };
                self.error(&path, msg)
            })?,
        };
        if let Some(k) = frame {
            let whole = |message: String| SceneError {
                file: self.file.clone(),
                line: 0,
                col: 0,
                key: String::new(),
                message,
            };
            scene.camera =
                super::animation::camera_for_frame(&desc, Some(k), None).map_err(|e| whole(e.to_string()))?;
            if let Some(i) = scene.medium_at(scene.camera.origin()) {
                return Err(whole(format!(
                    "frame {k}: the camera is inside translucent object {}; keep the animation outside every medium",
                    scene.object_label(i)
                )));
            }
        }
        // The index depends on the preset, so it is filled in from the built material.
        for (m, built) in desc.materials.values_mut().zip(&scene.materials) {
            if let (MaterialDesc::Translucent(t), Some(b)) = (m, built.translucent()) {
                t.eta.get_or_insert(b.eta());
            }
        }
        let fingerprint = Fingerprint::of(&desc, &self.base).map_err(|e| SceneError {
            file: self.file.clone(),
            line: 0,
            col: 0,
            key: String::new(),
            message: crate::error::chain(&e),
        })?;
        scene.file = self.file.clone();
        scene.light_identities = (0..desc.lights.len())
            .filter_map(|i| fingerprint.light(i).map(str::to_string))
            .collect();
        Ok(LoadedScene {
            desc,
            scene,
            fingerprint,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = "[camera]\nposition = [0, 0, 5]\nresolution = [4, 4]\n[render]\nspp = 2\n";

    /// An edit's error names its flag; the file's own errors name the file.
    #[test]
    fn errors_name_the_flag_that_set_the_key() {
        let mut s = SceneSource::parse("s.toml", SCENE).unwrap();
        s.edit("--spp 0", "render.spp", |d| d.render.spp = 0);
        let e = s.build(None).unwrap_err();
        assert_eq!(e.file, "--spp 0");
        assert_eq!(e.key, "render.spp");
        assert!(e.to_string().starts_with("--spp 0: render.spp: must be in [1, "), "{e}");

        let s = SceneSource::parse("s.toml", &SCENE.replace("spp = 2", "spp = 0")).unwrap();
        let e = s.build(None).unwrap_err();
        assert_eq!((e.file.as_str(), e.line), ("s.toml", 5), "{e}");

        // A flag that set a table names every key below it, and only those.
        let mut s = SceneSource::parse("s.toml", SCENE).unwrap();
        s.edit("--size 0x4", "camera.resolution", |d| d.camera.resolution = [0, 4]);
        assert_eq!(s.flag_of("camera.resolution"), Some("--size 0x4"));
        assert_eq!(s.flag_of("camera.resolution[0]"), Some("--size 0x4"));
        assert_eq!(s.flag_of("camera.resolutions"), None);
        assert_eq!(s.build(None).unwrap_err().file, "--size 0x4");

        // Settings are checked before any file is read: a missing mesh is not reached.
        let mesh = "[[objects]]\ntype = \"mesh\"\npath = \"missing.obj\"\nmaterial = \"m\"\n\
                    [materials.m]\ntype = \"diffuse\"\nalbedo = [1, 1, 1]\n";
        let mut s = SceneSource::parse("s.toml", &format!("{SCENE}{mesh}")).unwrap();
        s.edit("--spp 0", "render.spp", |d| d.render.spp = 0);
        assert_eq!(s.build(None).unwrap_err().file, "--spp 0");
    }

    /// An edit applies: the built scene and its fingerprint see it.
    #[test]
    fn edits_reach_the_scene_and_its_fingerprint() {
        let plain = SceneSource::parse("s.toml", SCENE).unwrap().build(None).unwrap();
        let mut s = SceneSource::parse("s.toml", SCENE).unwrap();
        s.edit("--spp 3", "render.spp", |d| d.render.spp = 3);
        let edited = s.build(None).unwrap();
        assert_eq!(edited.scene.settings.spp, 3);
        assert_ne!(edited.fingerprint.hash(), plain.fingerprint.hash());
        let same = SceneSource::parse("other/s.toml", &SCENE.replace("spp = 2", "spp = 3")).unwrap();
        assert_eq!(same.build(None).unwrap().fingerprint.hash(), edited.fingerprint.hash());
    }
}
