//! The first pass of Jensen and Buhler 2002 ("A Rapid Hierarchical Rendering Technique for
//! Translucent Materials", section 3.1): irradiance samples over each dipole-lit object.
//!
//! For every sphere whose material has `multiple_scattering = "dipole"` (or `"tabulated"`: the
//! same points and sum with the tabulated profile of [`crate::medium::tabulated_profile`] in
//! the dipole's place; or `"burley"`, [`crate::medium::burley`]), `render.dipole_points`
//! points are placed evenly over its surface on a spherical Fibonacci lattice (Marques et al.
//! 2013), rotated by a rotation drawn from the scene seed; each stands for `4 pi R^2 / n` of
//! area. On a triangle mesh the points are spread by area
//! ([`crate::geometry::mesh::Mesh::surface_points`]), each standing for `area / n`. (Jensen and Buhler distribute points by Turk's point repulsion for the same purpose:
//! even spacing, so each point's area is the same.) At each point the transmitted irradiance
//! `E_i = sum_lights F_t(eta, cos_i) E_light cos_i V` is computed, with `V` the transmittance
//! through the rest of the scene ([`super::visibility::transmittance_to`]); the random numbers
//! of its shadow marches come from a generator seeded by (scene seed, object, point), so the
//! cloud is the same for any thread count. An [`Octree`] clusters the points.
//!
//! At a surface point `x_o` the multiple-scattering radiance is `F_t(eta, w_o) / pi * M(x_o)`
//! with `M = sum_i Rd_{x_o}(|x_i - x_o|) E_i A_i` (Jensen 2001 eq. 5 with `S_d = F_t Rd F_t /
//! pi`; with the tabulated profile the exit distribution depends on the distance, so it goes
//! into the kernel, `sum_i R'(|x_i - x_o|, cos_o) E_i A_i` with
//! [`TabulatedProfile::shaped`], and the dipole's lobe is not applied), where the profile
//! `Rd_{x_o}` is that of the medium's local coefficients at the exit
//! point, `sigma_t d(x_o)` and `sigma_s d(x_o) c(x_o)` (the density and colour fields, baked
//! or not, read once per shading point): Jensen and Buhler 2002's hierarchical evaluation
//! takes the exit point's parameters. So the octree's points and clusters stay exact sums of
//! `E_i A_i`, whatever the fields; a region of one colour and density wider than the diffusion
//! radius, evenly lit, exits `E R(c)` with that region's profile shape (its density scales the
//! mean free path, issue 27); and a painted reflectance map, whose colour field is the albedo
//! inverted from the texel (`scene::material`), exits `E` times the texel. At an edge between
//! paints the exit point's paint decides, so a painted edge stays sharp rather than blurring
//! over a diffusion radius (the light entering across it is counted with the exit side's
//! profile). Constant fields give one profile, built once: the material's coefficients at
//! that density and colour (the cloud's `dipole` and `tabulated`; for varying fields these
//! hold the coefficients at the mean density and colour over the points, a summary that no
//! shaded point uses).
//!
//! **Light groups.** The cloud sums every light's irradiance. Where the render writes light
//! groups (`[render] aovs` with `lights`), each point also keeps its irradiance per light (the
//! same shadow rays, so no extra work at the points) and one more octree per light is built
//! over those powers, with the same nodes as the cloud's (the partition depends on positions
//! only); their node and point powers are kept in one table, `K` colours per node and point
//! (`12 K` bytes each, against the cloud's 92 per node and 28 per point), and one more
//! traversal per shaded point makes `K` products per cluster or point instead of one. The
//! traversal and the clusters' centroids are the cloud's own, so the lights' parts add up to
//! the beauty's `M` up to rounding.

use std::borrow::Cow;
use std::f32::consts::PI;
use std::fmt;

use glam::Vec3;

use super::context::{facing_light_samples, Context};
use super::octree::{LightPowers, Octree};
use super::visibility::transmittance_to;
use crate::geometry::ray::offset_origin;
use crate::geometry::FieldFrame;
use crate::medium::burley::Burley;
use crate::medium::dipole::Dipole;
use crate::medium::fresnel::fr_dielectric;
use crate::medium::tabulated_profile::TabulatedProfile;
use crate::medium::{Medium, MultipleScattering};
use crate::spectrum::Rgb;

pub use super::dipole_build::{
    assemble, build_clouds, cloud_samples, fibonacci_directions, point_powers, points_computed, CloudSamples,
    PointPowers,
};

/// The irradiance samples of one object, clustered, with its dipole.
#[derive(Clone)]
pub struct DipoleCloud {
    /// The homogeneous dipole of the object's medium (where the fields vary, of its mean
    /// coefficients: each exit point's profile comes from `local`).
    pub dipole: Dipole,
    /// The tabulated profile of the same coefficients, used in the dipole's place when the
    /// material asks for `multiple_scattering = "tabulated"`.
    pub tabulated: Option<TabulatedProfile>,
    /// The kernel the sum uses for `tabulated`: averaged near the exit point over the disc each
    /// point stands for ([`TabulatedProfile::disc_averaged`], the points' mean area). Profiles
    /// built per exit point where the fields vary are not averaged (512 evaluations per near
    /// node and channel would be paid per shaded point).
    pub tabulated_sum: Option<TabulatedProfile>,
    /// Burley's normalized diffusion of the same coefficients, used when the material asks for
    /// `multiple_scattering = "burley"`, averaged over the disc of the points' mean area about
    /// the exit point ([`Burley::disc_averaged`]; per exit point too, in closed form).
    pub burley: Option<Burley>,
    /// The clustered sample points.
    pub octree: Octree,
    /// The clustering threshold (node area / distance^2).
    pub epsilon: f32,
    /// Per node and point of `octree`, each light's power alone (no lights unless the render
    /// writes light groups).
    pub per_light: LightPowers,
    /// Where the density or colour varies: the medium and the map into its field space, whose
    /// coefficients at each exit point give that point's profile.
    pub local: Option<LocalCoefficients>,
}

/// The medium of a cloud whose fields vary, and the map from world space into its fields.
#[derive(Clone, Debug)]
pub struct LocalCoefficients {
    medium: Medium,
    frame: FieldFrame,
}

impl LocalCoefficients {
    /// The coefficients of `medium`, whose fields `frame` maps world space into.
    pub(super) fn new(medium: Medium, frame: FieldFrame) -> Self {
        LocalCoefficients { medium, frame }
    }

    /// `(sigma_a, sigma_s)` at world point `x`: `sigma_t d` and `sigma_s d c`.
    pub fn at(&self, x: Vec3) -> (Rgb, Rgb) {
        let q = self.frame.point(x);
        let m = &self.medium;
        local_coefficients(m, m.density().eval(q), m.colour().eval(q))
    }
}

/// `(sigma_a, sigma_s)` of `m` at density `d` and colour `c`.
fn local_coefficients(m: &Medium, d: f32, c: Rgb) -> (Rgb, Rgb) {
    let sigma_s = m.sigma_s() * c * d;
    (Rgb::max(m.sigma_t() * d - sigma_s, Rgb::ZERO), sigma_s)
}

/// The diffusion profile at one exit point: the cloud's own, or one built from the point's
/// coefficients.
// One per shaded point, on the stack: boxing the table would allocate per point.
#[allow(clippy::large_enum_variant)]
enum Profile<'a> {
    Dipole(Dipole),
    Tabulated(Cow<'a, TabulatedProfile>),
    Burley(Burley),
}

impl fmt::Debug for DipoleCloud {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("DipoleCloud")
            .field("dipole", &self.dipole)
            .field("tabulated", &self.tabulated.is_some())
            .field("burley", &self.burley.is_some())
            .field("points", &self.octree.len())
            .field("epsilon", &self.epsilon)
            .field("per_light", &self.per_light.lights())
            .field("local", &self.local.is_some())
            .finish()
    }
}

impl DipoleCloud {
    /// The profile at exit point `x` (world space): the cloud's, or the one of the local
    /// coefficients where the fields vary.
    fn profile_at(&self, x: Vec3) -> Profile<'_> {
        let Some(local) = &self.local else {
            if let Some(b) = self.burley {
                return Profile::Burley(b);
            }
            return match self.tabulated_sum.as_ref().or(self.tabulated.as_ref()) {
                Some(t) => Profile::Tabulated(Cow::Borrowed(t)),
                None => Profile::Dipole(self.dipole),
            };
        };
        let (sigma_a, sigma_s) = local.at(x);
        let m = &local.medium;
        if let Some(b) = &self.burley {
            return Profile::Burley(
                Burley::new(sigma_a, sigma_s, m.g(), m.eta())
                    .expect("the scene builder checks the table's eta")
                    .disc_averaged(b.disc_area()),
            );
        }
        match &self.tabulated {
            Some(_) => Profile::Tabulated(Cow::Owned(
                TabulatedProfile::new(sigma_a, sigma_s, m.g(), m.eta())
                    .expect("the scene builder checks the tabulated eta"),
            )),
            None => Profile::Dipole(Dipole::new(sigma_a, sigma_s, m.g(), m.eta())),
        }
    }

    /// `M(x) = sum_i Rd_x(|x - x_i|) E_i A_i` at surface point `x`, evaluated hierarchically
    /// with the profile of `x`'s coefficients.
    #[inline]
    pub fn radiant_exitance(&self, x: Vec3) -> Rgb {
        self.exitance_with(&self.profile_at(x), x)
    }

    fn exitance_with(&self, profile: &Profile, x: Vec3) -> Rgb {
        match profile {
            Profile::Tabulated(t) => self.octree.radiant_exitance(x, t.as_ref(), self.epsilon),
            Profile::Dipole(d) => self.octree.radiant_exitance(x, d, self.epsilon),
            Profile::Burley(b) => self.octree.radiant_exitance(x, b, self.epsilon),
        }
    }

    /// The multiple-scattering radiance leaving `x` with exit transmission `ft = 1 - F_r` at
    /// exit cosine `cos_o` (outside).
    #[inline]
    pub fn radiance(&self, x: Vec3, ft: f32, cos_o: f32) -> Rgb {
        match self.profile_at(x) {
            // The exit distribution depends on the distance from the entry: it goes into the
            // kernel (`TabulatedProfile::shaped`).
            Profile::Tabulated(t) => self.octree.radiant_exitance(x, &t.shaped(cos_o), self.epsilon),
            profile => self.exitance_with(&profile, x) * exit_factor(&profile, ft, cos_o),
        }
    }

    /// Radiance per unit `M` leaving `x` at exit cosine `cos_o`: the dipole's cosine lobe
    /// `F_t / pi`, or the tabulated profile's measured angular distribution averaged over the
    /// radii ([`TabulatedProfile::exit_factor`]) at `x`'s coefficients ([`Self::radiance`]
    /// resolves the tabulated one by radius instead).
    #[inline]
    pub fn exit_factor(&self, x: Vec3, ft: f32, cos_o: f32) -> Rgb {
        exit_factor(&self.profile_at(x), ft, cos_o)
    }

    /// Adds the multiple-scattering radiance leaving `x` with exit transmission `ft` to the
    /// light groups of `ctx`, light by light: one traversal of the cloud's octree, each
    /// cluster and point weighted by each light's own power. Nothing without groups or
    /// per-light octrees.
    pub fn add_light_groups(&self, ctx: &mut Context, x: Vec3, ft: f32, cos_o: f32) {
        if ctx.groups.is_none() || self.per_light.lights() == 0 {
            return;
        }
        let mut parts = vec![Rgb::ZERO; self.per_light.lights()];
        let profile = self.profile_at(x);
        let w = match &profile {
            Profile::Tabulated(t) => {
                let shaped = t.shaped(cos_o);
                self.octree
                    .radiant_exitance_by_light(x, &shaped, self.epsilon, &self.per_light, &mut parts);
                Rgb::ONE
            }
            Profile::Dipole(d) => {
                self.octree
                    .radiant_exitance_by_light(x, d, self.epsilon, &self.per_light, &mut parts);
                exit_factor(&profile, ft, cos_o)
            }
            Profile::Burley(b) => {
                self.octree
                    .radiant_exitance_by_light(x, b, self.epsilon, &self.per_light, &mut parts);
                exit_factor(&profile, ft, cos_o)
            }
        };
        for (k, m) in parts.into_iter().enumerate() {
            ctx.add_light(k, m * w);
        }
    }
}

/// Radiance per unit `M` of `profile` leaving at exit cosine `cos_o` with exit transmission
/// `ft` (see [`DipoleCloud::exit_factor`]).
fn exit_factor(profile: &Profile, ft: f32, cos_o: f32) -> Rgb {
    match profile {
        Profile::Tabulated(t) => t.exit_factor(cos_o),
        // Burley's profile carries the table's flux through the dipole's lobe (its module doc).
        Profile::Dipole(_) | Profile::Burley(_) => Rgb::splat(ft / PI),
    }
}

/// Irradiance at surface point `p` (outward normal `n`) transmitted into a medium of index
/// `eta`, from every light, shadowed by the rest of the scene.
pub fn transmitted_irradiance(ctx: &mut Context, p: Vec3, n: Vec3, eta: f32) -> Rgb {
    transmitted_irradiance_shaded(ctx, p, n, n, eta)
}

/// [`transmitted_irradiance`] with a shading normal `ns` (on `n`'s side) for the cosine and the
/// Fresnel factor; a light must also be above the geometric surface, whose normal `n` offsets
/// the shadow ray.
pub fn transmitted_irradiance_shaded(ctx: &mut Context, p: Vec3, n: Vec3, ns: Vec3, eta: f32) -> Rgb {
    transmitted_irradiance_each(ctx, p, n, ns, eta, None)
}

/// [`transmitted_irradiance_shaded`], also writing each light's part into `per_light` (one
/// entry per light of the scene) when given.
pub(super) fn transmitted_irradiance_each(
    ctx: &mut Context,
    p: Vec3,
    n: Vec3,
    ns: Vec3,
    eta: f32,
    mut per_light: Option<&mut [Rgb]>,
) -> Rgb {
    let scene = ctx.scene;
    let mut e = Rgb::ZERO;
    for (i, light) in scene.lights.iter().enumerate() {
        // `light_samples` stratified shadow rays toward an area light, each weighted 1 / N.
        let mut of_light = Rgb::ZERO;
        facing_light_samples(ctx, light, p, n, ns, |ctx, ls, cos, inv_n| {
            let ft = 1.0 - fr_dielectric(cos, eta);
            let v = transmittance_to(ctx, offset_origin(p, n, ls.wi), ls.wi, ls.dist);
            let ei = ls.irradiance * v * (ft * cos * inv_n);
            e += ei;
            of_light += ei;
        });
        if let Some(per) = per_light.as_deref_mut() {
            per[i] = of_light;
        }
    }
    e
}

/// The homogeneous dipole of `m`: its coefficients at the mean density and colour over the
/// `(density, colour)` of its irradiance points; with the tabulated profile or Burley's of the
/// same coefficients where the material asks for it (the scene builder has checked that the
/// table has its `eta`; Burley's is not yet disc-averaged).
pub(super) fn homogeneous_profiles(
    m: &Medium,
    fields: &[(f32, Rgb)],
) -> (Dipole, Option<TabulatedProfile>, Option<Burley>) {
    let (mut d_sum, mut dc_sum) = (0.0f64, [0.0f64; 3]);
    for &(d, c) in fields {
        let d = d as f64;
        d_sum += d;
        for k in 0..3 {
            dc_sum[k] += d * c[k] as f64;
        }
    }
    let n = fields.len().max(1) as f64;
    let d_mean = (d_sum / n) as f32;
    let dc_mean = Rgb::new((dc_sum[0] / n) as f32, (dc_sum[1] / n) as f32, (dc_sum[2] / n) as f32);
    let sigma_s = m.sigma_s() * dc_mean;
    let sigma_a = (m.sigma_t() * d_mean - sigma_s).max(Rgb::ZERO);
    let tabulated = (m.multiple() == MultipleScattering::Tabulated).then(|| {
        TabulatedProfile::new(sigma_a, sigma_s, m.g(), m.eta()).expect("the scene builder checks the tabulated eta")
    });
    let burley = (m.multiple() == MultipleScattering::Burley)
        .then(|| Burley::new(sigma_a, sigma_s, m.g(), m.eta()).expect("the scene builder checks the table's eta"));
    (Dipole::new(sigma_a, sigma_s, m.g(), m.eta()), tabulated, burley)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Ray;
    use crate::geometry::Shape;
    use crate::integrator::octree::SamplePoint;
    use crate::medium::visible_albedo::visible_albedo;
    use crate::prepare::Prepared;
    use crate::sampling::Pcg32;
    use crate::scene::{parse_scene, Scene};
    use crate::stats::Stats;
    use std::sync::Arc;

    #[test]
    fn uniformly_lit_plane_exits_irradiance_times_total_reflectance() {
        // A semi-infinite medium under uniform irradiance E exits E Rd_total everywhere: the
        // integral of Rd over the plane. Points on a square lattice finer than z_r.
        let rd = Dipole::new(Rgb::new(1.0, 2.0, 4.0), Rgb::new(9.0, 12.0, 16.0), 0.0, 1.3);
        let half = rd.radius_for_tail(1e-5);
        let h = rd.z_r.min_element() / 4.0;
        let k = (half / h).ceil() as i32;
        let e = Rgb::new(2.0, 1.0, 0.5);
        let mut points = Vec::new();
        for i in -k..=k {
            for j in -k..=k {
                points.push(SamplePoint {
                    p: Vec3::new(i as f32 * h, j as f32 * h, 0.0),
                    area: h * h,
                    power: e * (h * h),
                });
            }
        }
        let tree = Octree::new(points);
        let expected = e * rd.total_reflectance();
        for x in [Vec3::ZERO, Vec3::new(0.3 * h, 0.6 * h, 0.0)] {
            let exact = tree.radiant_exitance_exact(x, &rd);
            assert!(
                ((exact - expected) / expected).abs().max_element() < 2e-3,
                "{exact} vs {expected}"
            );
            let (hier, bound) = tree.radiant_exitance_bounded(x, &rd, 0.05);
            assert!(((hier - expected) / expected).abs().max_element() < 2e-3 + (bound / expected).max_element());
        }
    }

    fn fast_of(p: &Prepared) -> &crate::integrator::FastIntegrator {
        match p.integrator() {
            crate::integrator::Integrator::Fast(f) => f,
            _ => unreachable!("prepared for the fast integrator"),
        }
    }

    fn sphere_scene(material: &str, extra: &str) -> Scene {
        let src = format!(
            "[camera]\nposition = [0, 0, 5]\nfov = 30\nresolution = [12, 12]\n\n[render]\nspp = 1\n\
             view_steps = 8\nshadow_steps = 4\n{extra}\n\n[[lights]]\ntype = \"directional\"\n\
             direction = [0, 0, -1]\nirradiance = [1, 1, 1]\n\n[materials.m]\ntype = \"translucent\"\n\
             roughness = 0\n{material}\n\n[[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n"
        );
        parse_scene("test.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene
    }

    #[test]
    fn sphere_facing_the_light_exits_like_a_lit_plane_at_its_pole() {
        // mean free path 0.09 and z_r = 0.05 on a unit sphere: near the sub-light point the
        // surface is nearly flat and uniformly lit, so M = E F_t(normal) Rd_total.
        let scene = sphere_scene(
            "sigma_a = [2, 2, 2]\nsigma_s = [18, 18, 18]\neta = 1.3\nmultiple_scattering = \"dipole\"",
            "dipole_points = 100000",
        );
        let prepared = Prepared::procedural(scene);
        let fast = fast_of(&prepared);
        let cloud = fast.dipole(0).expect("a cloud for the dipole sphere");
        let ft = 1.0 - fr_dielectric(1.0, 1.3);
        let expected = ft * cloud.dipole.total_reflectance().x;
        let pole = Vec3::Z;
        let m = cloud.radiant_exitance(pole).x;
        assert!((m - expected).abs() < 0.03 * expected, "{m} vs {expected}");
        // The traced camera ray at the pole carries F_t(w_o) / pi of it in its multiple layer.
        let ray = Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::NEG_Z);
        let mut rng = Pcg32::new(1, 1);
        let l = prepared.trace(&ray, &mut rng, &mut Stats::default());
        assert!((l.multiple.x - ft / PI * m).abs() < 1e-3 * l.multiple.x, "{:?}", l);
        assert_eq!(cloud.exit_factor(pole, ft, 1.0), Rgb::splat(ft / PI));
        // The far side, which no light reaches, receives only what diffuses around: nothing.
        assert!(cloud.radiant_exitance(-pole).max_element() < 1e-6 * m);
    }

    /// A painted colour is the colour rendered (issue 27): on a sphere whose colour field is
    /// white in some regions and dark grey in others, two points equally lit (the same height
    /// under a light from above) deep inside regions of either colour exit in the ratio of the
    /// two colours' visible diffuse reflectances, not in the ratio 1 of one mean dipole.
    #[test]
    fn a_painted_colour_is_the_colour_the_dipole_renders() {
        let scene = sphere_scene(
            "sigma_a = [2, 2, 2]\nsigma_s = [18, 18, 18]\neta = 1.3\nmultiple_scattering = \"dipole\"\n\
             colour = { type = \"fbm_blend\", a = [1, 1, 1], b = [0.2, 0.2, 0.2], octaves = 1, frequency = 1.5, scale = 30, seed = 4 }",
            "dipole_points = 100000",
        );
        let prepared = Prepared::procedural(scene);
        let m = prepared.scene().objects()[0].medium().unwrap();
        let cloud = fast_of(&prepared).dipole(0).expect("a cloud");
        // Points at height 0.9 whose neighbourhood (0.25 across, five diffusion lengths) is of
        // one colour.
        let uniform = |p: Vec3| {
            let c = m.colour().eval(p);
            let (t, b) = p.any_orthonormal_pair();
            (0..48)
                .all(|k| {
                    let a = k as f32 * 0.7;
                    let r = 0.25 * ((k % 6) as f32 + 1.0) / 6.0;
                    let q = (p + r * (a.cos() * t + a.sin() * b)).normalize();
                    (m.colour().eval(q) - c).abs().max_element() < 1e-6
                })
                .then_some(c.x)
        };
        // The first height (from the top) whose ring holds both.
        let (mut white, mut grey) = (None, None);
        for z in [0.95f32, 0.92, 0.9, 0.88, 0.85, 0.82, 0.8] {
            let r = (1.0 - z * z).sqrt();
            let (mut w, mut g) = (None, None);
            for i in 0..360 {
                let phi = i as f32 * std::f32::consts::TAU / 360.0;
                let p = Vec3::new(r * phi.cos(), r * phi.sin(), z);
                match uniform(p) {
                    Some(c) if c > 0.99 => w = w.or(Some(p)),
                    Some(c) if c < 0.21 => g = g.or(Some(p)),
                    _ => {}
                }
            }
            if w.is_some() && g.is_some() {
                (white, grey) = (w, g);
                break;
            }
        }
        let (white, grey) = (white.expect("a white region"), grey.expect("a grey region"));
        let reflectance = |c: f32| {
            let sigma_s = m.sigma_s() * c;
            visible_albedo(m.sigma_t() - sigma_s, sigma_s, m.g(), m.eta(), m.multiple()).x
        };
        let expected = reflectance(1.0) / reflectance(0.2);
        let measured = cloud.radiant_exitance(white).x / cloud.radiant_exitance(grey).x;
        assert!(expected > 3.0, "{expected}");
        assert!(
            (measured / expected - 1.0).abs() < 0.1,
            "white over grey exitance {measured}, expected {expected}"
        );
    }

    /// The tabulated profile in the same sum (issue 29): at the lit pole of a sphere of 90 mean
    /// free paths' radius, nearly a uniformly lit plane, `M = E F_t(normal) R_multiple / c`.
    #[test]
    fn tabulated_sphere_exits_the_tables_multiple_reflectance_at_its_pole() {
        let scene = sphere_scene(
            "sigma_a = [2, 2, 2]\nsigma_s = [18, 18, 18]\neta = 1.3\nmultiple_scattering = \"tabulated\"",
            "dipole_points = 100000",
        );
        let clouds = build_clouds(&scene);
        let cloud = clouds[0].as_ref().expect("a cloud for the tabulated sphere");
        let tab = cloud.tabulated.as_ref().expect("the tabulated profile");
        let ft = 1.0 - fr_dielectric(1.0, 1.3);
        let expected = ft * tab.multiple.x / tab.c;
        let m = cloud.radiant_exitance(Vec3::Z).x;
        assert!((m - expected).abs() < 0.03 * expected, "{m} vs {expected}");
        // Not the dipole's number: the dipole overestimates this albedo (0.9) by far more.
        let dipole = ft * cloud.dipole.total_reflectance().x;
        assert!(dipole > 1.2 * m, "dipole {dipole} vs tabulated {m}");
        assert!(cloud.radiant_exitance(-Vec3::Z).max_element() < 1e-6 * m);
    }

    /// A dipole-lit icosphere mesh exits the same as the analytic sphere: its cloud (points
    /// spread by area over the mesh) gives the sphere cloud's radiant exitance at the lit pole,
    /// on the terminator and on the dark side, within the mesh's deviation from the sphere
    /// (relative 1e-3 at 5120 triangles) plus the quadrature error of the two point sets.
    #[test]
    fn mesh_sphere_cloud_matches_the_analytic_sphere() {
        let mut scene = sphere_scene(
            "sigma_a = [2, 2, 2]\nsigma_s = [18, 18, 18]\neta = 1.3\nmultiple_scattering = \"dipole\"",
            "dipole_points = 60000",
        );
        let sphere = build_clouds(&scene)[0].clone().unwrap();
        let data = crate::geometry::tessellate::icosphere(1.0, 4);
        let mesh = crate::geometry::mesh::Mesh::new(data, Vec3::ZERO).unwrap().0;
        scene.edit_objects(|o| o[0].set_shape(Shape::Mesh(Arc::new(mesh))));
        let clouds = build_clouds(&scene);
        let cloud = clouds[0].as_ref().expect("a cloud for the dipole mesh");
        let peak = sphere.radiant_exitance(Vec3::Z).x;
        for x in [Vec3::Z, Vec3::new(0.6, 0.0, 0.8), Vec3::X, -Vec3::Z] {
            let (a, b) = (sphere.radiant_exitance(x).x, cloud.radiant_exitance(x).x);
            assert!((a - b).abs() < 0.03 * a + 1e-4 * peak, "{x}: sphere {a} vs mesh {b}");
        }
    }

    #[test]
    fn rendered_layers_are_finite_and_non_negative_for_measured_presets() {
        for preset in ["skin1", "marble", "ketchup", "spectralon"] {
            let mat = format!("preset = \"{preset}\"\npreset_scale = 10\nmultiple_scattering = \"dipole\"");
            let scene = sphere_scene(&mat, "dipole_points = 4000");
            let out = crate::render::render(&Prepared::procedural(scene), None);
            assert_eq!(out.stats.nonfinite_samples, 0, "{preset}");
            for (name, px) in &out.film.layers {
                assert!(
                    px.iter().all(|p| p.is_finite() && p.min_element() >= 0.0),
                    "{preset} {name}"
                );
            }
            let multiple = out.film.layer("multiple").unwrap();
            let centre = multiple[(6 * 12 + 6) as usize];
            assert!(centre.max_element() > 0.0, "{preset}: {centre}");
        }
        // Without the key the layer stays empty and no cloud is built.
        let scene = sphere_scene("preset = \"skin1\"\npreset_scale = 10", "");
        assert!(build_clouds(&scene)[0].is_none());
        let out = crate::render::render(&Prepared::procedural(scene), None);
        assert!(out.film.layer("multiple").unwrap().iter().all(|p| *p == Rgb::ZERO));
    }

    #[test]
    fn other_objects_shadow_the_irradiance_points() {
        let scene = sphere_scene(
            "sigma_a = [1, 1, 1]\nsigma_s = [5, 5, 5]\nmultiple_scattering = \"dipole\"",
            "dipole_points = 500",
        );
        let p = Vec3::Z;
        let irradiance = |s: &Scene| {
            let (mut rng, mut stats) = (Pcg32::new(1, 1), Stats::default());
            transmitted_irradiance(&mut Context::new(s, &mut rng, &mut stats), p, Vec3::Z, 1.3)
        };
        let e = irradiance(&scene);
        assert!((e.x - (1.0 - fr_dielectric(1.0, 1.3))).abs() < 1e-5);
        // Add an opaque occluder between the light and the pole.
        let mut blocked = scene.clone();
        blocked
            .materials
            .push(crate::medium::Material::Diffuse { albedo: Rgb::ONE });
        let white = blocked.materials.len() - 1;
        blocked.edit_objects(|o| {
            let ball = crate::geometry::sphere::Sphere {
                centre: Vec3::new(0.0, 0.0, 3.0),
                radius: 0.5,
            };
            o.push(crate::scene::Object::new(Shape::Sphere(ball), white, None));
        });
        let e = irradiance(&blocked);
        assert_eq!(e, Rgb::ZERO);
    }

    #[test]
    fn cloud_and_image_do_not_depend_on_the_thread_count() {
        let build = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let scene = sphere_scene(
                    "sigma_a = [1, 2, 3]\nsigma_s = [5, 5, 5]\nmultiple_scattering = \"dipole\"",
                    "dipole_points = 3000",
                );
                let prepared = Prepared::procedural(scene);
                let out = crate::render::render(&prepared, None);
                let points = fast_of(&prepared).dipole(0).unwrap().octree.points().to_vec();
                (points, out.film)
            })
        };
        let (p1, f1) = build(1);
        let (p3, f3) = build(3);
        assert_eq!(p1, p3);
        assert_eq!(f1, f3);
    }

    /// Prints how far the hierarchical `multiple` layer of `volumes/skin.toml` is from the
    /// brute-force one and both render times (not a check; about a minute in release):
    /// `cargo test --release --lib skin_hierarchical_vs_brute_force -- --ignored --nocapture`.
    #[test]
    #[ignore = "prints a comparison for the docs"]
    fn skin_hierarchical_vs_brute_force() {
        let src = include_str!("../../volumes/skin.toml");
        let scene = parse_scene("skin.toml", src).unwrap_or_else(|e| panic!("{e}")).scene;
        let mut prepared = Prepared::procedural(scene);
        let hier = crate::render::render(&prepared, None);
        let crate::integrator::Integrator::Fast(fast) = prepared.integrator_mut() else {
            unreachable!("prepared for the fast integrator")
        };
        let exact: Vec<_> = fast
            .dipoles()
            .iter()
            .map(|d| {
                d.as_ref().map(|d| {
                    let mut exact = (**d).clone();
                    exact.epsilon = 0.0;
                    Arc::new(exact)
                })
            })
            .collect();
        fast.set_dipoles(exact);
        let brute = crate::render::render(&prepared, None);
        let (h, b) = (
            hier.film.layer("multiple").unwrap(),
            brute.film.layer("multiple").unwrap(),
        );
        let max = b.iter().fold(0.0f32, |a, p| a.max(p.max_element()));
        let worst = h
            .iter()
            .zip(b)
            .fold(0.0f32, |a, (x, y)| a.max((*x - *y).abs().max_element()));
        println!(
            "skin multiple layer: max {max:.4e}, worst pixel difference {worst:.3e} ({:.2e} of max); \
             render hierarchical {:.2?}, brute force {:.2?}",
            worst / max,
            hier.elapsed,
            brute.elapsed
        );
    }
}
