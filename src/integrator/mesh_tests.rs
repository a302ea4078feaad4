//! Light transport through triangle meshes, checked against closed forms: the view ray's
//! inside length through a torus (two segments), shadow rays through several segments from
//! outside and from inside a medium, opaque and translucent occluders, and a tessellated
//! icosphere converging to the analytic sphere.
//!
//! With `eta = 1` the boundaries neither refract nor reflect (Fresnel 0), so a constant
//! density of extinction `sigma_t` transmits exactly `exp(-sigma_t L)` over inside length L.
//! The renderer moves every ray origin off its surface by `SURFACE_EPSILON (1 + |p|_max)`
//! ([`crate::geometry::ray::offset_origin`]), so each crossing may shorten a measured chord
//! by that much over the cosine: tolerances below are that bound.

use std::sync::Arc;

use glam::Vec3;

use super::context::Context;
use super::visibility::transmittance_to;
use crate::geometry::mesh::{Mesh, MeshData};
use crate::geometry::ray::SURFACE_EPSILON;
use crate::geometry::tessellate::{cuboid, icosphere, torus};
use crate::geometry::{Ray, Shape};
use crate::prepare::Prepared;
use crate::sampling::Pcg32;
use crate::scene::{parse_scene, Scene};
use crate::stats::Stats;

const R_MAJOR: f32 = 2.0;
const R_MINOR: f32 = 0.5;

/// A scene with one translucent sphere (material `m`) and a diffuse one (material `white`),
/// both far away, whose shapes the tests replace.
fn scene(material: &str, lights: &str) -> Scene {
    let src = format!(
        "[camera]\nposition = [0, 0, 30]\n[render]\nview_steps = 64\nshadow_steps = 16\nmax_depth = 16\nbackground = [1, 1, 1]\n\
         min_transmittance = 0.0\n{lights}\n[materials.m]\ntype = \"translucent\"\n{material}\n\
         [materials.white]\ntype = \"diffuse\"\nalbedo = [1, 1, 1]\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [100, 0, 0]\nmaterial = \"m\"\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [-100, 0, 0]\nmaterial = \"white\"\n"
    );
    parse_scene("test", &src).unwrap().scene
}

fn mesh(data: MeshData) -> Shape {
    Shape::Mesh(Arc::new(Mesh::new(data, Vec3::ZERO).unwrap().0))
}

const ABSORBER: &str = "sigma_a = [0.5, 1.0, 2.0]\nsigma_s = [0, 0, 0]\neta = 1.0\nroughness = 0.0";
const SIGMA_T: Vec3 = Vec3::new(0.5, 1.0, 2.0);

/// The x interval where the line z = h crosses the regular `m`-gon of circumradius `r`
/// centred at the origin with a vertex at angle 0 (the torus mesh's tube cross-section).
fn polygon_span(h: f32, r: f32, m: u32) -> (f32, f32) {
    let v = |j: u32| {
        let a = std::f64::consts::TAU * j as f64 / m as f64;
        (r as f64 * a.cos(), r as f64 * a.sin())
    };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for j in 0..m {
        let ((x0, z0), (x1, z1)) = (v(j), v(j + 1));
        let h = h as f64;
        if (z0 - h) * (z1 - h) <= 0.0 && z0 != z1 {
            let x = x0 + (x1 - x0) * (h - z0) / (z1 - z0);
            lo = lo.min(x);
            hi = hi.max(x);
        }
    }
    (lo as f32, hi as f32)
}

/// The smallest cosine between a ray at height `h` along x and the facet normals it crosses:
/// the circle's incidence angle `asin(h / r)` plus the facets' tilt of up to `pi / n_minor`.
fn min_cos(h: f32, n_minor: u32) -> f32 {
    ((h / R_MINOR).asin() + std::f32::consts::PI / n_minor as f32).cos()
}

/// Measured inside length from a transmittance and the extinction of the red channel.
fn length_of(t: Vec3) -> f32 {
    -t.x.ln() / SIGMA_T.x
}

/// The offset tolerance for `crossings` boundary crossings near points of magnitude `p_max`
/// seen at cosine `cos`.
fn offset_tolerance(crossings: u32, p_max: f32, cos: f32) -> f32 {
    crossings as f32 * SURFACE_EPSILON * (1.0 + p_max) / cos
}

/// A camera ray through both tubes of a torus: its transmittance gives the inside length,
/// which equals the chord through both segments of the tessellated tube (exactly known, the
/// ray lies in a plane of mesh vertices) and converges to the analytic torus chord
/// `2 * 2 sqrt(r^2 - h^2)` as the tube is refined. Per channel, `T = exp(-sigma_t L)`.
#[test]
fn view_ray_through_torus_marches_both_segments() {
    let h = 0.2f32;
    let analytic = 4.0 * (R_MINOR * R_MINOR - h * h).sqrt();
    let mut last_err = f32::INFINITY;
    for n_minor in [12u32, 48] {
        let mut s = scene(ABSORBER, "");
        s.edit_objects(|o| o[0].set_shape(mesh(torus(R_MAJOR, R_MINOR, 64, n_minor))));
        let ray = Ray::new(Vec3::new(-6.0, 0.0, h), Vec3::X);
        let out = Prepared::procedural(s.clone()).trace(&ray, &mut Pcg32::new(1, 1), &mut Stats::default());
        let t = out.other;
        let (lo, hi) = polygon_span(h, R_MINOR, n_minor);
        let expected = 2.0 * (hi - lo);
        let cos = min_cos(h, n_minor);
        let tol = offset_tolerance(4, R_MAJOR + R_MINOR, cos);
        let l = length_of(t);
        assert!((l - expected).abs() < tol, "{n_minor}: {l} vs {expected} +- {tol}");
        for c in 0..3 {
            let want = (-SIGMA_T[c] * expected).exp();
            assert!((t[c] - want).abs() < want * SIGMA_T[c] * tol * 1.01, "channel {c}");
        }
        let err = (l - analytic).abs();
        // The inscribed polygon's chord is within r (1 - cos(pi / n)) of the circle's per side.
        let bound = 4.0 * R_MINOR * (1.0 - (std::f32::consts::PI / n_minor as f32).cos()) / cos + tol;
        assert!(err < bound && err < last_err, "{n_minor}: {err} vs {bound}");
        last_err = err;
    }
}

/// Shadow rays through a torus from outside cross both tubes (two entries, two exits), and
/// from a point inside one tube the march to its first exit plus `transmittance_to`'s re-entry
/// into the other tube together give `exp(-sigma_t (L_rest + L_other))`.
#[test]
fn shadow_rays_cross_several_torus_segments() {
    let n_minor = 32;
    let mut s = scene(
        ABSORBER,
        "[[lights]]\ntype = \"point\"\nposition = [6, 0, 0.1]\nintensity = [1, 1, 1]",
    );
    s.edit_objects(|o| o[0].set_shape(mesh(torus(R_MAJOR, R_MINOR, 64, n_minor))));
    let h = 0.1;
    let (lo, hi) = polygon_span(h, R_MINOR, n_minor);
    let tol = offset_tolerance(4, R_MAJOR + R_MINOR, min_cos(h, n_minor));
    let from_outside = transmittance_to(
        &mut Context::new(&s, &mut Pcg32::new(2, 2), &mut Stats::default()),
        Vec3::new(-6.0, 0.0, h),
        Vec3::X,
        12.0,
    );
    let l = length_of(from_outside);
    assert!((l - 2.0 * (hi - lo)).abs() < tol, "{l} vs {}", 2.0 * (hi - lo));

    // Inside the left tube at x0: the rest of that tube is x0 .. -(R + lo).
    let x0 = -(R_MAJOR + 0.5 * (lo + hi));
    // Give the medium some scattering so the single-scattering march sees the light; with
    // g = 0 and a segment of length `len`, L = len sigma_s T_shadow I / (4 pi d^2).
    let m1 = s.objects()[0].medium().unwrap().clone();
    let t = m1.material();
    let coefficients = crate::medium::Translucent::new(
        t.sigma_a(),
        Vec3::splat(0.25),
        t.g(),
        t.eta(),
        t.roughness(),
        t.multiple(),
    );
    let m2 = m1.with_material(coefficients);
    s.edit_objects(|o| o[0].set_medium(Some(m2.clone())));
    let seg = super::single_scatter::ViewSegment {
        object: 0,
        start: Vec3::new(x0, 0.0, h),
        dir: Vec3::Z,
        length: 1e-5,
    };
    let (mut rng, mut stats) = (Pcg32::new(3, 3), Stats::default());
    let ctx = &mut Context::new(&s, &mut rng, &mut stats);
    let ss = crate::with_fields!(m2.density(), m2.colour(), |d, c| super::single_scatter::single_scatter(
        ctx,
        &m2,
        d,
        c,
        &seg,
        &[],
        None
    ));
    let dist = 6.0 - x0;
    let rest = -(R_MAJOR + lo) - x0;
    let other = hi - lo;
    let t_shadow = ss.radiance * (4.0 * std::f32::consts::PI * dist * dist) / (seg.length * m2.sigma_s());
    let sigma_t2 = m2.sigma_t();
    for c in 0..3 {
        let want = (-sigma_t2[c] * (rest + other)).exp();
        let got = t_shadow[c];
        assert!(
            (got / want - 1.0).abs() < sigma_t2[c] * tol * 2.0,
            "channel {c}: {got} vs {want}"
        );
    }
}

/// An opaque mesh between a point and a light blocks it fully; a translucent box of constant
/// density transmits `exp(-sigma_t chord)` per channel, for an axis-aligned and an oblique
/// shadow ray (chord from the slab intersection of the box).
#[test]
fn opaque_occluder_blocks_and_translucent_one_attenuates() {
    let mut s = scene(ABSORBER, "");
    let (lo, hi) = (Vec3::new(-1.0, -0.7, -0.4), Vec3::new(1.0, 0.7, 0.4));
    s.edit_objects(|o| {
        o[1].set_shape(mesh(cuboid(
            lo + Vec3::new(0.0, 0.0, 3.0),
            hi + Vec3::new(0.0, 0.0, 3.0),
        )))
    });
    let mut rng = Pcg32::new(4, 4);
    let blocked = transmittance_to(
        &mut Context::new(&s, &mut rng, &mut Stats::default()),
        Vec3::ZERO,
        Vec3::Z,
        10.0,
    );
    assert_eq!(blocked, Vec3::ZERO);
    // Nothing in the way: exactly one.
    let clear = transmittance_to(
        &mut Context::new(&s, &mut rng, &mut Stats::default()),
        Vec3::ZERO,
        Vec3::NEG_Z,
        10.0,
    );
    assert_eq!(clear, Vec3::ONE);

    s.edit_objects(|o| o[0].set_shape(mesh(cuboid(lo, hi))));
    for d in [Vec3::X, Vec3::new(1.0, 0.3, 0.2).normalize()] {
        let o = -d * 5.0;
        // Slab chord of the box along the line o + t d.
        let (t0, t1) = (((lo - o) / d).min((hi - o) / d), ((lo - o) / d).max((hi - o) / d));
        let chord = t1.min_element() - t0.max_element();
        let tr = transmittance_to(&mut Context::new(&s, &mut rng, &mut Stats::default()), o, d, 10.0);
        let tol = offset_tolerance(2, 1.0, d.x);
        for c in 0..3 {
            let want = (-SIGMA_T[c] * chord).exp();
            assert!(
                (tr[c] / want - 1.0).abs() < SIGMA_T[c] * tol * 1.01,
                "{d} channel {c}: {} vs {want}",
                tr[c]
            );
        }
    }
}

/// A finely tessellated icosphere renders the same single scattering as the analytic
/// sphere with the same constant-density material. The inscribed icosphere lies within
/// `delta = 1 - min |centroid|` of the sphere (relative), and every chord and path length
/// differs by O(delta): the radiance is a smooth function of the boundary position, with a
/// relative sensitivity of order one for these optical depths (radius about 1.5 mean free
/// paths), so the relative error must stay below `3 delta` and shrink with each subdivision
/// (delta falls about 4x per level: 0.018, 0.0045, 0.0011 for levels 2, 3, 4).
#[test]
fn icosphere_converges_to_the_analytic_sphere() {
    let material = "sigma_a = [0.2, 0.4, 0.8]\nsigma_s = [1.5, 1.2, 0.9]\ng = 0.3\neta = 1.0\nroughness = 0.0";
    let lights = "[[lights]]\ntype = \"point\"\nposition = [3, 2, 4]\nintensity = [20, 20, 20]\n\
                  [[lights]]\ntype = \"point\"\nposition = [-2, 1, -4]\nintensity = [10, 10, 10]";
    let mut reference = scene(material, lights);
    reference.edit_objects(|o| {
        o[0].set_shape(Shape::Sphere(crate::geometry::sphere::Sphere {
            centre: Vec3::ZERO,
            radius: 1.0,
        }))
    });
    let rays: Vec<Ray> = [(0.0f32, 0.0f32), (0.31, -0.12), (-0.5, 0.42), (0.1, 0.7)]
        .iter()
        .map(|p| Ray::new(Vec3::new(p.0, p.1, 5.0), Vec3::NEG_Z))
        .collect();
    let radiance = |s: &Scene, r: &Ray| {
        Prepared::procedural(s.clone()).shade_point(r, &mut Pcg32::new(9, 9), &mut Stats::default())
    };
    let mut last = f32::INFINITY;
    for level in [2u32, 3, 4] {
        let data = icosphere(1.0, level);
        let delta = data
            .triangles
            .iter()
            .map(|t| 1.0 - (t.map(|i| data.positions[i as usize]).iter().sum::<Vec3>() / 3.0).length())
            .fold(0.0f32, f32::max);
        let mut s = reference.clone();
        s.edit_objects(|o| o[0].set_shape(mesh(data)));
        let mut worst = 0.0f32;
        for r in &rays {
            let (a, b) = (radiance(&reference, r), radiance(&s, r));
            assert!(a.min_element() > 0.0);
            worst = worst.max(((b - a).abs() / a).max_element());
        }
        assert!(worst < 3.0 * delta, "level {level}: {worst} vs delta {delta}");
        assert!(worst < last, "level {level}: {worst} did not shrink from {last}");
        last = worst;
    }
}

/// Smooth shading normals make a tessellated sphere converge to the analytic one faster than
/// flat facets once the boundary refracts (`eta = 1.3`). A facet's normal is off the sphere's
/// by up to the facet's angular size `h` (halving per subdivision), and the Fresnel factors and
/// the refracted direction err by O(h); area-weighted vertex normals interpolated across a
/// facet are off by O(h^2) (quartering per level), leaving the O(delta) = O(h^2) position
/// error of the inscribed polyhedron. So at each of two levels the smooth mesh is closer to
/// the analytic sphere, and its error falls by a larger factor from one level to the next
/// (levels 2 to 5 measured: flat 0.034, 0.011, 0.0052, 0.0035; smooth 0.024, 0.0060, 0.0013,
/// 0.00035; levels 3 and 4 are tested).
/// `max_depth = 1` stops at the first exit, so the comparison has no random path choices.
#[test]
fn smooth_icosphere_converges_faster_than_faceted() {
    let material = "sigma_a = [0.2, 0.4, 0.8]\nsigma_s = [1.5, 1.2, 0.9]\ng = 0.3\neta = 1.3\nroughness = 0.0";
    let lights = "[[lights]]\ntype = \"point\"\nposition = [3, 2, 4]\nintensity = [20, 20, 20]\n\
                  [[lights]]\ntype = \"point\"\nposition = [-2, 1, -4]\nintensity = [10, 10, 10]";
    let mut reference = scene(material, lights);
    reference.settings.max_depth = 1;
    // The straight light connection: this checks what the shading normals do on the camera
    // side. Under the exact one the mesh's light paths are found one per point, where the
    // sphere's are all found, and the back light's caustic lies on the view rays (measured:
    // worst ray 58 % / 56 % flat, 5.1 % / 10 % smooth at levels 3 / 4;
    // docs/exact-light-connection.md).
    reference.settings.light_path = crate::medium::light_path::LightPath::Straight;
    reference.edit_objects(|o| {
        o[0].set_shape(Shape::Sphere(crate::geometry::sphere::Sphere {
            centre: Vec3::ZERO,
            radius: 1.0,
        }))
    });
    let rays: Vec<Ray> = [
        (0.0f32, 0.0f32),
        (0.31, -0.12),
        (-0.5, 0.42),
        (0.1, 0.7),
        (0.75, 0.3),
        (-0.2, -0.85),
    ]
    .iter()
    .map(|p| Ray::new(Vec3::new(p.0, p.1, 5.0), Vec3::NEG_Z))
    .collect();
    let radiance = |s: &Scene, r: &Ray| {
        Prepared::procedural(s.clone()).shade_point(r, &mut Pcg32::new(9, 9), &mut Stats::default())
    };
    let worst = |s: &Scene| {
        rays.iter()
            .map(|r| {
                let (a, b) = (radiance(&reference, r), radiance(s, r));
                assert!(a.min_element() > 0.0 && b.is_finite());
                ((b - a).abs() / a).max_element()
            })
            .fold(0.0f32, f32::max)
    };
    let mut errors = Vec::new();
    for level in [3u32, 4] {
        let (flat, _) = Mesh::new(icosphere(1.0, level), Vec3::ZERO).unwrap();
        let mut smooth = Mesh::new(icosphere(1.0, level), Vec3::ZERO).unwrap().0;
        smooth.smooth_normals();
        let mut s = reference.clone();
        s.edit_objects(|o| o[0].set_shape(Shape::Mesh(Arc::new(flat))));
        let e_flat = worst(&s);
        s.edit_objects(|o| o[0].set_shape(Shape::Mesh(Arc::new(smooth))));
        let e_smooth = worst(&s);
        assert!(e_smooth < e_flat, "level {level}: smooth {e_smooth} vs flat {e_flat}");
        errors.push((e_flat, e_smooth));
    }
    let (flat_gain, smooth_gain) = (errors[0].0 / errors[1].0, errors[0].1 / errors[1].1);
    // Second order: about 4x per level (3 leaves room for the position error's constant).
    assert!(smooth_gain > 3.0 && smooth_gain > flat_gain, "{errors:?}");
}

/// The shading-normal guard end to end: a slab whose corner normals are all tilted 70 degrees
/// off its faces (the worst a careless exporter produces). Every camera ray that hits the top
/// refracts into the slab and finds its exit (one shaded segment per ray), also where the
/// guard ([`super::shading::boundary_normal`]) replaces the tilted normal by the face's
/// because the mirror direction about it would dive into the slab (entering with eta > 1,
/// refraction about a normal on the face's side always goes in; the leaving-side leak is
/// checked in `shading`'s tests). The result is finite and non-negative throughout.
#[test]
fn tilted_shading_normals_do_not_leak_rays_through_the_surface() {
    let material = "sigma_a = [0.2, 0.4, 0.8]\nsigma_s = [1.5, 1.2, 0.9]\ng = 0.3\neta = 1.5\nroughness = 0.2";
    let lights = "[[lights]]\ntype = \"point\"\nposition = [0.5, 3, 2]\nintensity = [20, 20, 20]";
    let mut s = scene(material, lights);
    s.settings.max_depth = 1;
    let mut data = cuboid(Vec3::new(-2.0, -2.0, -0.3), Vec3::new(2.0, 2.0, 0.3));
    let tilt =
        |n: Vec3| n * 70f32.to_radians().cos() + n.cross(Vec3::Y).normalize_or(Vec3::X) * 70f32.to_radians().sin();
    data.normals = Some(
        data.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| data.positions[i as usize]);
                [tilt((b - a).cross(c - a).normalize()); 3]
            })
            .collect(),
    );
    s.edit_objects(|o| o[0].set_shape(mesh(data)));
    let mut rng = Pcg32::new(5, 5);
    let mut guarded = 0;
    let n_rays = 400;
    for _ in 0..n_rays {
        let (phi, cos) = (rng.next_f32() * std::f32::consts::TAU, 0.05 + 0.95 * rng.next_f32());
        let sin = (1.0 - cos * cos).sqrt();
        let d = Vec3::new(sin * phi.cos(), sin * phi.sin(), -cos);
        let target = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, 0.3);
        let ray = Ray::new(target - d * 0.5, d);
        let hit = s.objects()[0].shape().intersect(&ray, 0.0, f32::INFINITY).unwrap();
        assert_eq!(hit.n, Vec3::Z);
        if super::shading::boundary_normal(d, hit.n, hit.ns, 1.5) == hit.n {
            guarded += 1;
        }
        let mut stats = Stats::default();
        let out = Prepared::procedural(s.clone()).trace(&ray, &mut Pcg32::new(1, 2), &mut stats);
        assert_eq!(stats.shaded_points, 1, "{d}: the refracted ray left the slab");
        for v in out.to_array() {
            assert!(v.is_finite() && v.min_element() >= 0.0, "{v}");
        }
    }
    // The guard fired on a good share of the rays, and not on all of them.
    assert!(guarded > n_rays / 10 && guarded < n_rays, "{guarded}");
}
