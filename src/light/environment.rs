//! The environment light: radiance arriving from infinitely far away in every direction, a
//! constant colour or a latitude-longitude HDR map, importance sampled by the map's luminance
//! times the solid-angle factor. World space; radiance in W/(sr scene unit^2) per channel.
//!
//! **Lat-long convention** (the map's own frame, before `rotation`): +Y is up (the camera's
//! default `up`). Texel `(i, j)` (column `i` of `width`, row `j` of `height`, row 0 the top of
//! the image) covers `u` in `[i / width, (i + 1) / width)` and `v` in `[j / height, (j + 1) /
//! height)` with its centre at `((i + 0.5) / width, (j + 0.5) / height)`. A direction
//! `d = (x, y, z)` maps to `v = acos(y) / pi` (`v = 0` the zenith +Y, `v = 1` the nadir -Y) and
//! `u = 0.5 + atan2(x, -z) / (2 pi)`: the image's centre column `u = 0.5` looks along -Z (what
//! a camera at +Z looking at the origin sees behind the scene), `u = 0.75` along +X, `u =
//! 0.25` along -X and the left and right edges along +Z. Seen from inside, as a camera sees
//! it, the image is not mirrored. Inverse: `theta = pi v`, `phi = 2 pi (u - 0.5)`, `d =
//! (sin theta sin phi, cos theta, -sin theta cos phi)`. Radiance is the bilinear
//! interpolation between texel centres, wrapping around in `u` and clamped to the first and
//! last rows in `v`. `rotation` (degrees) turns the whole environment about the world +Y axis,
//! counter-clockwise seen from above (right-handed): the map's -Z column then lies along
//! `R_y(rotation) (-Z)`, so +90 degrees brings it to -X.
//!
//! **Sampling** (pbrt-v4's `ImageInfiniteLight`, pbrt 4th ed. section 12.5.2): a
//! [`Distribution2D`] over the texels of `f_ij = Y_ij sin(theta_j)`, where `Y_ij` is the
//! luminance (Rec. 709 weights) of the map averaged over the texel's area under the bilinear
//! lookup (exactly: separable weights 1/8, 3/4, 1/8 over the texel and its neighbours) and
//! `theta_j` the row centre's polar angle. Sampling `(u, v)` with density `p(u, v)` and mapping
//! it to a direction gives the solid-angle density `p(u, v) / (2 pi^2 sin theta)` (the
//! Jacobian of the lat-long map is `2 pi^2 sin theta`). A texel is sampled exactly when the
//! radiance anywhere in its area is non-zero: a texel of zero luminance next to a bright one
//! still emits there (the bilinear lookup) and is reachable; one whose whole area is black
//! emits nothing and is never sampled, as in pbrt, so the estimator stays unbiased. A map that
//! is black everywhere, and the constant environment, sample the sphere uniformly (`1 / (4
//! pi)`).

use std::f32::consts::PI;

use glam::{Mat3, Vec2, Vec3};
use xxhash_rust::xxh3::Xxh3;

use super::distribution2d::Distribution2D;
use crate::spectrum::Rgb;

/// Rec. 709 / sRGB luminance weights of linear RGB.
pub const LUMINANCE: Rgb = Rgb::new(0.2126, 0.7152, 0.0722);

/// The environment's radiance: constant or a lat-long map.
#[derive(Clone)]
enum Radiance {
    /// The same radiance from every direction.
    Constant(Rgb),
    /// A lat-long map (see the module docs for the convention).
    Map(LatLong),
}

/// A lat-long radiance map with its sampling distribution.
#[derive(Clone)]
struct LatLong {
    width: usize,
    height: usize,
    /// Row-major, row 0 the top (the zenith), scale already applied.
    texels: Vec<Rgb>,
    distribution: Distribution2D,
}

/// An environment light: radiance from infinitely far away, by direction.
#[derive(Clone)]
pub struct Environment {
    radiance: Radiance,
    /// The rotation about +Y, degrees (as given).
    rotation_deg: f32,
    world_from_env: Mat3,
    env_from_world: Mat3,
    /// A hash of everything that determines the radiance by direction.
    content_hash: u64,
}

impl std::fmt::Debug for Environment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut s = f.debug_struct("Environment");
        match &self.radiance {
            Radiance::Constant(l) => s.field("radiance", l),
            Radiance::Map(m) => s.field("map", &(m.width, m.height)),
        };
        s.field("rotation_deg", &self.rotation_deg)
            .field("content_hash", &format_args!("{:016x}", self.content_hash))
            .finish()
    }
}

/// What one sample of the environment gives: the direction, its radiance and the solid-angle
/// density it was drawn with.
#[derive(Clone, Copy, Debug)]
pub struct EnvironmentSample {
    /// Unit direction toward the environment, world space.
    pub wi: Vec3,
    /// Radiance arriving along `-wi`, W/(sr scene unit^2).
    pub radiance: Rgb,
    /// Solid-angle density of `wi`, 1/sr (> 0).
    pub pdf: f32,
    /// The texel `(column, row)` the sample was drawn in (`(0, 0)` for a constant one).
    pub texel: (usize, usize),
}

/// The map-frame direction of lat-long coordinates `(u, v)`.
pub fn direction_of(uv: Vec2) -> Vec3 {
    let theta = PI * uv.y;
    let phi = 2.0 * PI * (uv.x - 0.5);
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new(st * sp, ct, -st * cp)
}

/// The lat-long coordinates `(u, v)` in `[0, 1)` x `[0, 1]` of the map-frame unit direction `d`.
pub fn uv_of(d: Vec3) -> Vec2 {
    let mut u = 0.5 + d.x.atan2(-d.z) * (0.5 / PI);
    if u >= 1.0 {
        u -= 1.0;
    }
    if u < 0.0 {
        u += 1.0;
    }
    // atan2 rather than acos(y): acos loses the angle's digits near the poles.
    let v = Vec2::new(d.x, d.z).length().atan2(d.y) / PI;
    Vec2::new(u.min(f32::from_bits(1.0f32.to_bits() - 1)), v)
}

fn hasher(kind: &str, rotation_deg: f32) -> Xxh3 {
    let mut h = Xxh3::new();
    h.update(kind.as_bytes());
    h.update(&rotation_deg.to_le_bytes());
    h
}

fn rotation(rotation_deg: f32) -> (Mat3, Mat3) {
    let r = Mat3::from_rotation_y(rotation_deg.to_radians());
    (r, r.transpose())
}

impl Environment {
    /// A constant environment of radiance `radiance` (finite, >= 0).
    pub fn constant(radiance: Rgb) -> Self {
        let mut h = hasher("constant", 0.0);
        h.update(bytemuck::cast_slice(&radiance.to_array()));
        Environment {
            radiance: Radiance::Constant(radiance),
            rotation_deg: 0.0,
            world_from_env: Mat3::IDENTITY,
            env_from_world: Mat3::IDENTITY,
            content_hash: h.digest(),
        }
    }

    /// A lat-long map of `width x height` texels (row-major, row 0 the top; finite, >= 0),
    /// each multiplied by `scale` (finite, >= 0), turned by `rotation_deg` about +Y.
    pub fn map(width: usize, height: usize, texels: Vec<Rgb>, scale: f32, rotation_deg: f32) -> Self {
        assert!(
            width > 0 && height > 0 && texels.len() == width * height,
            "a map of width x height texels"
        );
        let texels: Vec<Rgb> = texels.into_iter().map(|t| t * scale).collect();
        let mut h = hasher("map", rotation_deg);
        h.update(&(width as u64).to_le_bytes());
        h.update(&(height as u64).to_le_bytes());
        for t in &texels {
            h.update(bytemuck::cast_slice(&t.to_array()));
        }
        let distribution = Distribution2D::new(&sampling_function(width, height, &texels), width);
        let (world_from_env, env_from_world) = rotation(rotation_deg);
        Environment {
            radiance: Radiance::Map(LatLong {
                width,
                height,
                texels,
                distribution,
            }),
            rotation_deg,
            world_from_env,
            env_from_world,
            content_hash: h.digest(),
        }
    }

    /// The rotation about +Y, degrees.
    pub fn rotation_deg(&self) -> f32 {
        self.rotation_deg
    }

    /// The map's size in texels, `None` for a constant environment.
    pub fn map_size(&self) -> Option<(usize, usize)> {
        match &self.radiance {
            Radiance::Constant(_) => None,
            Radiance::Map(m) => Some((m.width, m.height)),
        }
    }

    /// The constant radiance, `None` for a map.
    pub fn constant_radiance(&self) -> Option<Rgb> {
        match self.radiance {
            Radiance::Constant(l) => Some(l),
            Radiance::Map(_) => None,
        }
    }

    /// A hash of everything that determines the radiance by direction (the map's texels after
    /// scale, its size, the rotation): what a light-cache key needs.
    pub fn content_hash(&self) -> u64 {
        self.content_hash
    }

    /// The mean radiance over the sphere (solid-angle weighted), per channel.
    pub fn mean_radiance(&self) -> Rgb {
        match &self.radiance {
            Radiance::Constant(l) => *l,
            Radiance::Map(m) => {
                // Rows weighted by their exact solid angle, texels as stored (nearest).
                let mut sum = Rgb::ZERO;
                for j in 0..m.height {
                    let (t0, t1) = (PI * j as f32 / m.height as f32, PI * (j + 1) as f32 / m.height as f32);
                    let w = (t0.cos() - t1.cos()) * 0.5 / m.width as f32;
                    for i in 0..m.width {
                        sum += m.texels[j * m.width + i] * w;
                    }
                }
                sum
            }
        }
    }

    /// Radiance arriving from world direction `wi` (unit, pointing away from the receiver).
    #[inline]
    pub fn radiance(&self, wi: Vec3) -> Rgb {
        match &self.radiance {
            Radiance::Constant(l) => *l,
            Radiance::Map(m) => m.lookup(uv_of(self.env_from_world * wi)),
        }
    }

    /// A direction drawn with sample `s` in `[0, 1)^2`; `None` only at the poles of a map
    /// (where the lat-long density is infinite; never for sample values inside a row).
    pub fn sample(&self, s: Vec2) -> Option<EnvironmentSample> {
        match &self.radiance {
            Radiance::Constant(l) => {
                let z = 1.0 - 2.0 * s.x;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let phi = 2.0 * PI * s.y;
                Some(EnvironmentSample {
                    wi: Vec3::new(r * phi.cos(), z, r * phi.sin()),
                    radiance: *l,
                    pdf: 1.0 / (4.0 * PI),
                    texel: (0, 0),
                })
            }
            Radiance::Map(m) => {
                let (uv, p, texel) = m.distribution.sample(s);
                let sin_theta = (PI * uv.y).sin();
                if p <= 0.0 || sin_theta <= 0.0 {
                    return None;
                }
                let wi = (self.world_from_env * direction_of(uv)).normalize();
                Some(EnvironmentSample {
                    wi,
                    radiance: m.lookup(uv),
                    pdf: p / (2.0 * PI * PI * sin_theta),
                    texel,
                })
            }
        }
    }

    /// The solid-angle density of [`Self::sample`] for world direction `wi` (unit).
    pub fn pdf(&self, wi: Vec3) -> f32 {
        match &self.radiance {
            Radiance::Constant(_) => 1.0 / (4.0 * PI),
            Radiance::Map(m) => {
                let d = self.env_from_world * wi;
                let uv = uv_of(d);
                let sin_theta = Vec2::new(d.x, d.z).length();
                if sin_theta <= 0.0 {
                    return 0.0;
                }
                m.distribution.pdf(uv) / (2.0 * PI * PI * sin_theta)
            }
        }
    }
}

impl LatLong {
    /// Bilinear radiance at `(u, v)`: wrapping in `u`, clamped in `v`.
    #[inline]
    fn lookup(&self, uv: Vec2) -> Rgb {
        let x = uv.x * self.width as f32 - 0.5;
        let y = uv.y * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let w = self.width as i64;
        let h = self.height as i64 - 1;
        let i0 = (x0 as i64).rem_euclid(w) as usize;
        let i1 = (x0 as i64 + 1).rem_euclid(w) as usize;
        let j0 = (y0 as i64).clamp(0, h) as usize;
        let j1 = (y0 as i64 + 1).clamp(0, h) as usize;
        let t = |i: usize, j: usize| self.texels[j * self.width + i];
        let top = t(i0, j0) * (1.0 - fx) + t(i1, j0) * fx;
        let bottom = t(i0, j1) * (1.0 - fx) + t(i1, j1) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}

/// The sampling function of a map: per texel, the luminance averaged over its area under the
/// bilinear lookup (weights 1/8, 3/4, 1/8 along each axis, wrapping in `u`, clamped in `v`)
/// times the sine of its row centre's polar angle.
pub fn sampling_function(width: usize, height: usize, texels: &[Rgb]) -> Vec<f32> {
    const W: [f32; 3] = [0.125, 0.75, 0.125];
    let lum: Vec<f32> = texels.iter().map(|t| t.dot(LUMINANCE)).collect();
    let mut f = vec![0.0f32; width * height];
    for j in 0..height {
        let sin_theta = (PI * (j as f32 + 0.5) / height as f32).sin();
        for i in 0..width {
            let mut acc = 0.0f32;
            for (b, wb) in W.iter().enumerate() {
                let jj = (j as i64 + b as i64 - 1).clamp(0, height as i64 - 1) as usize;
                for (a, wa) in W.iter().enumerate() {
                    let ii = (i as i64 + a as i64 - 1).rem_euclid(width as i64) as usize;
                    acc += wa * wb * lum[jj * width + ii];
                }
            }
            f[j * width + i] = acc * sin_theta;
        }
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 16 x 8 map: a dark lower half, a bright "sun" texel, a gradient elsewhere.
    fn sun_map() -> (usize, usize, Vec<Rgb>) {
        let (w, h) = (16, 8);
        let mut t = Vec::with_capacity(w * h);
        for j in 0..h {
            for i in 0..w {
                t.push(if j >= h / 2 {
                    Rgb::ZERO
                } else {
                    Rgb::new(0.2 + 0.05 * i as f32, 0.3, 0.5 + 0.1 * j as f32)
                });
            }
        }
        t[w + 5] = Rgb::new(400.0, 380.0, 300.0);
        (w, h, t)
    }

    /// `n` Fibonacci-lattice directions, each standing for `4 pi / n` sr.
    fn fibonacci(n: usize) -> impl Iterator<Item = Vec3> {
        let golden = (1.0 + 5f64.sqrt()) / 2.0;
        (0..n).map(move |k| {
            // About the X axis, so the lattice's rings do not line up with the map's rows.
            let x = 1.0 - (2.0 * k as f64 + 1.0) / n as f64;
            let r = (1.0 - x * x).sqrt();
            let phi = 2.0 * std::f64::consts::PI * k as f64 / golden;
            Vec3::new(x as f32, (r * phi.cos()) as f32, (r * phi.sin()) as f32)
        })
    }

    #[test]
    fn the_sampling_density_integrates_to_one_over_the_sphere() {
        let (w, h, t) = sun_map();
        let n = 400_000;
        for env in [
            Environment::map(w, h, t.clone(), 1.0, 0.0),
            Environment::map(w, h, t, 3.0, 37.0),
            Environment::map(1, 1, vec![Rgb::new(1.0, 2.0, 3.0)], 1.0, 0.0),
            Environment::map(3, 2, vec![Rgb::ZERO; 6], 1.0, 0.0),
            Environment::constant(Rgb::ONE),
        ] {
            let sum: f64 = fibonacci(n).map(|d| env.pdf(d) as f64).sum();
            let integral = sum * 4.0 * std::f64::consts::PI / n as f64;
            assert!((integral - 1.0).abs() < 0.01, "{env:?}: {integral}");
        }
    }

    /// The chi-square quantile of `dof` degrees of freedom at upper-tail probability `alpha`
    /// (Wilson-Hilferty: within 1 % of the exact quantile from ~30 degrees of freedom), for
    /// `z` the standard normal quantile of `alpha`.
    fn chi2_quantile(dof: f64, z: f64) -> f64 {
        let a = 2.0 / (9.0 * dof);
        dof * (1.0 - a + z * a.sqrt()).powi(3)
    }

    #[test]
    fn samples_follow_the_maps_luminance_times_sin_theta() {
        // Expected counts come from the map through the public lookup alone: per texel, the
        // luminance of `radiance` integrated over the texel's (u, v) area by a 16 x 16
        // midpoint rule, times the sine of the row centre's polar angle (module docs).
        let (w, h, t) = sun_map();
        let env = Environment::map(w, h, t, 1.0, 25.0);
        let rot = Mat3::from_rotation_y(25f32.to_radians());
        let q = 16;
        let mut expected = vec![0.0f64; w * h];
        for j in 0..h {
            let sin_theta = (PI * (j as f32 + 0.5) / h as f32).sin() as f64;
            for i in 0..w {
                let mut acc = 0.0f64;
                for a in 0..q {
                    for b in 0..q {
                        let uv = Vec2::new(
                            (i as f32 + (a as f32 + 0.5) / q as f32) / w as f32,
                            (j as f32 + (b as f32 + 0.5) / q as f32) / h as f32,
                        );
                        acc += env.radiance(rot * direction_of(uv)).dot(LUMINANCE) as f64;
                    }
                }
                expected[j * w + i] = acc * sin_theta;
            }
        }
        let total: f64 = expected.iter().sum();
        let n = 500_000usize;
        let mut observed = vec![0u64; w * h];
        let mut rng = crate::sampling::Pcg32::new(7, 3);
        for _ in 0..n {
            let s = env.sample(rng.next_vec2()).expect("a sample inside a row");
            // The direction lies in the texel the sample chose, and pdf() agrees with sample().
            let uv = uv_of(rot.transpose() * s.wi);
            let (i, j) = (
                ((uv.x * w as f32) as usize).min(w - 1),
                ((uv.y * h as f32) as usize).min(h - 1),
            );
            let near_edge = [uv.x * w as f32, uv.y * h as f32]
                .iter()
                .any(|c| (c - c.round()).abs() < 1e-3);
            assert!(
                near_edge || (i, j) == s.texel,
                "{uv} in {:?}, chose {:?}",
                (i, j),
                s.texel
            );
            if !near_edge {
                assert!(
                    (env.pdf(s.wi) - s.pdf).abs() <= 1e-3 * s.pdf,
                    "{} vs {}",
                    env.pdf(s.wi),
                    s.pdf
                );
            }
            // The estimator's radiance is the lookup's in that direction.
            assert!((s.radiance - env.radiance(s.wi)).length() <= 1e-3 * (1.0 + s.radiance.length()));
            observed[s.texel.1 * w + s.texel.0] += 1;
        }
        // Texels that emit nothing are never chosen; the rest are pooled into cells of
        // expected count >= 5 (in texel order) before the chi-square statistic.
        let mut chi2 = 0.0f64;
        let mut cells = 0usize;
        let (mut e_pool, mut o_pool) = (0.0f64, 0.0f64);
        for k in 0..w * h {
            let e = expected[k] / total * n as f64;
            if expected[k] == 0.0 {
                assert_eq!(observed[k], 0, "texel {k} emits nothing but was sampled");
                continue;
            }
            e_pool += e;
            o_pool += observed[k] as f64;
            if e_pool >= 5.0 {
                chi2 += (o_pool - e_pool).powi(2) / e_pool;
                cells += 1;
                (e_pool, o_pool) = (0.0, 0.0);
            }
        }
        assert!(cells > 60, "{cells} cells");
        // Reject at p < 1e-3 (z = 3.09): the samples are deterministic (a fixed seed), so the
        // test cannot flake; a density off by 2 % in one half of the map fails it.
        let limit = chi2_quantile((cells - 1) as f64, 3.09);
        assert!(chi2 < limit, "chi2 {chi2} over {cells} cells, limit {limit}");
        // The sun texel alone holds most of the light: its share is as expected.
        let sun = w + 5;
        let share = observed[sun] as f64 / n as f64;
        assert!((share - expected[sun] / total).abs() < 0.01, "{share}");
        assert!(share > 0.5);
    }

    #[test]
    fn the_constant_environment_samples_the_sphere_uniformly() {
        let env = Environment::constant(Rgb::new(1.0, 2.0, 3.0));
        let mut rng = crate::sampling::Pcg32::new(1, 1);
        let mut mean = Vec3::ZERO;
        for _ in 0..20_000 {
            let s = env.sample(rng.next_vec2()).unwrap();
            assert!((s.wi.length() - 1.0).abs() < 1e-5);
            assert_eq!(s.radiance, Rgb::new(1.0, 2.0, 3.0));
            assert!((s.pdf - 0.25 / PI).abs() < 1e-7 && env.pdf(s.wi) == s.pdf);
            mean += s.wi;
        }
        assert!((mean / 20_000.0).length() < 0.02);
    }

    #[test]
    fn directions_and_lat_long_coordinates_invert_each_other() {
        assert!((direction_of(Vec2::new(0.5, 0.5)) - Vec3::NEG_Z).length() < 1e-6);
        assert!((direction_of(Vec2::new(0.75, 0.5)) - Vec3::X).length() < 1e-6);
        assert!((direction_of(Vec2::new(0.25, 0.5)) - Vec3::NEG_X).length() < 1e-6);
        assert!((direction_of(Vec2::new(0.3, 0.0)) - Vec3::Y).length() < 1e-6);
        for k in 0..200 {
            let uv = Vec2::new((k as f32 * 0.618_034).fract(), 0.01 + 0.98 * (k as f32 / 200.0));
            let back = uv_of(direction_of(uv));
            assert!((back - uv).length() < 1e-4, "{uv} -> {back}");
        }
    }

    #[test]
    fn the_bilinear_lookup_returns_texels_at_their_centres_and_wraps_in_u() {
        let (w, h, t) = sun_map();
        let env = Environment::map(w, h, t.clone(), 2.0, 0.0);
        let Radiance::Map(m) = &env.radiance else {
            unreachable!()
        };
        for (i, j) in [(5, 1), (0, 0), (15, 3), (7, 6)] {
            let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            assert!((m.lookup(uv) - t[j * w + i] * 2.0).length() < 1e-4);
        }
        // Halfway between the last and the first column.
        let l = m.lookup(Vec2::new(0.0, 0.5 / h as f32));
        assert!((l - (t[0] + t[w - 1])).length() < 1e-4);
    }

    #[test]
    fn rotation_turns_the_map_about_up() {
        let (w, h, t) = sun_map();
        let a = Environment::map(w, h, t.clone(), 1.0, 0.0);
        let b = Environment::map(w, h, t, 1.0, 90.0);
        for k in 0..100 {
            let d = direction_of(Vec2::new((k as f32 * 0.618_034).fract(), 0.05 + 0.9 * k as f32 / 100.0));
            let rd = Mat3::from_rotation_y(90f32.to_radians()) * d;
            assert!((a.radiance(d) - b.radiance(rd)).length() < 1e-3 * (1.0 + a.radiance(d).length()));
            assert!((a.pdf(d) - b.pdf(rd)).abs() < 1e-3 * a.pdf(d).max(1e-3));
        }
        // The map's centre column (-Z) now lies along -X.
        let centre = Environment::map(3, 1, vec![Rgb::ZERO, Rgb::ONE, Rgb::ZERO], 1.0, 90.0);
        assert!((centre.radiance(Vec3::NEG_X) - Rgb::ONE).length() < 1e-5);
    }
}
