//! The dipole-cloud step of the prepare stage: for every object whose material sums
//! irradiance points (`multiple_scattering = "dipole"` or `"tabulated"`), the transmitted power
//! `E_i A_i` at each of its points ([`crate::integrator::dipole_points`], Jensen and Buhler
//! 2002's first pass), loaded from the light-cache folder when a file with the same key is
//! there, computed and written otherwise. That pass is the cloud's whole cost (shadow rays from
//! every point to every light); the points themselves and the octree over them follow from the
//! shape and are rebuilt on load in milliseconds. So every tile of a frame, every frame of a
//! turntable whose camera moves, and every preview restart after an edit that leaves the
//! object and its lights alone, reads the powers instead of tracing them again (issue 26: four
//! tiles cost 1.9 times one render when each rebuilt the cloud). With `--light-cache off` the
//! powers are computed in memory, as before.
//!
//! **Key.** The light cache's object key ([`super::light_cache`]'s: the object's shape,
//! placement, shading normals, index, extinction and density; every other object that can
//! block or attenuate light; the shadow-step rule and `min_transmittance`), every light's
//! placement and whole description (the emission is in the powers), and the points' own
//! settings: `dipole_points`, the scene `seed` (it rotates the sphere's lattice and seeds each
//! point's shadow marches), `light_samples` (area lights' stratified shadow rays per point) and
//! whether light groups are written (each light's part is then stored too). A camera is not in
//! it, nor the scattering coefficient, `g` or the colour: they shape the profile, which is
//! computed from the scene on load.
//!
//! **File.** `HASH-dipole.tcache`, the cache format of [`crate::field::grid::file`] (header
//! with the key and provenance, two checksums, atomic write, bounded reads), so `cache list`,
//! `cache clean`, the size cap and the locks treat it as every other cache. Its grid is not a
//! field over space but a list: value `v` (point `v / (1 + L)`, part `v % (1 + L)`: 0 the total,
//! `1 + l` light `l`'s part, `L` lights with groups, else 0) sits at index point
//! `(v mod 8, (v / 8) mod 8, v / 64)`, so bricks are filled whole; each voxel holds the power's
//! three channels and the point's area. A file is used only when its key matches, its layout is
//! the one its point count gives, every power is finite and non-negative, and every area is the
//! area the scene gives that point (`unusable`); otherwise it is re-computed with the reason.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use glam::{IVec3, Vec3, Vec4};

use super::error::PrepareResult;
use super::field_cache::{CacheMode, EXTENSION};
use super::light_cache::object_key;
use crate::field::grid::bake::{bake, check_layout};
use crate::field::grid::file::{read_grid, write_grid_for};
use crate::field::grid::lock::lock_key;
use crate::field::grid::{CacheKey, SparseGrid};
use crate::geometry::Aabb;
use crate::integrator::dipole_points::{assemble, cloud_samples, point_powers, CloudSamples, PointPowers};
use crate::integrator::fast::DipoleClouds;
use crate::scene::Scene;
use crate::spectrum::Rgb;

/// Version of the file's contents (what a value means, the list's order).
pub const DIPOLE_FORMAT: u32 = 1;

/// Values per brick row and plane of the list's layout (a brick is 8 x 8 x 8).
const ROW: usize = 8;
const PLANE: usize = 64;

/// What happened to one object's dipole cloud.
#[derive(Clone, Debug)]
pub struct DipoleReport {
    /// Object index.
    pub object: usize,
    /// Irradiance points.
    pub points: usize,
    /// Its file (empty when computed in memory).
    pub path: PathBuf,
    /// Seconds spent computing the powers now (`None`: loaded).
    pub computed_seconds: Option<f64>,
    /// Why an existing file was not used, when it was re-computed.
    pub rebake_reason: Option<String>,
    /// Bytes on disk.
    pub file_bytes: u64,
}

/// The key of the dipole cloud of object `object` (module docs).
pub fn dipole_key(scene: &Scene, object: usize) -> CacheKey {
    let mut k = object_key(scene, object, 1.0);
    let s = &scene.settings;
    k.set("cache", "dipole")
        .set("dipole.format", DIPOLE_FORMAT)
        .set(
            "dipole.points",
            crate::integrator::dipole_density::point_count(scene, object),
        )
        .set("dipole.groups", s.aovs.lights)
        .set("render.seed", s.seed)
        .set("render.light_samples", s.light_samples);
    super::ms_cache::add_lights(&mut k, scene);
    k
}

/// Loads or computes the dipole cloud of every object that sums irradiance points (`force`:
/// compute even when a matching file exists). Returns one entry per object and a report per
/// cloud.
pub fn apply(scene: &Scene, mode: &CacheMode, force: bool) -> PrepareResult<(DipoleClouds, Vec<DipoleReport>)> {
    let mut clouds = Vec::new();
    let mut reports = Vec::new();
    for i in 0..scene.objects().len() {
        let Some(samples) = cloud_samples(scene, i) else {
            clouds.push(None);
            continue;
        };
        let compute = || {
            let start = Instant::now();
            let powers = point_powers(scene, &samples);
            (powers, start.elapsed().as_secs_f64())
        };
        let (powers, report) = match mode {
            CacheMode::Off => {
                let (powers, seconds) = compute();
                let report = DipoleReport {
                    object: i,
                    points: samples.len(),
                    path: PathBuf::new(),
                    computed_seconds: Some(seconds),
                    rebake_reason: None,
                    file_bytes: 0,
                };
                (powers, report)
            }
            CacheMode::Dir(dir) => {
                let key = dipole_key(scene, i);
                let path = dir.join(format!("{}-dipole.{EXTENSION}", key.hash_hex()));
                let _lock = lock_key(&path)?;
                let lights = lights_stored(scene);
                let (loaded, reason) = if force || !path.exists() {
                    (None, None)
                } else {
                    match read_grid::<[f32; 4]>(&path) {
                        Ok((grid, found)) => match unusable(&key, &found, &grid, &samples, lights) {
                            Ok(powers) => (Some(powers), None),
                            Err(why) => (None, Some(why)),
                        },
                        Err(e) => (None, Some(crate::error::chain(&e))),
                    }
                };
                let computed = match loaded {
                    Some(powers) => {
                        super::cache_folder::touch(&path);
                        (powers, None)
                    }
                    None => {
                        let (powers, seconds) = compute();
                        let grid = to_grid(&samples, &powers)?;
                        write_grid_for(&path, &grid, &key, &super::cache_folder::provenance(scene, i, None))?;
                        (powers, Some(seconds))
                    }
                };
                let report = DipoleReport {
                    object: i,
                    points: samples.len(),
                    file_bytes: std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0),
                    path,
                    computed_seconds: computed.1,
                    rebake_reason: computed.1.and(reason),
                };
                (computed.0, report)
            }
        };
        clouds.push(Some(Arc::new(assemble(scene, &samples, powers))));
        reports.push(report);
    }
    Ok((clouds, reports))
}

/// The lights whose parts a cloud of `scene` stores (0 without light groups).
fn lights_stored(scene: &Scene) -> usize {
    if scene.settings.aovs.lights {
        scene.lights.len()
    } else {
        0
    }
}

/// The object-space bounds whose bake at voxel size 1 gives the list's layout for `values`
/// values: index points `(0..8, 0..8, 0..planes)` (the bake adds its one voxel of margin).
fn list_bounds(values: usize) -> Aabb {
    let planes = values.div_ceil(PLANE).max(1);
    Aabb::new(Vec3::ZERO, Vec3::new(7.0, 7.0, (planes - 1) as f32))
}

/// The index point of list value `v`.
fn list_index(v: usize) -> IVec3 {
    IVec3::new((v % ROW) as i32, ((v / ROW) % ROW) as i32, (v / PLANE) as i32)
}

/// Value `v` of the list of `samples` with `powers`: the power's channels and the point's area.
fn list_value(samples: &CloudSamples, powers: &PointPowers, areas: &[f32], v: usize) -> Vec4 {
    let parts = 1 + powers.lights;
    let (k, part) = (v / parts, v % parts);
    let e = if part == 0 {
        powers.total[k]
    } else {
        powers.per_light[k * powers.lights + part - 1]
    };
    debug_assert!(k < samples.len());
    e.extend(areas[k])
}

/// The list grid of `powers` at `samples` (module docs).
fn to_grid(samples: &CloudSamples, powers: &PointPowers) -> PrepareResult<SparseGrid<[f32; 4]>> {
    let values = samples.len() * (1 + powers.lights);
    let areas: Vec<f32> = samples.areas().collect();
    let eval = |p: Vec3| {
        let i = p.round().as_ivec3();
        if i.x < 0 || i.y < 0 || i.z < 0 || i.x >= ROW as i32 || i.y >= ROW as i32 {
            return Vec4::ZERO;
        }
        let v = i.x as usize + ROW * i.y as usize + PLANE * i.z as usize;
        if v < values {
            list_value(samples, powers, &areas, v)
        } else {
            Vec4::ZERO
        }
    };
    let (grid, _) = bake::<[f32; 4]>(&list_bounds(values), 1.0, Vec4::ZERO, eval, |_| true, None)?;
    Ok(grid)
}

/// The powers a file holds, or why it is unusable: a key that differs from the scene's, a
/// layout other than its point count's, a power that is not finite and non-negative, or an
/// area other than the scene's point's.
fn unusable(
    key: &CacheKey,
    found: &CacheKey,
    grid: &SparseGrid<[f32; 4]>,
    samples: &CloudSamples,
    lights: usize,
) -> Result<PointPowers, String> {
    if let Some(why) = key.mismatch(found) {
        return Err(format!("stale dipole cloud ({why})"));
    }
    let parts = 1 + lights;
    let values = samples.len() * parts;
    let what = "dipole cloud contents do not match its key";
    check_layout(grid, &list_bounds(values), 1.0, Vec4::ZERO).map_err(|e| format!("{what} ({e})"))?;
    let mut powers = PointPowers {
        total: Vec::with_capacity(samples.len()),
        per_light: Vec::with_capacity(samples.len() * lights),
        lights,
    };
    for (k, area) in samples.areas().enumerate() {
        for part in 0..parts {
            let v = grid.value_at(list_index(k * parts + part));
            let e = Rgb::new(v.x, v.y, v.z);
            if !(e.is_finite() && e.min_element() >= 0.0) {
                return Err(format!("{what} (point {k}: power {e:?} is not finite and >= 0)"));
            }
            if (v.w - area).abs() > 1e-6 * area.abs() {
                return Err(format!("{what} (point {k}: area {} where the scene has {area})", v.w));
            }
            if part == 0 {
                powers.total.push(e);
            } else {
                powers.per_light.push(e);
            }
        }
    }
    Ok(powers)
}

#[cfg(test)]
#[path = "dipole_cache_tests.rs"]
mod tests;
