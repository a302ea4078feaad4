//! The cloud's construction in three steps (Jensen and Buhler 2002, section 3.1, as
//! [`super::dipole_points`] describes it): where the irradiance samples sit on each dipole-lit
//! object ([`cloud_samples`]: a spherical Fibonacci lattice on a sphere, rotated by a rotation
//! drawn from the scene seed; area-weighted points on a mesh), the power transmitted into the
//! medium at each ([`point_powers`], the expensive step: shadow rays to every light), and the
//! cloud over them ([`assemble`]: the octree, per-light octrees for light groups, the
//! profiles). The steps are apart so the prepare stage can keep step 2's result on disk
//! ([`crate::prepare::dipole_cache`]) and redo only steps 1 and 3, which trace no ray.
//! World space; areas in squared scene units; powers in watts (irradiance times area).

use std::f32::consts::PI;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use glam::{Mat3, Vec3};
use rayon::prelude::*;

use super::context::Context;
use super::dipole_points::{homogeneous_profiles, transmitted_irradiance_each, DipoleCloud, LocalCoefficients};
use super::octree::{LightPowers, Octree, SamplePoint};
use crate::field::{ColourField, DensityField};
use crate::geometry::Shape;
use crate::sampling::{mix64, Pcg32};
use crate::scene::Scene;
use crate::spectrum::Rgb;
use crate::stats::Stats;

/// `n` unit vectors evenly spread over the sphere (spherical Fibonacci lattice), each the
/// centre of an equal-area cell.
///
/// The angles `i * golden` and the heights are computed in f64 and reduced to `[0, 2 pi)`
/// before rounding: in f32, the angle of point 50,000 (about 1.2e5 radians) is only good to
/// 0.008 radians, half the lattice's spacing at 50,000 points, so the lattice came out
/// irregular, and the cloud's sum with it (0.5 to 1.2 % error at any density where an exact
/// lattice gives 0.1 %, `dipole_density`'s table).
pub fn fibonacci_directions(n: u32) -> impl Iterator<Item = Vec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n).map(move |i| {
        let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = (golden * i as f64).rem_euclid(std::f64::consts::TAU);
        Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32)
    })
}

/// A rotation drawn uniformly from `rng` (Arvo 1992's method via a random unit quaternion).
fn random_rotation(rng: &mut Pcg32) -> Mat3 {
    let (u1, u2, u3) = (rng.next_f32(), rng.next_f32(), rng.next_f32());
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let q = glam::Quat::from_xyzw(
        a * (2.0 * PI * u2).sin(),
        a * (2.0 * PI * u2).cos(),
        b * (2.0 * PI * u3).sin(),
        b * (2.0 * PI * u3).cos(),
    );
    Mat3::from_quat(q.normalize())
}

/// Irradiance sample points computed in this process so far: a timing-free check that a
/// command (`translucent info`) does no irradiance work.
static POINTS_COMPUTED: AtomicU64 = AtomicU64::new(0);

/// The number of irradiance sample points [`build_clouds`] has computed in this process.
pub fn points_computed() -> u64 {
    POINTS_COMPUTED.load(Ordering::Relaxed)
}

/// Builds the irradiance cloud of every dipole-lit object; `None` for the others: the three
/// steps below, with nothing cached ([`crate::prepare::dipole_cache`] keeps the powers on disk).
pub fn build_clouds(scene: &Scene) -> Vec<Option<Arc<DipoleCloud>>> {
    (0..scene.objects().len())
        .map(|i| {
            let samples = cloud_samples(scene, i)?;
            let powers = point_powers(scene, &samples);
            Some(Arc::new(assemble(scene, &samples, powers)))
        })
        .collect()
}

/// One irradiance sample point on an object's surface (world space).
#[derive(Clone, Copy, Debug)]
struct SurfacePoint {
    p: Vec3,
    /// Outward geometric normal.
    n: Vec3,
    /// Shading normal (on `n`'s side).
    ns: Vec3,
    /// The surface area it stands for.
    area: f32,
    /// Its position in the object's field space.
    q: Vec3,
}

/// Step 1: where a dipole-lit object's irradiance is sampled (cheap: no ray is traced). The
/// points follow from the object's shape and placement, its point count
/// ([`super::dipole_density::point_count`]) and the scene seed only.
#[derive(Clone, Debug)]
pub struct CloudSamples {
    object: usize,
    seed: u64,
    points: Vec<SurfacePoint>,
}

impl CloudSamples {
    /// The number of sample points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The area each point stands for, in point order.
    pub fn areas(&self) -> impl Iterator<Item = f32> + '_ {
        self.points.iter().map(|s| s.area)
    }
}

/// Step 2's result: per sample point, the power `E_i A_i` transmitted into the medium from
/// every light, and (where the render writes light groups) from each light alone.
#[derive(Clone, Debug, PartialEq)]
pub struct PointPowers {
    /// Per point, from all lights.
    pub total: Vec<Rgb>,
    /// Per point, `lights` values: each light's part (empty without light groups).
    pub per_light: Vec<Rgb>,
    /// Lights in `per_light` per point (0 without light groups).
    pub lights: usize,
}

/// Step 1 for object `object`: its sample points, or `None` when its material does not sum
/// irradiance points (no dipole or tabulated profile) or its shape cannot have them.
pub fn cloud_samples(scene: &Scene, object: usize) -> Option<CloudSamples> {
    let obj = &scene.objects()[object];
    let m = obj.medium()?;
    if !m.multiple().uses_points() {
        return None;
    }
    let n = super::dipole_density::point_count(scene, object);
    let seed = mix64(scene.settings.seed ^ mix64(object as u64 + 1));
    let points = match obj.shape() {
        Shape::Sphere(sphere) => {
            let rot = random_rotation(&mut Pcg32::new(seed, 0));
            let area = 4.0 * PI * sphere.radius * sphere.radius / n as f32;
            fibonacci_directions(n)
                .map(|d| {
                    let d = rot * d;
                    SurfacePoint {
                        p: sphere.centre + d * sphere.radius,
                        n: d,
                        ns: d,
                        area,
                        q: d * sphere.radius,
                    }
                })
                .collect()
        }
        Shape::Mesh(mesh) => {
            let frame = mesh.field_frame();
            mesh.surface_points(n)
                .iter()
                .map(|s| SurfacePoint {
                    p: s.p,
                    n: s.n,
                    ns: s.ns,
                    area: s.area,
                    q: frame.point(s.p),
                })
                .collect()
        }
        // Volumes (boxes) are refused with the dipole when the scene is built.
        Shape::Plane(_) | Shape::Cuboid(_) => return None,
    };
    Some(CloudSamples { object, seed, points })
}

/// Step 2: the transmitted irradiance at every sample point, times its area (the expensive
/// step: shadow rays from every point to every light through the rest of the scene). Each
/// point's shadow marches draw from a generator seeded by (scene seed, object, point), so the
/// powers are the same for any thread count.
pub fn point_powers(scene: &Scene, samples: &CloudSamples) -> PointPowers {
    let m = scene.objects()[samples.object]
        .medium()
        .expect("cloud_samples gives points only on translucent objects");
    POINTS_COMPUTED.fetch_add(samples.points.len() as u64, Ordering::Relaxed);
    let lights = if scene.settings.aovs.lights {
        scene.lights.len()
    } else {
        0
    };
    let each: Vec<(Rgb, Vec<Rgb>)> = samples
        .points
        .par_iter()
        .enumerate()
        .map(|(k, s)| {
            let mut rng = Pcg32::new(samples.seed, k as u64 + 1);
            let mut stats = Stats::default();
            let mut ctx = Context::new(scene, &mut rng, &mut stats);
            let mut per = vec![Rgb::ZERO; lights];
            let e = transmitted_irradiance_each(
                &mut ctx,
                s.p,
                s.n,
                s.ns,
                m.eta(),
                (lights > 0).then_some(per.as_mut_slice()),
            );
            (e * s.area, per.into_iter().map(|e| e * s.area).collect())
        })
        .collect();
    let mut powers = PointPowers {
        total: Vec::with_capacity(each.len()),
        per_light: Vec::with_capacity(each.len() * lights),
        lights,
    };
    for (e, per) in each {
        powers.total.push(e);
        powers.per_light.extend(per);
    }
    powers
}

/// Step 3: the cloud of `samples` with their `powers` (step 2's, computed now or read from a
/// cache): the octree over the points, one per light where light groups are written, and
/// the profiles of the medium's coefficients (from its fields at the points).
pub fn assemble(scene: &Scene, samples: &CloudSamples, powers: PointPowers) -> DipoleCloud {
    let obj = &scene.objects()[samples.object];
    let m = obj
        .medium()
        .expect("cloud_samples gives points only on translucent objects");
    // The density and colour at each point, for the mean coefficients.
    let fields: Vec<(f32, Rgb)> = samples
        .points
        .iter()
        .map(|s| (m.density().eval(s.q), m.colour().eval(s.q)))
        .collect();
    let (dipole, tabulated, burley) = homogeneous_profiles(m, &fields);
    let constant = matches!(m.density(), DensityField::Constant(_)) && matches!(m.colour(), ColourField::Constant(_));
    let local = (!constant).then(|| LocalCoefficients::new(m.clone(), obj.shape().field_frame()));
    let point = |k: usize, power: Rgb| {
        let s = &samples.points[k];
        SamplePoint {
            p: s.p,
            area: s.area,
            power,
        }
    };
    let octree = Octree::new(powers.total.iter().enumerate().map(|(k, &e)| point(k, e)).collect());
    let per_light = if powers.lights > 0 {
        let trees: Vec<Octree> = (0..powers.lights)
            .map(|l| {
                Octree::new(
                    (0..samples.points.len())
                        .map(|k| point(k, powers.per_light[k * powers.lights + l]))
                        .collect(),
                )
            })
            .collect();
        octree.light_powers(&trees)
    } else {
        LightPowers::default()
    };
    let mean_area = samples.points.iter().map(|s| s.area as f64).sum::<f64>() / samples.points.len().max(1) as f64;
    let tabulated_sum = tabulated.as_ref().map(|t| t.disc_averaged(mean_area as f32));
    let burley = burley.map(|b| b.disc_averaged(mean_area as f32));
    DipoleCloud {
        dipole,
        tabulated,
        tabulated_sum,
        burley,
        octree,
        epsilon: scene.settings.dipole_epsilon,
        per_light,
        local,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fibonacci_points_are_unit_and_evenly_spread() {
        let n = 2000;
        let dirs: Vec<Vec3> = fibonacci_directions(n).collect();
        assert!(dirs.iter().all(|d| (d.length() - 1.0).abs() < 1e-5));
        // Equal-area cells: the fraction in any zone z in [a, b] is (b - a) / 2.
        let upper = dirs.iter().filter(|d| d.z > 0.5).count() as f32 / n as f32;
        assert!((upper - 0.25).abs() < 2.0 / n as f32, "{upper}");
        let mean = dirs.iter().fold(Vec3::ZERO, |a, &d| a + d) / n as f32;
        assert!(mean.length() < 1e-2, "{mean}");
    }

    #[test]
    fn random_rotations_are_orthonormal() {
        let mut rng = Pcg32::new(4, 4);
        for _ in 0..20 {
            let r = random_rotation(&mut rng);
            assert!((r.determinant() - 1.0).abs() < 1e-4);
            assert!((r * Vec3::X).length() > 0.9999 && (r * Vec3::X).dot(r * Vec3::Y).abs() < 1e-4);
        }
    }
}
