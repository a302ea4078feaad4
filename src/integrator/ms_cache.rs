//! The multiple-scattering cache of one translucent object (`multiple_scattering = "cache"`,
//! issue 28): per voxel of a world-axis grid about the object origin and per light, the
//! incident radiance of light that has scattered at least once, `L_ind(x, w)`, in real
//! spherical harmonics to band `render.ms_cache_order`; coefficients in W/(sr scene unit^2).
//!
//! **What it adds.** The view march's single scattering is
//! `int T_v sigma_s(x) c(x) int p(wo, wi) L_d(x, wi) dwi ds`, `L_d` the direct light.
//! The radiance transfer equation has the whole incident radiance `L_d + L_ind` there; the
//! `L_ind` part is every order from the second on. So each view stratum adds, beside its
//! single scattering, `w T_v sigma_s c int p(wo, wi) L_ind(x, wi) dwi`, the integral computed
//! from the stored coefficients by the Funk-Hecke convolution with HG (`sum_lm g^l L_lm
//! Y_lm(-wo)`, [`crate::medium::sh`], the SH light cache's lookup): the `multiple` layer.
//! It sees everything the medium does: a density varying inside, thin and hollow parts, a
//! cloud's albedo 0.99; the dipole assumes a homogeneous half-space under each point.
//!
//! **The bake** ([`project_paths`]): from each voxel's point `x`, `render.ms_cache_paths`
//! paths leave in directions `w_k` uniform over the sphere (the first points of an
//! Owen-scrambled Sobol (0, 2)-sequence seeded by the key and the voxel), each followed by the
//! reference's random walk ([`super::ms_walk`]: delta tracking, Fresnel reflection at the
//! boundary, HG directions, Russian roulette) with next-event estimation at every scattering
//! vertex through the object's single-scattering light caches, so a vertex costs a lookup,
//! not a march (the connection itself where the light has no cache, exact through a
//! refractive boundary). Its scattered radiance per light estimates `L_ind(x, w_k)`, so
//! `L_lm ~ (4 pi / M) sum_k Y_lm(w_k) L_ind(w_k)`. The estimate is unbiased per voxel up to
//! the light caches' own bounded error; the cache's error is then the lookup's: the trilinear
//! interpolation between voxels, the truncation at the band, and each voxel's Monte Carlo
//! noise, which the interpolation and the view integral average (measured in
//! docs/multiple-scattering-cache.md and `tests/integration/ms_cache.rs`). A voxel whose point
//! is outside the object (the lookups next to the boundary read it) takes the value at the
//! nearest of its neighbours' points inside.
//!
//! **Light model.** As in the reference's `"connect"` mode: a path that leaves the object ends
//! (light scattered into another object and back is not in the cache), and the light each
//! vertex receives is the shared connection, so the single-scattering march and the cache
//! split one transport between them with no overlap: orders 1 and 2+.
//!
//! **Storage.** Per light, the SH light cache's layout ([`ShLightCache`]: `3 (order + 1)^2`
//! coefficients then a reference depth, here 0: the indirect radiance varies smoothly); the
//! lights' grids share one layout, so their sum, the beauty's cache, is summed once at load.

use glam::{Vec2, Vec3};

use super::context::Context;
use super::ms_walk::Walk;
use super::sh_light_cache::{self, ShLightCache};
use crate::field::grid::SparseGrid;
use crate::field::ScalarField;
use crate::medium::sh::{basis, coeff_count};
use crate::medium::Medium;
use crate::sampling::uniform_sphere;
use crate::scene::MsCacheSettings;
use crate::spectrum::Rgb;

/// The largest optical depth across one voxel, `sigma_t,max d_max h`, at which the cache is
/// the right tool: beyond it the indirect radiance, which falls within the first mean free
/// path below the boundary, changes too much between voxels for trilinear interpolation
/// (measured in docs/multiple-scattering-cache.md), and a diffusion profile (the dipole, or
/// the tabulated profile), whose assumption of a medium many mean free paths thick then holds,
/// is. `info` states the figure and which model serves the object; the guard rails warn.
pub const MAX_VOXEL_OPTICAL_DEPTH: f32 = 0.5;

/// The optical depth across one voxel of size `h` of medium `m` at its densest, in its most
/// extinguishing channel.
pub fn voxel_optical_depth(m: &Medium, h: f32) -> f32 {
    m.sigma_t().max_element() * m.density_bound() * h
}

/// What to do about a cache of `resolution` voxels across whose voxel is `depth` optical
/// depths across, above [`MAX_VOXEL_OPTICAL_DEPTH`]: the resolution that would be within it,
/// and for an object with a surface (`volume` false) the diffusion profiles.
pub fn coarse_advice(depth: f32, resolution: u32, volume: bool) -> String {
    let needed = (resolution as f32 * depth / MAX_VOXEL_OPTICAL_DEPTH).ceil();
    let profile = if volume {
        ""
    } else {
        "a diffusion profile (multiple_scattering = \"dipole\" or \"tabulated\") is the right tool, or "
    };
    format!(
        "{depth:.3} optical depths per voxel, more than {MAX_VOXEL_OPTICAL_DEPTH}: the medium is too thick per voxel \
         for the cache; {profile}set render.ms_cache_resolution to {needed} or more"
    )
}

/// Four-channel grids per light: the SH light cache's layout at band `order`
/// ([`sh_light_cache::grids_for`]: `3 (order + 1)^2` coefficients and the (here zero)
/// reference depth).
#[inline]
pub fn grids_per_light(order: u32) -> usize {
    sh_light_cache::grids_for(order)
}

/// The multiple-scattering cache of one object: one SH grid set per light of the scene, and
/// their sum.
#[derive(Clone, Debug)]
pub struct MsCache {
    lights: Vec<ShLightCache>,
    total: ShLightCache,
}

impl MsCache {
    /// The cache from each light's grids (`lights[i]`, one layout for all). Sums them into the
    /// beauty's cache.
    pub fn new(lights: Vec<ShLightCache>) -> Self {
        let total = sum(&lights);
        MsCache { lights, total }
    }

    /// Each light's cache, in the scene's light order.
    pub fn lights(&self) -> &[ShLightCache] {
        &self.lights
    }

    /// `int p(wo, wi) L_ind(x, wi) dwi` of all lights at object-relative point `p`.
    #[inline]
    pub fn in_scattered(&self, p: Vec3, wo: Vec3, g: f32) -> Rgb {
        self.total.in_scattered(p, wo, g, Rgb::ZERO)
    }

    /// The same of light `light` alone (its light group).
    #[inline]
    pub fn in_scattered_of(&self, light: usize, p: Vec3, wo: Vec3, g: f32) -> Rgb {
        self.lights[light].in_scattered(p, wo, g, Rgb::ZERO)
    }

    /// Bytes held: every light's grids and the sum (which, for one light, is that light's
    /// grids themselves, [`sum`], and is not counted twice).
    pub fn memory_bytes(&self) -> usize {
        let total = (self.lights.len() > 1).then_some(&self.total);
        self.lights
            .iter()
            .chain(total)
            .flat_map(|c| c.grids())
            .map(|g| g.memory_bytes())
            .sum()
    }
}

/// The voxel-wise sum of caches of one layout (the grids of one bake); the first alone when
/// there is one. The per-brick ranges are the sums of the ranges, which bound the sum's.
fn sum(lights: &[ShLightCache]) -> ShLightCache {
    let Some(first) = lights.first() else {
        return ShLightCache::new(Vec::new(), 0);
    };
    if lights.len() == 1 {
        return first.clone();
    }
    let grids = (0..first.grids().len())
        .map(|k| {
            let g0 = &first.grids()[k];
            let add = |a: &[[f32; 4]], f: &dyn Fn(&ShLightCache) -> &[[f32; 4]]| -> Vec<[f32; 4]> {
                let mut out = a.to_vec();
                for c in &lights[1..] {
                    for (o, v) in out.iter_mut().zip(f(c)) {
                        for j in 0..4 {
                            o[j] += v[j];
                        }
                    }
                }
                out
            };
            let data = add(g0.data(), &|c| c.grids()[k].data());
            let tiles = add(g0.tiles(), &|c| c.grids()[k].tiles());
            let mut ranges = g0.ranges().to_vec();
            for c in &lights[1..] {
                for (r, v) in ranges.iter_mut().zip(c.grids()[k].ranges()) {
                    *r += v;
                }
            }
            let g = SparseGrid::new(
                g0.transform(),
                g0.index_min(),
                g0.bricks(),
                g0.table().to_vec(),
                tiles,
                data,
                ranges,
            )
            .expect("the sum of grids of one layout is a grid of that layout");
            std::sync::Arc::new(g)
        })
        .collect();
    ShLightCache::new(grids, first.order())
}

/// The bake's evaluation of one voxel at world point `x` inside the walk's object: per light,
/// the `3 (order + 1)^2` coefficients of `L_ind(x, w)` from `settings.paths` paths (module
/// docs), then a zero reference depth, padded to [`grids_per_light`] grids of four; lights
/// one after another. `seed` scrambles the Sobol directions.
pub fn project_paths<D: ScalarField>(
    ctx: &mut Context,
    walk: &Walk<D>,
    x: Vec3,
    settings: &MsCacheSettings,
    seed: u32,
) -> Vec<f32> {
    let lights = ctx.scene.lights.len();
    let n = coeff_count(settings.order);
    let mut acc = vec![0.0f64; lights * 3 * n];
    let mut sums = vec![Rgb::ZERO; lights];
    for k in 0..settings.paths {
        let u = Vec2::new(sobol_burley::sample(k, 0, seed), sobol_burley::sample(k, 1, seed));
        let w = uniform_sphere(u);
        sums.iter_mut().for_each(|s| *s = Rgb::ZERO);
        walk.trace(ctx, x, w, &mut sums);
        let y = basis(w);
        for (i, l) in sums.iter().enumerate() {
            if !l.is_finite() || l.max_element() <= 0.0 {
                continue;
            }
            for c in 0..3 {
                for j in 0..n {
                    acc[(i * 3 + c) * n + j] += (l[c] * y[j]) as f64;
                }
            }
        }
    }
    let scale = 4.0 * std::f64::consts::PI / settings.paths.max(1) as f64;
    let per_light = 4 * grids_per_light(settings.order);
    let mut out = vec![0.0f32; lights * per_light];
    for i in 0..lights {
        for v in 0..3 * n {
            out[i * per_light + v] = (acc[i * 3 * n + v] * scale) as f32;
        }
        // The reference depth (index 3 n) stays 0, and so does the padding.
    }
    out
}

/// Where a voxel of the bake at world point `x` (voxel size `h`) evaluates: `x` itself inside
/// `inside`, else the nearest of its 26 neighbours' points that is inside (`None`: none is).
pub fn evaluation_point(x: Vec3, h: f32, inside: impl Fn(Vec3) -> bool) -> Option<Vec3> {
    if inside(x) {
        return Some(x);
    }
    let mut best: Option<(i32, Vec3)> = None;
    for dz in -1..=1 {
        for dy in -1..=1 {
            for dx in -1..=1 {
                let len = dx * dx + dy * dy + dz * dz;
                if len == 0 || best.is_some_and(|(b, _)| b <= len) {
                    continue;
                }
                let p = x + Vec3::new(dx as f32, dy as f32, dz as f32) * h;
                if inside(p) {
                    best = Some((len, p));
                }
            }
        }
    }
    best.map(|(_, p)| p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_sphere_directions_are_unit_and_unbiased() {
        let (mut mean, mut z2) = (Vec3::ZERO, 0.0f64);
        let n = 4096;
        for k in 0..n {
            let u = Vec2::new(sobol_burley::sample(k, 0, 7), sobol_burley::sample(k, 1, 7));
            let w = uniform_sphere(u);
            assert!((w.length() - 1.0).abs() < 1e-5);
            mean += w;
            z2 += (w.z * w.z) as f64;
        }
        // Mean 0 and E[z^2] = 1/3 for the uniform sphere.
        assert!((mean / n as f32).length() < 0.01, "{mean}");
        assert!((z2 / n as f64 - 1.0 / 3.0).abs() < 0.01);
    }

    #[test]
    fn an_outside_voxel_takes_its_nearest_inside_neighbour() {
        let inside = |p: Vec3| p.length() < 1.0;
        assert_eq!(evaluation_point(Vec3::ZERO, 0.1, inside), Some(Vec3::ZERO));
        // Just outside along +x: the face neighbour at -x is inside and nearest.
        let p = evaluation_point(Vec3::new(1.05, 0.0, 0.0), 0.1, inside).unwrap();
        assert!((p - Vec3::new(0.95, 0.0, 0.0)).length() < 1e-6, "{p}");
        assert_eq!(evaluation_point(Vec3::splat(3.0), 0.1, inside), None);
    }
}
