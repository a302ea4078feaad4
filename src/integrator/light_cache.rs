//! Light caches: what one light delivers to the points of one object's medium, baked into a
//! grid so that a scattering point reads it with one trilinear lookup instead of a shadow
//! march (the paper's density pre-caching taken one step further; Lokovic and Veach 2000's
//! deep shadow maps and production transmittance volumes store the same kind of quantity).
//!
//! # What is stored, and why
//! The light connection ([`super::light_connection`]) is, for a scattering point `x`,
//!
//! `L_i(x) = exp(-sigma_t D(x)) B(x) E(x)`, with
//! - `D(x) = k integral_x^x_e d ds`: the density integral along the straight shadow ray to the
//!   exit `x_e`, scaled by the Jensen factor `k = s'_i / s_i` (`light_path = "refracted"`);
//! - `B(x) = F_t(x_e) V(x_e)`: the exit's Fresnel transmission times the transmittance through
//!   the rest of the scene to the light (RGB: translucent occluders colour it);
//! - `E(x)`: the light's irradiance, `I / r^2` for a point light.
//!
//! A voxel stores `(D, B_r, B_g, B_b)` (four f32 channels, one lookup). `D` is stored rather
//! than the transmittance because it is the smooth quantity: it varies linearly along the
//! shadow ray and has the density's smoothness across rays, while `exp(-sigma_t D)` varies on
//! the scale of a mean free path and is then applied per channel, exactly, at the lookup.
//! `E` and the direction to the light (the phase function's argument) are evaluated exactly at
//! the view step: `I / r^2` is singular at a point light, and the phase function depends on
//! the view direction, which a static cache cannot know. The colour field does not change
//! extinction, so it is not in the cache.
//!
//! # Interpolation error
//! Trilinear interpolation of a C2 function has error at most `h^2 / 8` times the largest
//! second derivative along each voxel axis (voxel size `h`), so where `D` and `B` are smooth
//! the error falls 4x per halving of `h`. Where they are not, it does not: `B` jumps at the
//! shadow edges of opaque occluders, and `D` curves steeply near a grazing exit (the chord to
//! the exit of a shadow ray nearly tangent to the boundary grows as the square root of the
//! depth below it: a back-lit rim), and under the exact connection `B` holds the ray tube's
//! gain, which peaks as `1 / sqrt` of the distance to the fold of a caustic. Each cell's error
//! is estimated from the second differences of the stored values when the cache is loaded
//! ([`super::cell_error`]); a lookup in a cell whose estimate exceeds [`CELL_ERROR_BOUND`]
//! computes the connection instead of interpolating it. Tests in
//! `tests/integration/light_cache.rs` and `light_cache_bias.rs` measure the bound on scenes
//! with shadow edges, back-lit rims and caustics against marched and exact images.
//!
//! # Near the boundary
//! A lookup near the boundary interpolates voxels outside the medium. Their values continue
//! the inside function smoothly along each shadow ray: a voxel between the object and the light
//! stores the negative density integral back to the boundary point its ray left from (with that
//! point's `k` and `B`), a voxel on the far side the integral through the object to its exit;
//! so `D` stays linear along the ray across the boundary and the lookup keeps its
//! second-order accuracy there. (A voxel whose line misses the object stores `D = 0`.)

use std::sync::Arc;

use glam::{Vec3, Vec4, Vec4Swizzles};

use super::cell_error::CellFlags;
use super::context::Context;
use super::light_connection::{deliver, exact, light_through_boundary, Delivery, ExitPath, Marched};
use super::march::density_integral;
use crate::field::grid::sparse::trilinear;
use crate::field::grid::SparseGrid;
use crate::field::ScalarField;
use crate::geometry::ray::offset_origin;
use crate::geometry::Ray;
use crate::light::{Light, LightSample};
use crate::medium::fresnel::fr_dielectric;
use crate::medium::Medium;
use crate::spectrum::{transmittance, Rgb};

use super::shading::crossing_cos;
use super::visibility::transmittance_to;

/// The baked light cache of one light over one object's medium: a four-channel grid in the
/// object's space (see the module docs), and the flags of its cells whose interpolation error
/// exceeds the bound ([`super::cell_error`]).
#[derive(Clone, Debug)]
pub struct LightCache {
    grid: Arc<SparseGrid<[f32; 4]>>,
    /// The spread of `D` over a lookup's corners above which they straddle a jump of it.
    jump: f32,
    /// The largest spread of `D` over a cell where it is continuous: the change along the ray
    /// itself, at most `sqrt(3) h d_max` (`k <= 1`), with a margin.
    continuous: f32,
    /// The cells whose estimated error exceeds [`CELL_ERROR_BOUND`] (convex shapes; empty for
    /// meshes, which keep the corner-spread test, [`EDGE_SPREAD`]).
    flags: CellFlags,
    /// Whether `flags` decide (convex shapes) or the corner-spread test does (meshes).
    estimated: bool,
    /// Under the exact connection, the paths' weighted directions, on `grid`'s layout
    /// ([`super::exact_light_cache`]); `None` for the straight connections.
    dirs: Option<Arc<SparseGrid<[f32; 4]>>>,
}

impl LightCache {
    /// A light cache over `grid` (object space; channels `D, B_r, B_g, B_b`) of a medium of
    /// extinction `sigma_t` whose density is at most `density_bound`, inside a shape that is
    /// `convex` or not. Estimates every cell's interpolation error ([`CellFlags::estimate`]).
    pub fn new(grid: Arc<SparseGrid<[f32; 4]>>, sigma_t: Rgb, density_bound: f32, convex: bool) -> Self {
        // In a convex object a shadow ray's first exit moves continuously with its start, and
        // so does D. In a non-convex one it can jump to another part of the object (a ray that
        // grazes an inner surface), and D with it, by up to the chord between the two exits. A
        // jump shows as a spread of D over the cell far above the change along the ray itself.
        let h = Vec3::from_array(grid.transform().voxel_size).max_element();
        let continuous = 3.0 * h * density_bound.max(f32::MIN_POSITIVE);
        LightCache {
            jump: if convex { f32::INFINITY } else { continuous },
            continuous,
            // Meshes keep the corner-spread test: a faceted boundary kinks `D` at every facet,
            // so the estimate flagged half of the bunny's cells, which cost a frame twice the
            // time for an image 0.014 % closer to marched (docs/light-cache.md).
            flags: if convex {
                CellFlags::estimate(&grid, sigma_t, CELL_ERROR_BOUND)
            } else {
                CellFlags::default()
            },
            estimated: convex,
            grid,
            dirs: None,
        }
    }

    /// The cache with the exact connection's direction grid `dirs` (same layout as the
    /// value grid).
    pub fn with_directions(mut self, dirs: Arc<SparseGrid<[f32; 4]>>) -> Self {
        self.dirs = Some(dirs);
        self
    }

    /// The grid.
    pub fn grid(&self) -> &SparseGrid<[f32; 4]> {
        &self.grid
    }

    /// Whether the cell estimate decides which lookups compute (convex shapes); `false` where
    /// the corner-spread test does (meshes).
    pub fn estimated(&self) -> bool {
        self.estimated
    }

    /// The flags of the cells that lookups compute instead of interpolating.
    pub fn flags(&self) -> &CellFlags {
        &self.flags
    }

    /// What light sample `ls` of `light` delivers at world point `x` inside object `object`
    /// (medium `m`, object origin `origin`): `exp(-sigma_t D) B E` from one lookup, along the
    /// sample's direction, or under the exact connection along the cached direction. In a
    /// flagged cell ([`super::cell_error`]) or across a jump of `D` the connection is computed
    /// instead, marched by `inside` (under the exact connection a lone path in a cell where
    /// `D` is continuous takes its transmittance from the cached `D`: there only `B`, the
    /// lensing and Fresnel factors, is far from trilinear). Returns the delivery and whether
    /// it was computed.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn delivered<F: ScalarField>(
        &self,
        ctx: &mut Context,
        object: usize,
        m: &Medium,
        origin: Vec3,
        x: Vec3,
        light: &Light,
        ls: &LightSample,
        inside: &mut Marched<F>,
    ) -> (Delivery, bool) {
        let p = x - origin;
        let (c, t) = self.grid.corners(p);
        let v = trilinear(c, t);
        if !self.estimated {
            return self.delivered_by_spread(ctx, object, m, x, p, light, ls, inside, (c, v));
        }
        // (Only convex shapes are estimated, where `D` has no jumps: `jump` is for meshes.)
        let d = v.x.max(0.0);
        let flagged = self.flags.get(self.grid.cell_of(p));
        if let Some(dirs) = &self.dirs {
            if flagged {
                let (lo, hi) = c.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v.x), hi.max(v.x))
                });
                if hi - lo > self.continuous {
                    return (deliver(ctx, object, m, x, light, ls, glam::Vec2::ZERO, inside), true);
                }
                let lone = transmittance(m.sigma_t() * d);
                return (exact(ctx, object, m, x, light, ls, inside, Some(lone)), true);
            }
            return (along_dirs(dirs, p, v, m, ls), false);
        }
        if flagged {
            return (
                Delivery::one(ls.wi, light_through_boundary(ctx, object, m, x, ls, inside)),
                true,
            );
        }
        (
            Delivery::one(ls.wi, transmittance(m.sigma_t() * d) * v.yzw() * ls.irradiance),
            false,
        )
    }

    /// The interpolated delivery at world point `x` (object origin `origin`) for light sample
    /// `ls`, never computed: no cell's error bound is consulted. For light that is scattered
    /// again before anyone sees it (the multiple-scattering cache's paths,
    /// [`super::ms_walk`]), where the cache's bounded interpolation error in a few cells is
    /// averaged over many vertices and a computed connection would cost more than the rest
    /// of the path.
    #[inline]
    pub fn interpolated(&self, m: &Medium, origin: Vec3, x: Vec3, ls: &LightSample) -> Delivery {
        let p = x - origin;
        let v: Vec4 = trilinear_at(&self.grid, p);
        let e = transmittance(m.sigma_t() * v.x.max(0.0)) * v.yzw() * ls.irradiance;
        let w = match &self.dirs {
            Some(dirs) => trilinear_at(dirs, p).truncate().normalize_or(ls.wi),
            None => ls.wi,
        };
        Delivery::one(w, e)
    }

    /// Under the exact connection through a rough boundary (a cache of
    /// [`super::exact_light_cache`] baked with the lobe's share `Q`): what light sample `ls`
    /// delivers at world point `x` (object origin `origin`, medium `m`) from one lookup where
    /// the cache vouches for it, `None` where [`Self::delivered`] would compute the connection
    /// instead (a flagged cell; in a mesh's cache, corners across a jump of `D` or an edge of
    /// `B`) or where a corner has no Snell path to the light
    /// ([`super::exact_light_cache::NO_PATH`]): there the caller takes the rough connection itself
    /// ([`super::rough_connection::in_scattered`]), whose lobe the smooth one would miss.
    /// `None` also for a cache of the straight connections (no directions).
    #[inline]
    pub fn trusted(&self, m: &Medium, origin: Vec3, x: Vec3, ls: &LightSample) -> Option<Delivery> {
        let dirs = self.dirs.as_ref()?;
        let p = x - origin;
        let (c, t) = self.grid.corners(p);
        let computes = if self.estimated {
            self.flags.get(self.grid.cell_of(p))
        } else {
            let (lo, hi) = corner_range(&c);
            self.exact_spread_computes(lo, hi)
        };
        if computes {
            return None;
        }
        let (cd, td) = dirs.corners(p);
        if cd.iter().any(|d| d.w >= super::exact_light_cache::NO_PATH) {
            return None;
        }
        let w = trilinear(cd, td).truncate().normalize_or(ls.wi);
        Some(delivery_along(w, trilinear(c, t), m, ls))
    }

    /// Whether a lookup whose corners range from `lo` to `hi` ([`corner_range`]) in a mesh's
    /// exact-connection cache computes: the corners straddle a jump of `D` or spread `B` by
    /// more than [`EDGE_SPREAD`] and [`EXACT_EDGE_FRACTION`] of the largest corner.
    #[inline]
    fn exact_spread_computes(&self, lo: Vec4, hi: Vec4) -> bool {
        let spread = (hi - lo).yzw().max_element();
        hi.x - lo.x > self.jump || spread > EDGE_SPREAD.max(EXACT_EDGE_FRACTION * hi.yzw().max_element())
    }

    /// [`Self::delivered`] in a cache without cell estimates (meshes): where the corners spread
    /// `B` by more than [`EDGE_SPREAD`] (under the exact connection also by
    /// [`EXACT_EDGE_FRACTION`] of the largest corner) `B` is computed, or the whole exact
    /// connection; where they spread `D` across a jump the connection is marched.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn delivered_by_spread<F: ScalarField>(
        &self,
        ctx: &mut Context,
        object: usize,
        m: &Medium,
        x: Vec3,
        p: Vec3,
        light: &Light,
        ls: &LightSample,
        inside: &mut Marched<F>,
        (c, v): ([Vec4; 8], Vec4),
    ) -> (Delivery, bool) {
        let (lo, hi) = corner_range(&c);
        if let Some(dirs) = &self.dirs {
            if self.exact_spread_computes(lo, hi) {
                return (deliver(ctx, object, m, x, light, ls, glam::Vec2::ZERO, inside), true);
            }
            return (along_dirs(dirs, p, v, m, ls), false);
        }
        let jumps = hi.x - lo.x > self.jump;
        let spread = (hi - lo).yzw().max_element();
        let d = v.x.max(0.0);
        if jumps {
            return (
                Delivery::one(ls.wi, light_through_boundary(ctx, object, m, x, ls, inside)),
                true,
            );
        }
        let (b, exact) = if spread > EDGE_SPREAD {
            (ExitPath::new(ctx, object, m, x, ls).beyond(ctx, m, ls), true)
        } else {
            (v.yzw(), false)
        };
        (
            Delivery::one(ls.wi, transmittance(m.sigma_t() * d) * b * ls.irradiance),
            exact,
        )
    }
}

/// The channel-wise smallest and largest of a lookup's 8 corner values.
#[inline]
fn corner_range(c: &[Vec4; 8]) -> (Vec4, Vec4) {
    c.iter().fold((Vec4::INFINITY, Vec4::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(*v), hi.max(*v))
    })
}

/// What light sample `ls` delivers from the interpolated `(D, B)` value `v`, along direction
/// `w`: `exp(-sigma_t D) B E`.
#[inline]
fn delivery_along(w: Vec3, v: Vec4, m: &Medium, ls: &LightSample) -> Delivery {
    Delivery::one(w, transmittance(m.sigma_t() * v.x.max(0.0)) * v.yzw() * ls.irradiance)
}

/// [`delivery_along`] the exact connection's direction interpolated from `dirs` at
/// object-relative point `p` (the light sample's direction where they cancel).
#[inline]
fn along_dirs(dirs: &SparseGrid<[f32; 4]>, p: Vec3, v: Vec4, m: &Medium, ls: &LightSample) -> Delivery {
    let (cd, td) = dirs.corners(p);
    delivery_along(trilinear(cd, td).truncate().normalize_or(ls.wi), v, m, ls)
}

/// Meshes' edge test: the spread of `B` (largest minus smallest channel value over a lookup's
/// 8 corners) above which the cell holds an edge of `B` (an occluder's shadow edge, a grazing
/// exit) and `B` is computed exactly instead of interpolated. (At 0.02 the steep Fresnel
/// factor of grazing exits flagged 7 % of the default scene's lookups for no gain in accuracy;
/// at 0.1, 1.7 %: measured with `render --stats`.)
pub const EDGE_SPREAD: f32 = 0.1;

/// Meshes' edge test under the exact connection: the fraction of the largest corner's `B`
/// that a lookup's spread of `B` must also exceed to be taken for an edge ([`EDGE_SPREAD`]
/// alone flagged a third of the default scene's lookups, where the lensing gain varies
/// smoothly).
pub const EXACT_EDGE_FRACTION: f32 = 0.3;

/// The estimated relative error of the light a lookup delivers ([`super::cell_error`]) above
/// which a cell's lookups compute the connection instead of interpolating it. (It replaced a
/// test of the spread of `B` over the corners, which missed the curvature of `D` on back-lit
/// rims, issue 24, and under the exact connection flagged smooth lensing gradients.)
pub const CELL_ERROR_BOUND: f32 = 0.05;

/// The cached value `(D, B)` at world point `x` (inside the object or within a voxel of it)
/// for light sample `ls`, with the density field `density` (concrete, the medium's) and the
/// march cut `cut` of the renderer: the bake's evaluation of one voxel.
pub fn voxel_value<D: ScalarField>(
    ctx: &mut Context,
    object: usize,
    m: &Medium,
    density: &D,
    cut: f32,
    x: Vec3,
    ls: &LightSample,
) -> Vec4 {
    let scene = ctx.scene;
    let shape = scene.objects()[object].shape();
    let frame = shape.field_frame();
    let steps = |len: f32| super::step_density::shadow_steps(scene.settings.shadow, m, len);
    let integral = |ctx: &mut Context, from: Vec3, len: f32| {
        density_integral(
            density,
            frame.point(from),
            frame.vector(ls.wi),
            len,
            steps(len),
            cut,
            ctx.rng,
        )
        .density_integral
    };
    let inside = |ctx: &mut Context, x: Vec3| {
        let path = ExitPath::new(ctx, object, m, x, ls);
        let d = integral(ctx, x, path.inside_len) * path.scale;
        pack(d, path.beyond(ctx, m, ls))
    };
    if shape.contains(x) {
        return inside(ctx, x);
    }
    // Outside: continue the inside function along the shadow ray's line (module docs).
    let back = shape.intersect(&Ray::new(x, -ls.wi), 0.0, f32::INFINITY);
    if let Some(back) = back.filter(|h| h.n.dot(ls.wi) > 0.0) {
        // Between the object and the light: `back` is where an inside ray leaves toward x.
        let b = x - ls.wi * back.t;
        let cos = crossing_cos(ls.wi, back.n, back.ns);
        let k = unit_scale(ctx, cos, m);
        let d = -integral(ctx, b, back.t) * k;
        let mut beyond = Rgb::splat(1.0 - fr_dielectric(cos, m.eta()));
        if beyond.max_element() > 0.0 {
            let from = offset_origin(b, back.n, ls.wi);
            beyond *= transmittance_to(ctx, from, ls.wi, ls.dist + back.t);
        }
        return pack(d, beyond);
    }
    let ahead = shape.intersect(&Ray::new(x, ls.wi), 0.0, ls.dist);
    if let Some(entry) = ahead.filter(|h| h.n.dot(ls.wi) < 0.0) {
        // On the far side: through the object from here to its exit.
        let inside_from = offset_origin(x + ls.wi * entry.t, entry.n, ls.wi);
        let ls_inside = LightSample {
            dist: ls.dist - entry.t,
            ..*ls
        };
        let path = ExitPath::new(ctx, object, m, inside_from, &ls_inside);
        let d = (integral(ctx, x, entry.t) + integral(ctx, inside_from, path.inside_len)) * path.scale;
        return pack(d, path.beyond(ctx, m, &ls_inside));
    }
    if back.is_none() && ahead.is_none() {
        // The line misses the object: no boundary on it.
        let beyond = Rgb::splat(1.0 - fr_dielectric(1.0, m.eta())) * transmittance_to(ctx, x, ls.wi, ls.dist);
        return pack(0.0, beyond);
    }
    // A crossing right behind or ahead leads into the object: x is on the boundary to within
    // rounding (a voxel exactly on a sphere). Take the value just inside.
    let nudge = ls.wi * (1e-4 * (1.0 + x.abs().max_element()));
    let xi = if shape.contains(x - nudge) {
        x - nudge
    } else {
        x + nudge
    };
    inside(ctx, xi)
}

/// `s'_i / s_i` for an exit cosine `cos` (independent of the length).
fn unit_scale(ctx: &Context, cos: f32, m: &Medium) -> f32 {
    ctx.scene.settings.light_path.distance(1.0, cos, m.eta())
}

fn pack(d: f32, b: Rgb) -> Vec4 {
    Vec4::new(d, b.x, b.y, b.z)
}

/// The trilinear value of `g` at object-relative point `p`.
#[inline]
fn trilinear_at(g: &SparseGrid<[f32; 4]>, p: Vec3) -> Vec4 {
    let (c, t) = g.corners(p);
    trilinear(c, t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::ConstantDensity;
    use crate::sampling::Pcg32;
    use crate::scene::parse_scene;
    use crate::stats::Stats;

    /// Along a line toward the light through the lit boundary, the stored `D` continues
    /// linearly from inside to outside (negative there) and `B` continuously, so lookups near
    /// the boundary interpolate a smooth function: second differences vanish to rounding, a
    /// voxel exactly on the boundary included.
    #[test]
    fn values_continue_smoothly_across_the_boundary() {
        let src = "[camera]\nposition = [0, 0, 5]\n[render]\nshadow_steps = 48\nlight_path = \"refracted\"\n\
                   [[lights]]\ntype = \"directional\"\ndirection = [0, -1, 0]\nirradiance = [1, 1, 1]\n\
                   [materials.m]\ntype = \"translucent\"\nsigma_a = [0.05, 0.1, 0.2]\nsigma_s = [2, 2.2, 2.4]\neta = 1.3\n\
                   [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n";
        let s = parse_scene("t.toml", src).unwrap().scene;
        let m = s.objects()[0].medium().unwrap();
        let values: Vec<Vec4> = (0..=16)
            .map(|i| {
                let x = Vec3::new(0.1, 0.8 + 0.025 * i as f32, 0.05);
                let ls = s.lights[0].sample(x, glam::Vec2::ZERO).unwrap();
                let (mut r, mut st) = (Pcg32::new(1, 1), Stats::default());
                let ctx = &mut Context::new(&s, &mut r, &mut st);
                voxel_value(ctx, 0, m, &ConstantDensity { value: 1.0 }, f32::INFINITY, x, &ls)
            })
            .collect();
        assert!(values[0].x > 0.1 && values[16].x < -0.1, "{values:?}");
        for w in values.windows(3) {
            let second = w[0] - 2.0 * w[1] + w[2];
            assert!(second.abs().max_element() < 1e-3, "{w:?}");
        }
        // On the boundary itself (y = 1 at x = z = 0) the value is the one just inside.
        let x = Vec3::new(0.0, 1.0, 0.0);
        let ls = s.lights[0].sample(x, glam::Vec2::ZERO).unwrap();
        let (mut r, mut st) = (Pcg32::new(1, 1), Stats::default());
        let ctx = &mut Context::new(&s, &mut r, &mut st);
        let v = voxel_value(ctx, 0, m, &ConstantDensity { value: 1.0 }, f32::INFINITY, x, &ls);
        assert!(
            v.x.abs() < 1e-3 && (v.y - (1.0 - fr_dielectric(1.0, 1.3))).abs() < 1e-3,
            "{v}"
        );
    }
}
