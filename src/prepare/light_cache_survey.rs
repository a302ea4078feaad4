//! What the light caches already in a cache folder would do, without baking any
//! (`translucent info`, issue 24): per translucent object and light, whether the file the
//! render would read is there and usable, and, where it is, the share of its cells whose
//! estimated interpolation error is above the bound ([`crate::integrator::cell_error`],
//! [`crate::integrator::sh_cell_error`]) and so whether the auto rule uses it or marches the
//! light ([`super::light_cache::MAX_FLAGGED_FRACTION`]). The flags are computed from the file's
//! voxels as a render computes them on load (about 0.1 s per cache at the default resolution);
//! a missing or unusable file is only named: it is baked by `bake` or the next render.
//!
//! The keys and paths are those of [`super::light_cache::apply_with`], built by the same
//! functions, so the survey finds exactly the files a render reads; a procedural density
//! enters a render's key as the grid it is baked into, so the density caches already in the
//! folder are read first (`field_cache::ApplyOptions::read_only`: none is baked; where one is
//! missing the light caches over that medium are reported not baked yet).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::field_cache::EXTENSION;
use super::light_cache::{
    delta_cache, exact_key, load_parts, object_key, reached, sh_flags, sh_key, sh_path, unusable, voxel_size,
    with_light, Contents, MAX_FLAGGED_FRACTION,
};
use crate::field::grid::file::read_grid;
use crate::integrator::sh_light_cache::{self, ShSettings};
use crate::scene::Scene;

/// What the cache folder holds for one light over one object.
#[derive(Clone, Debug, PartialEq)]
pub enum CacheState {
    /// No file yet: the next `bake` or render bakes it.
    Missing(PathBuf),
    /// A file the render would not use (stale, corrupt, another format): re-baked, with the
    /// reason.
    Unusable(PathBuf, String),
    /// A usable file, with the estimate's verdict.
    Present {
        /// The file (the first part of a cache in parts).
        path: PathBuf,
        /// Cells above the bound.
        flagged: u64,
        /// Cells a lookup reaches (the share's denominator, as in the bake report).
        reached: u64,
        /// Whether the cell estimate decides (convex shapes, SH caches); `false` for a delta
        /// cache over a mesh, which keeps the corner-spread test per lookup.
        estimated: bool,
    },
}

impl CacheState {
    /// The flagged share of a present cache.
    pub fn fraction(&self) -> Option<f32> {
        match self {
            CacheState::Present { flagged, reached, .. } => Some(*flagged as f32 / (*reached).max(1) as f32),
            _ => None,
        }
    }

    /// Whether the auto rule would use the cache: present and at most
    /// [`MAX_FLAGGED_FRACTION`] of its cells flagged (`None`: not known before a bake).
    pub fn used(&self) -> Option<bool> {
        self.fraction().map(|f| f <= MAX_FLAGGED_FRACTION)
    }
}

/// One light over one object.
#[derive(Clone, Debug, PartialEq)]
pub struct Surveyed {
    /// Object index.
    pub object: usize,
    /// Light index.
    pub light: usize,
    /// Whether it is the SH cache of an area light (else a delta light's `(D, B)` cache).
    pub sh: bool,
    /// What the folder holds.
    pub state: CacheState,
}

/// Every light cache the auto mode would read from `dir` for `scene` (delta lights, and area
/// lights the SH rule caches, with the default [`ShSettings`]); lights the rule marches have
/// no cache and are not listed.
pub fn survey(scene: &Scene, dir: &Path) -> Vec<Surveyed> {
    // A render keys a light cache by the density grid it bakes a procedural field into: read
    // the density caches already in `dir` (never bake them), as `prepare` would put them.
    let mut with_grids = scene.clone();
    let read = super::field_cache::ApplyOptions {
        mode: super::field_cache::CacheMode::Dir(dir.to_path_buf()),
        force: false,
        progress: None,
        read_only: true,
    };
    let scene = match super::field_cache::apply(&mut with_grids, &read) {
        Ok(_) => &with_grids,
        Err(_) => scene,
    };
    let sh = ShSettings::default();
    let mut out = Vec::new();
    for (i, o) in scene.objects().iter().enumerate() {
        let Some(m) = o.medium() else { continue };
        if o.shape().origin_bounds().is_none() {
            continue;
        }
        // A rough boundary's area lights are marched (`LightCacheKind::MarchedRough`; `info`
        // says so): nothing in the folder to survey.
        let rough = crate::integrator::rough_connection::rough_for(scene, i, m);
        let exact = crate::integrator::light_connection::exact_for(scene, i, m);
        let h = voxel_size(scene.settings.light_cache_resolution, o.shape());
        let shared = object_key(scene, i, h);
        for (l, light) in scene.lights.iter().enumerate() {
            if rough && !light.is_delta() {
                continue;
            }
            let state = if !light.is_delta() {
                let cached = sh_light_cache::choose(scene, i, l, &sh).is_some_and(|c| c.cached);
                let Some(identity) = scene.light_identities.get(l).filter(|_| cached && !exact) else {
                    continue;
                };
                let h_sh = voxel_size(scene.settings.light_cache_resolution.min(sh.max_resolution), o.shape());
                let shared_sh = object_key(scene, i, h_sh);
                let keys: Vec<_> = (0..sh.grids())
                    .map(|p| sh_key(&shared_sh, light, identity, &sh, p))
                    .collect();
                let paths: Vec<_> = (0..sh.grids()).map(|p| sh_path(dir, &keys[0], p)).collect();
                match load_parts(scene, i, h_sh, &paths, &keys, Contents::Sh) {
                    (Some(grids), _) => {
                        let grids: Vec<_> = grids.into_iter().map(Arc::new).collect();
                        let flags = sh_flags(&grids, &sh, m);
                        present(&paths[0], reached(o, &flags, &grids[0]), true)
                    }
                    (None, why) => absent(&paths[0], why),
                }
            } else {
                let key = if exact {
                    exact_key(scene, i, &shared, light)
                } else {
                    with_light(shared.clone(), light)
                };
                let named = scene.light_cache_files.get(l).cloned().flatten();
                let path = named.unwrap_or_else(|| dir.join(format!("{}.{EXTENSION}", key.hash_hex())));
                if exact {
                    let mut dir_key = key.clone();
                    dir_key.set("light.cache_part", "directions");
                    let second = path.with_file_name(format!(
                        "{}-dir.{EXTENSION}",
                        path.file_stem().map(|s| s.to_string_lossy()).unwrap_or_default()
                    ));
                    let paths = [path.clone(), second];
                    match load_parts(scene, i, h, &paths, &[key, dir_key], Contents::Exact) {
                        (Some(mut grids), _) => {
                            let dirs = Arc::new(grids.pop().expect("two parts"));
                            let values = Arc::new(grids.pop().expect("two parts"));
                            let c = delta_cache(o, values).with_directions(dirs);
                            present(&path, reached(o, c.flags(), c.grid()), c.estimated())
                        }
                        (None, why) => absent(&path, why),
                    }
                } else {
                    match read_grid::<[f32; 4]>(&path) {
                        Ok((g, found)) => match unusable(scene, i, h, &key, &found, &g, Contents::Delta) {
                            None => {
                                let c = delta_cache(o, Arc::new(g));
                                present(&path, reached(o, c.flags(), c.grid()), c.estimated())
                            }
                            Some(why) => CacheState::Unusable(path, why),
                        },
                        Err(_) if !path.exists() => CacheState::Missing(path),
                        Err(e) => CacheState::Unusable(path, crate::error::chain(&e)),
                    }
                }
            };
            out.push(Surveyed {
                object: i,
                light: l,
                sh: !light.is_delta(),
                state,
            });
        }
    }
    out
}

fn present(path: &Path, (flagged, reached): (u64, u64), estimated: bool) -> CacheState {
    CacheState::Present {
        path: path.to_path_buf(),
        flagged,
        reached,
        estimated,
    }
}

fn absent(path: &Path, why: Option<String>) -> CacheState {
    match why {
        Some(why) => CacheState::Unusable(path.to_path_buf(), why),
        None => CacheState::Missing(path.to_path_buf()),
    }
}

impl Surveyed {
    /// The line `translucent info` prints: which cache, and why the auto rule uses it or
    /// marches the light.
    pub fn describe(&self) -> String {
        use crate::integrator::light_cache::CELL_ERROR_BOUND;
        let what = if self.sh { "SH light cache" } else { "light cache" };
        let head = format!("object {}, light {}: {what}", self.object, self.light);
        let bound = 100.0 * CELL_ERROR_BOUND;
        let most = 100.0 * MAX_FLAGGED_FRACTION;
        match &self.state {
            CacheState::Missing(p) => format!(
                "{head} not baked yet ({}): its cells' interpolation error is estimated when it is baked \
                 (`translucent bake` prints the share above the {bound:.0} % bound); used unless more than \
                 {most:.0} % of its cells are above it",
                p.display()
            ),
            CacheState::Unusable(p, why) => format!(
                "{head} in {} is unusable ({why}): re-baked by `translucent bake` or the next render",
                p.display()
            ),
            CacheState::Present {
                path, estimated: false, ..
            } => format!(
                "{head} {}: used; over a mesh the corner-spread test decides per lookup (no cell \
                 estimate: docs/light-cache.md)",
                path.display()
            ),
            CacheState::Present {
                path, flagged, reached, ..
            } => {
                let share = 100.0 * self.state.fraction().unwrap_or(0.0);
                if self.state.used() == Some(true) {
                    format!(
                        "{head} {}: used: {} cells ({share:.2} % of the {} cells lookups reach) are above the \
                         {bound:.0} % interpolation error bound (at most {most:.0} %), and lookups there {}",
                        path.display(),
                        crate::info::thousands(*flagged),
                        crate::info::thousands(*reached),
                        if self.sh {
                            "march the light"
                        } else {
                            "compute the connection"
                        }
                    )
                } else {
                    format!(
                        "{head} {}: not used, marched: {share:.0} % of its cells are above the {bound:.0} % \
                         interpolation error bound (at most {most:.0} %)",
                        path.display()
                    )
                }
            }
        }
    }
}
