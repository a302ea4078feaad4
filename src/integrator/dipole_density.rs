//! How densely a dipole-lit object's irradiance points must sit, and how many that makes: the
//! rule behind `render.dipole_points = "auto"` (the default) and `info`'s warning of a cloud
//! too sparse to be smooth (issue 26: 50,000 points are slow where the mean free path is long
//! and blotchy where it is short).
//!
//! The cloud replaces the surface integral `M(x) = int Rd(|x - y|) E(y) dA(y)` (Jensen et al.
//! 2001 eq. 5, Jensen and Buhler 2002) by a sum over points spaced `s = sqrt(area / n)` apart.
//! The profile `Rd` is peaked over the reduced mean free path `z_r = 1 / sigma_t'` (its width
//! at `r = 0` is `z_r`), so the sum's error depends on `s / z_r` and on how regular the points
//! are, for any object larger than a few `z_r`. Measured against the integral by quadrature on
//! a unit sphere lit from +z (`cargo test --release --lib dipole_density::spacing_error_table
//! -- --ignored --nocapture`; relative RMS over the lit cap, albedos 0.3 to 0.99, `z_r` 0.02 to
//! 0.2; docs/dipole.md, "How many points", has the whole table):
//!
//! | `s / z_r` | 2 | 1 | 0.5 | 0.25 | 0.125 |
//! |---|---|---|---|---|---|
//! | sphere (Fibonacci lattice) | 7.7 to 31 % | 0.3 to 2.2 % | below 0.1 % | below 0.01 % | 0 |
//! | mesh (area CDF and R2, [`crate::geometry::mesh::Mesh::surface_points`]) | 21 to 66 % | 5.9 to 26 % | 1.8 to 7.4 % | 0.7 to 2.3 % | 0.2 to 0.7 % |
//!
//! The lattice is a quadrature rule of high order for the smooth integrand; the mesh's points
//! are only stratified, and their frozen error is the blotchiness a sparse mesh cloud shows.
//! So `auto` spaces the points [`AUTO_SPACING_SPHERE`] `z_r` apart on a sphere and
//! [`AUTO_SPACING_MESH`] on a mesh (both about 0.1 % to 1 %), `z_r` that of the densest
//! channel at the density's upper bound, within [`AUTO_MIN_POINTS`] and [`AUTO_MAX_POINTS`]; a
//! cloud spaced more than twice that (given, or capped) is warned of.

use crate::geometry::Shape;
use crate::medium::dipole::Dipole;
use crate::medium::Medium;
use crate::scene::Scene;

/// The spacing `auto` keeps on a sphere, in units of the smallest `z_r`.
pub const AUTO_SPACING_SPHERE: f32 = 0.5;

/// The spacing `auto` keeps on a mesh, in units of the smallest `z_r`.
pub const AUTO_SPACING_MESH: f32 = 0.15;

/// The fewest points `auto` gives an object.
pub const AUTO_MIN_POINTS: u32 = 4_000;

/// The most points `auto` gives an object (the cloud's memory, about 120 bytes a point with
/// its octree, and its first pass grow with it).
pub const AUTO_MAX_POINTS: u32 = 1_000_000;

/// How many times `auto`'s spacing a cloud's spacing may be before it is warned of as sparse
/// (the multiple layer shows the points: 0.3 to 2.2 % on a sphere, 2 to 7 % on a mesh).
pub const SPARSE_FACTOR: f32 = 2.0;

/// The spacing `auto` keeps on `shape`, in units of the smallest `z_r`.
pub fn auto_spacing(shape: &Shape) -> f32 {
    match shape {
        Shape::Mesh(_) => AUTO_SPACING_MESH,
        _ => AUTO_SPACING_SPHERE,
    }
}

/// The smallest reduced mean free path `z_r = 1 / sigma_t'` over the channels of `m` at
/// density `d` (scene units).
pub fn smallest_z_r(m: &Medium, d: f32) -> f32 {
    let sigma_s = m.sigma_s() * d;
    let sigma_a = (m.sigma_t() * d - sigma_s).max(glam::Vec3::ZERO);
    let dipole = Dipole::new(sigma_a, sigma_s, m.g(), m.eta());
    dipole.z_r.min_element()
}

/// The spacing of `n` points over `area`, scene units.
pub fn spacing(area: f32, n: u32) -> f32 {
    (area / n.max(1) as f32).sqrt()
}

/// The points `auto` gives a surface of `area` over a medium whose smallest `z_r` is `z_r`,
/// spaced `ratio z_r` apart.
pub fn auto_points(area: f32, z_r: f32, ratio: f32) -> u32 {
    let s = ratio * z_r;
    let n = (area as f64 / (s as f64 * s as f64)).ceil();
    if !n.is_finite() {
        return AUTO_MAX_POINTS;
    }
    (n as u64).clamp(AUTO_MIN_POINTS as u64, AUTO_MAX_POINTS as u64) as u32
}

/// The surface area of `shape`, world space; `None` for shapes without irradiance points.
pub fn surface_area(shape: &Shape) -> Option<f32> {
    match shape {
        Shape::Sphere(s) => Some(4.0 * std::f32::consts::PI * s.radius * s.radius),
        Shape::Mesh(m) => Some(m.area()),
        Shape::Plane(_) | Shape::Cuboid(_) => None,
    }
}

/// The density of object `object`'s irradiance points: how many, whether `auto` chose them,
/// their spacing and the smallest `z_r` (at the density's upper bound), scene units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointDensity {
    /// Points on the object.
    pub points: u32,
    /// Derived (`render.dipole_points` not given).
    pub auto: bool,
    /// Their spacing `sqrt(area / points)`.
    pub spacing: f32,
    /// The smallest reduced mean free path over the channels.
    pub z_r: f32,
    /// The spacing `auto` keeps on this shape, in units of `z_r`.
    pub auto_spacing: f32,
}

impl PointDensity {
    /// The spacing in units of `z_r`.
    pub fn spacing_in_z_r(&self) -> f32 {
        self.spacing / self.z_r
    }

    /// Whether the points are too sparse for a smooth multiple layer: more than
    /// [`SPARSE_FACTOR`] times `auto`'s spacing.
    pub fn is_sparse(&self) -> bool {
        self.spacing_in_z_r() > SPARSE_FACTOR * self.auto_spacing
    }
}

/// The points of object `object`: `render.dipole_points` when given, else [`auto_points`];
/// `None` for objects without irradiance points.
pub fn point_density(scene: &Scene, object: usize) -> Option<PointDensity> {
    let obj = &scene.objects()[object];
    let m = obj.medium().filter(|m| m.multiple().uses_points())?;
    let area = surface_area(obj.shape())?;
    let z_r = smallest_z_r(m, m.density_bound());
    let ratio = auto_spacing(obj.shape());
    let (points, auto) = match scene.settings.dipole_points {
        Some(n) => (n, false),
        None => (auto_points(area, z_r, ratio), true),
    };
    Some(PointDensity {
        points,
        auto,
        spacing: spacing(area, points),
        z_r,
        auto_spacing: ratio,
    })
}

/// The number of irradiance points of object `object` ([`point_density`]; 0 without).
pub fn point_count(scene: &Scene, object: usize) -> u32 {
    point_density(scene, object).map_or(0, |d| d.points)
}

#[cfg(test)]
#[path = "dipole_density_tests.rs"]
mod tests;
