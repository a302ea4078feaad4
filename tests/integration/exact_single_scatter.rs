//! The exact single-scattering image of an index-matched sphere lit by point lights: the
//! reference of the sampling tests (`sampling.rs`), and of `examples/sampling_convergence.rs`
//! (which includes this file by path), computed here, independently of the renderer's
//! estimators.
//!
//! With `eta = 1` there is no refraction and no Fresnel, so the radiance along a camera ray
//! that crosses the sphere (centre `c`, radius `R`, world space) over `[t_0, t_1]` is
//!
//! `L = integral_t0^t1 T(t_0, t) sigma_s d(x) sum_l p(-w, w_l) I_l / r_l^2 T(x, x_l) dt`
//!
//! with `T` the transmittance `exp(-sigma_t integral d)` along the view ray and along the
//! straight segment from `x` to where it leaves the sphere toward light `l` (to the light
//! itself when the light is inside), `p` the HG phase function. Every integral is composite
//! Gauss-Legendre (8 nodes per panel) in f64: the view integral is split at each light's
//! closest approach (where `1 / r^2` peaks) and each piece into `panels` panels; optical
//! depths of a constant density are exact; of any other density, composite Gauss-Legendre
//! along shadow rays and a fine trapezoid table along the view ray (64 steps per depth panel).
//! A pixel's value is the mean over a regular grid of `grid x grid` sub-pixel positions (the
//! box filter), `edge_grid x edge_grid` for pixels the sphere's silhouette crosses (any
//! position of the coarse grid missing the sphere while another hits it).

#![allow(dead_code)]

use glam::{DVec3, Vec2};
use translucent::camera::Camera;
use translucent::medium::phase::hg;
pub use translucent::quadrature::gauss_legendre;

/// The medium's density, object space (relative to the centre).
pub enum Density<'a> {
    /// A constant density.
    Constant(f64),
    /// Any density, integrated numerically.
    Field(&'a (dyn Fn(DVec3) -> f64 + Sync)),
}

impl Density<'_> {
    fn at(&self, p: DVec3) -> f64 {
        match self {
            Density::Constant(d) => *d,
            Density::Field(f) => f(p),
        }
    }

    /// `integral_0^len d(p + s w) ds`.
    fn integral(&self, p: DVec3, w: DVec3, len: f64, panels: u32) -> f64 {
        match self {
            Density::Constant(d) => d * len,
            Density::Field(f) => gauss_legendre(0.0, len, panels, |s| f(p + w * s)),
        }
    }
}

/// The sphere, its medium (grey coefficients) and its point lights.
pub struct ExactSphere<'a> {
    /// Centre, world space.
    pub centre: DVec3,
    /// Radius, scene units.
    pub radius: f64,
    /// Scattering coefficient at density 1, inverse scene units.
    pub sigma_s: f64,
    /// Extinction coefficient at density 1.
    pub sigma_t: f64,
    /// HG asymmetry.
    pub g: f32,
    /// The density.
    pub density: Density<'a>,
    /// Point lights: position (world space) and intensity (W/sr).
    pub lights: Vec<(DVec3, f64)>,
    /// Panels per piece of the view integral.
    pub panels: u32,
    /// Panels of an optical-depth integral of a non-constant density.
    pub depth_panels: u32,
}

impl ExactSphere<'_> {
    /// `(t_0, t_1)` where the ray `o + t w` (unit `w`) crosses the sphere, if it does ahead.
    fn chord(&self, o: DVec3, w: DVec3) -> Option<(f64, f64)> {
        let oc = o - self.centre;
        let b = oc.dot(w);
        let disc = b * b - (oc.length_squared() - self.radius * self.radius);
        if disc <= 0.0 {
            return None;
        }
        let q = disc.sqrt();
        let (t0, t1) = ((-b - q).max(0.0), -b + q);
        (t1 > t0).then_some((t0, t1))
    }

    /// Single-scattered radiance along the ray from `o` along unit `w`; 0 when it misses.
    pub fn radiance(&self, o: DVec3, w: DVec3) -> f64 {
        let Some((t0, t1)) = self.chord(o, w) else { return 0.0 };
        let mut cuts = vec![t0, t1];
        for (p, _) in &self.lights {
            let t = (*p - o).dot(w);
            if t > t0 && t < t1 {
                cuts.push(t);
            }
        }
        cuts.sort_by(f64::total_cmp);
        let entry = o + w * t0;
        // The view optical depth of a non-constant density: a table of the trapezoid integral
        // over 64 steps per depth panel (interpolated linearly), instead of one integral per
        // node from the entry.
        let table: Vec<f64> = match &self.density {
            Density::Constant(_) => Vec::new(),
            Density::Field(f) => {
                let n = 64 * self.depth_panels as usize;
                let h = (t1 - t0) / n as f64;
                let mut acc = vec![0.0; n + 1];
                let mut prev = f(entry - self.centre);
                for i in 1..=n {
                    let d = f(entry + w * (i as f64 * h) - self.centre);
                    acc[i] = acc[i - 1] + 0.5 * (prev + d) * h;
                    prev = d;
                }
                acc
            }
        };
        let tau_view_at = |t: f64| -> f64 {
            if table.is_empty() {
                return self.density.integral(entry - self.centre, w, t - t0, 1);
            }
            let n = table.len() - 1;
            let x = ((t - t0) / (t1 - t0) * n as f64).clamp(0.0, n as f64);
            let i = (x as usize).min(n - 1);
            table[i] + (table[i + 1] - table[i]) * (x - i as f64)
        };
        let mut sum = 0.0;
        for piece in cuts.windows(2) {
            sum += gauss_legendre(piece[0], piece[1], self.panels, |t| {
                let x = o + w * t;
                let local = x - self.centre;
                let d = self.density.at(local);
                if d <= 0.0 {
                    return 0.0;
                }
                let tau_view = tau_view_at(t);
                let mut light = 0.0;
                for &(p, intensity) in &self.lights {
                    let v = p - x;
                    let dist = v.length();
                    let wi = v / dist;
                    let b = local.dot(wi);
                    let exit = -b
                        + (b * b - (local.length_squared() - self.radius * self.radius))
                            .max(0.0)
                            .sqrt();
                    let inside = exit.min(dist);
                    let tau = self.density.integral(local, wi, inside, self.depth_panels);
                    let phase = hg((-w).dot(wi) as f32, self.g) as f64;
                    light += phase * intensity / (dist * dist) * (-self.sigma_t * tau).exp();
                }
                (-self.sigma_t * tau_view).exp() * self.sigma_s * d * light
            });
        }
        sum
    }

    /// The box-filtered value of every pixel of `camera`'s image, row by row, and whether the
    /// silhouette crosses it.
    pub fn image(&self, camera: &Camera, grid: u32, edge_grid: u32) -> Vec<(f64, bool)> {
        let mut out = Vec::with_capacity((camera.width * camera.height) as usize);
        for y in 0..camera.height {
            for x in 0..camera.width {
                out.push(self.pixel(camera, x, y, grid, edge_grid));
            }
        }
        out
    }

    /// One pixel's value and whether the silhouette crosses it.
    pub fn pixel(&self, camera: &Camera, x: u32, y: u32, grid: u32, edge_grid: u32) -> (f64, bool) {
        let mean = |n: u32| {
            let (mut sum, mut hits) = (0.0, 0u32);
            for j in 0..n {
                for i in 0..n {
                    let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                    let ray = camera.ray(x, y, u);
                    let (o, w) = (ray.o.as_dvec3(), ray.d.as_dvec3().normalize());
                    hits += self.chord(o, w).is_some() as u32;
                    sum += self.radiance(o, w);
                }
            }
            (sum / (n * n) as f64, hits)
        };
        let (value, hits) = mean(grid);
        if hits == 0 || hits == grid * grid {
            (value, false)
        } else {
            (mean(edge_grid).0, true)
        }
    }
}

#[test]
fn exact_reference_is_converged_and_its_two_density_paths_agree() {
    // A chord through the centre of a constant sphere, light far behind the camera: the
    // integrand is nearly exp(-2 sigma_t t) with a slowly varying 1 / r^2; halving the panels
    // changes the result by less than 1e-6 relative (the phase function is f32), and a constant
    // density gives the same as
    // the numeric path.
    let field = |_: DVec3| 0.7;
    let mk = |density, panels| ExactSphere {
        centre: DVec3::ZERO,
        radius: 1.0,
        sigma_s: 1.5,
        sigma_t: 1.8,
        g: 0.3,
        density,
        lights: vec![(DVec3::new(0.3, 0.2, 1.1), 0.05), (DVec3::new(-2.0, 2.0, 3.0), 10.0)],
        panels,
        depth_panels: 8,
    };
    let (o, w) = (DVec3::new(0.0, 0.1, 4.0), DVec3::new(0.05, 0.0, -1.0).normalize());
    let coarse = mk(Density::Constant(0.7), 24).radiance(o, w);
    let fine = mk(Density::Constant(0.7), 48).radiance(o, w);
    let numeric = mk(Density::Field(&field), 24).radiance(o, w);
    assert!(coarse > 0.0);
    assert!(((coarse - fine) / fine).abs() < 1e-6, "{coarse} vs {fine}");
    assert!(((numeric - coarse) / coarse).abs() < 1e-6, "{numeric} vs {coarse}");
}
