//! Rectangle lights (`[[lights]] type = "rect"`): the sampled irradiance against Lambert's
//! closed form for a polygonal luminaire, the far-field point-light limit of `power`, camera
//! rays that see the emitter (and not its back), bad input, and the fast path against the
//! Monte Carlo reference in single scattering.
//!
//! Statistical thresholds (fixed seeds, so the tests are deterministic): the irradiance
//! estimates must lie within 4 standard errors (plus 1e-5 relative for f32 rounding) of the
//! closed form; fast path against reference: 3 combined standard errors per 8 x 8 block and
//! channel, as for the other lights (`reference.rs`).

use glam::{DVec3, Vec2, Vec3};
use translucent::integrator::reference;
use translucent::integrator::Context;
use translucent::light::rect::Rect;
use translucent::light::Light;
use translucent::prepare::Prepared;
use translucent::sampling::Pcg32;
use translucent::scene::parse_scene;
use translucent::spectrum::Rgb;
use translucent::stats::Stats;

use super::reference::{assert_single_scattering_agrees, sphere_scene};
use super::sphere_light::scene_src;

/// Lambert's formula for a uniform polygonal luminaire of radiance `l` (as Arvo 1994 states
/// it, "The irradiance Jacobian for partially occluded polyhedral sources"): the irradiance
/// vector `Phi = 1/2 sum_i beta_i gamma_i` over the edges, with `beta_i` the angle the edge
/// `(v_i, v_i+1)` subtends from `p` and `gamma_i` the unit normal of the plane through `p`
/// and that edge; `E = l |n . Phi|`. The polygon is first clipped to the
/// receiver's upper half-space (what lies below its horizon sends it nothing), which makes
/// the formula exact for partly grazing luminaires too.
fn lambert(verts: &[DVec3], p: DVec3, n: DVec3, l: f64) -> f64 {
    let rel: Vec<DVec3> = verts.iter().map(|v| *v - p).collect();
    // Sutherland-Hodgman against the plane n . w = 0.
    let mut clipped = Vec::new();
    for i in 0..rel.len() {
        let (a, b) = (rel[i], rel[(i + 1) % rel.len()]);
        let (da, db) = (a.dot(n), b.dot(n));
        if da >= 0.0 {
            clipped.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            clipped.push(a + (b - a) * (da / (da - db)));
        }
    }
    let mut phi = DVec3::ZERO;
    for i in 0..clipped.len() {
        let (a, b) = (clipped[i].normalize(), clipped[(i + 1) % clipped.len()].normalize());
        let c = a.cross(b);
        if c.length_squared() == 0.0 {
            continue;
        }
        let beta = c.length().atan2(a.dot(b));
        phi += c.normalize() * beta;
    }
    0.5 * l * n.dot(phi).abs()
}

fn corners(r: &Rect) -> Vec<DVec3> {
    let (c, u, v) = (
        r.centre().as_dvec3(),
        r.edge_u().as_dvec3() * 0.5,
        r.edge_v().as_dvec3() * 0.5,
    );
    vec![c - u - v, c + u - v, c + u + v, c - u + v]
}

/// Mean and standard error of `irradiance * max(0, cos)` toward `n` over `count` independent
/// light samples at `p`.
fn sampled_irradiance(light: &Light, p: Vec3, n: Vec3, count: u32, seed: u64) -> (f64, f64) {
    let mut rng = Pcg32::new(seed, 11);
    let (mut s, mut s2) = (0.0f64, 0.0f64);
    for _ in 0..count {
        let x = light
            .sample(p, rng.next_vec2())
            .map_or(0.0, |ls| (ls.irradiance.x * ls.wi.dot(n).max(0.0)) as f64);
        s += x;
        s2 += x * x;
    }
    let mean = s / count as f64;
    (mean, ((s2 / count as f64 - mean * mean).max(0.0) / count as f64).sqrt())
}

#[test]
fn sampled_irradiance_matches_lamberts_formula() {
    // A 2 x 1.2 rectangle tilted out of every axis plane, radiance 3; its normal is
    // edge_u x edge_v.
    let eu = Vec3::new(1.6, 0.0, 1.2);
    let ev = Vec3::new(0.36, -1.0, -0.48).normalize() * 1.2;
    let ev = (ev - eu * (ev.dot(eu) / eu.length_squared())).normalize() * 1.2;
    let centre = Vec3::new(0.4, 2.0, -0.3);
    let radiance = 3.0f32;
    for two_sided in [false, true] {
        let rect = Rect::new(centre, eu, ev, two_sided).unwrap();
        let nl = rect.normal();
        let light = Light::Rect {
            rect: rect.clone(),
            radiance: Rgb::splat(radiance),
        };
        let front = centre + nl * 1.5;
        let tilted = |a: f32| {
            let side = nl.cross(eu).normalize();
            -nl * a.to_radians().cos() + side * a.to_radians().sin()
        };
        // (point, receiver normal, what it checks)
        let cases = [
            (front, -nl, "facing, on the axis"),
            (front + eu * 0.3, tilted(50.0), "tilted 50 degrees"),
            (front, tilted(80.0), "partly below the horizon (grazing)"),
            (centre + eu * 1.4 + nl * 0.4, -nl, "beside the rectangle"),
            (
                centre + eu * 1.2 + nl * 0.01,
                -eu.normalize(),
                "nearly edge-on (area sampling)",
            ),
            (centre + nl * 0.02, -nl, "close (solid angle near 2 pi)"),
            (centre + eu * 0.2 + nl * 1e-4, -nl, "hovering 1e-4 in front"),
            (centre + nl * 60.0, -nl, "far (area sampling)"),
            (centre - nl * 1.5, nl, "behind"),
        ];
        for (p, n, what) in cases {
            let want = if !two_sided && (p - centre).dot(nl) < 0.0 {
                0.0
            } else {
                lambert(&corners(&rect), p.as_dvec3(), n.as_dvec3(), radiance as f64)
            };
            let (got, se) = sampled_irradiance(&light, p, n, 40_000, 5);
            assert!(
                (got - want).abs() <= 4.0 * se + 1e-5 * want,
                "two_sided {two_sided}, {what}: {got} +- {se} vs Lambert {want}"
            );
            if what == "behind" && !two_sided {
                assert_eq!(got, 0.0);
            } else {
                assert!(want > 0.0, "{what}");
            }
        }
    }
}

#[test]
fn sampled_irradiance_matches_lamberts_formula_in_random_configurations() {
    // 60 rectangles of random size (0.01 to 3 units a side), orientation and sides, seen from
    // random points at 0.05 to 20 units with random receiver normals.
    let mut rng = Pcg32::new(17, 3);
    let unit = |rng: &mut Pcg32| {
        let u = rng.next_vec2();
        let z = 1.0 - 2.0 * u.x;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = std::f32::consts::TAU * u.y;
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    };
    let mut lit = 0;
    for k in 0..60 {
        let sizes = rng.next_vec2();
        let (a, b) = (0.01 * 300f32.powf(sizes.x), 0.01 * 300f32.powf(sizes.y));
        let eu = unit(&mut rng) * a;
        let (t, bt) = eu.normalize().any_orthonormal_pair();
        let turn = std::f32::consts::TAU * rng.next_f32();
        let ev = (t * turn.cos() + bt * turn.sin()) * b;
        let centre = unit(&mut rng) * 2.0;
        let rect = Rect::new(centre, eu, ev, rng.next_f32() < 0.5).unwrap();
        let p = centre + unit(&mut rng) * (0.05 * 400f32.powf(rng.next_f32()));
        let n = unit(&mut rng);
        let light = Light::Rect {
            rect: rect.clone(),
            radiance: Rgb::ONE,
        };
        let want = if !rect.two_sided() && (p - centre).dot(rect.normal()) < 0.0 {
            0.0
        } else {
            lambert(&corners(&rect), p.as_dvec3(), n.as_dvec3(), 1.0)
        };
        lit += (want > 0.0) as u32;
        let (got, se) = sampled_irradiance(&light, p, n, 8192, k);
        assert!(
            (got - want).abs() <= 4.0 * se + 1e-5 * want + 1e-12,
            "case {k} ({rect:?}, p {p}, n {n}): {got} +- {se} vs Lambert {want}"
        );
    }
    assert!(lit > 20, "only {lit} cases lit");
}

#[test]
fn a_small_far_rectangle_of_fixed_power_is_the_point_light_of_intensity_power_over_pi() {
    // Along its normal a one-sided rectangle of power Phi far away gives E = (Phi / pi) / d^2.
    let power = 12.0f32;
    for d in [5.0f32, 50.0] {
        let src = format!(
            "{}[[lights]]\ntype = \"rectangle\"\nposition = [0, 0, {d}]\nedge_u = [0.1, 0, 0]\nedge_v = [0, -0.05, 0]\n\
             power = [{power}, {power}, {power}]\n",
            scene_src("", "position = [0, 0, -4]\nlook_at = [0, 0, 0]")
        );
        let scene = parse_scene("t.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene;
        let Light::Rect { ref rect, radiance } = scene.lights[0] else {
            panic!("not a rect light")
        };
        assert!((rect.normal() - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
        assert!((radiance.x - power / (std::f32::consts::PI * 0.005)).abs() < 1e-6 * radiance.x);
        let (e, se) = sampled_irradiance(&scene.lights[0], Vec3::ZERO, Vec3::Z, 4096, 3);
        let want = (power / std::f32::consts::PI / (d * d)) as f64;
        // The finite rectangle's exact irradiance (half-sides a, b) falls short of the point
        // light's by about 2 (a^2 + b^2) / (3 d^2) relative: 8.3e-5 at d = 5, 8.3e-7 at 50.
        assert!(
            (e - want).abs() <= 4.0 * se + 1e-4 * want,
            "d {d}: {e} +- {se} vs {want}"
        );
    }
}

#[test]
fn a_camera_ray_that_hits_the_light_sees_its_radiance_and_not_its_back() {
    // A one-sided rectangle beside the translucent sphere, its normal facing the camera.
    let light = "[[lights]]\ntype = \"rect\"\nname = \"panel\"\nposition = [3, 0, -3]\nedge_u = [2, 0, 0]\n\
                 edge_v = [0, 2, 0]\nradiance = [2, 3, 4]\n";
    let src = scene_src(light, "position = [0, 0, 4]\nlook_at = [3, 0, -3]");
    let scene = parse_scene("t.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene;
    let prepared = Prepared::procedural(scene.clone());
    let ray = scene.camera.ray(4, 4, Vec2::splat(0.5));
    let mut rng = Pcg32::new(1, 1);
    let fast = prepared.trace(&ray, &mut rng, &mut Stats::default());
    assert_eq!(fast.other, Rgb::new(2.0, 3.0, 4.0));
    assert_eq!(fast.combined(), Rgb::new(2.0, 3.0, 4.0));
    let r = reference::trace(&mut Context::new(&scene, &mut rng, &mut Stats::default()), &ray, 4);
    assert_eq!(r.other, Rgb::new(2.0, 3.0, 4.0));
    // The same rectangle turned around (edges swapped: its normal faces away) is invisible
    // from the camera: the ray sees the background, and the sphere gets none of its light.
    let back = light.replace(
        "edge_u = [2, 0, 0]\nedge_v = [0, 2, 0]",
        "edge_u = [0, 2, 0]\nedge_v = [2, 0, 0]",
    );
    assert_ne!(back, light);
    let scene = parse_scene(
        "t.toml",
        &scene_src(&back, "position = [0, 0, 4]\nlook_at = [3, 0, -3]"),
    )
    .unwrap_or_else(|e| panic!("{e}"))
    .scene;
    let prepared = Prepared::procedural(scene.clone());
    let fast = prepared.trace(&ray, &mut rng, &mut Stats::default());
    assert_eq!(fast.combined(), scene.settings.background);
    let r = reference::trace(&mut Context::new(&scene, &mut rng, &mut Stats::default()), &ray, 4);
    assert_eq!(r.other, scene.settings.background);
    // Two-sided, its back is lit too.
    let two = format!("{back}two_sided = true\n");
    let scene2 = parse_scene("t.toml", &scene_src(&two, "position = [0, 0, 4]\nlook_at = [3, 0, -3]"))
        .unwrap_or_else(|e| panic!("{e}"))
        .scene;
    let fast = Prepared::procedural(scene2.clone()).trace(&ray, &mut rng, &mut Stats::default());
    assert_eq!(fast.other, Rgb::new(2.0, 3.0, 4.0));
    let r = reference::trace(&mut Context::new(&scene2, &mut rng, &mut Stats::default()), &ray, 4);
    assert_eq!(r.other, Rgb::new(2.0, 3.0, 4.0));
    let at_sphere = scene.camera.ray(0, 0, Vec2::splat(0.5));
    let toward = translucent::geometry::Ray::new(at_sphere.o, (Vec3::ZERO - at_sphere.o).normalize());
    let lit = prepared.trace(&toward, &mut rng, &mut Stats::default());
    assert_eq!(
        lit.single + lit.multiple + lit.surface,
        Rgb::ZERO,
        "lit from behind a one-sided light"
    );
}

#[test]
fn bad_rect_lights_are_refused_with_the_key() {
    let camera = "position = [0, 0, 4]\nlook_at = [0, 0, 0]";
    let cases = [
        (
            "edge_u = [0, 0, 0]\nedge_v = [0, 0, 1]\nradiance = [1, 1, 1]",
            "lights[0].edge_u",
        ),
        (
            "edge_u = [1, 0, 0]\nedge_v = [0, 0, 0]\nradiance = [1, 1, 1]",
            "lights[0].edge_v",
        ),
        (
            "edge_u = [1, 0, 0]\nedge_v = [-2, 0, 0]\nradiance = [1, 1, 1]",
            "parallel",
        ),
        (
            "edge_u = [1, 0, 0]\nedge_v = [1, 0, 1]\nradiance = [1, 1, 1]",
            "perpendicular",
        ),
        (
            "edge_u = [1, 0, 0]\nedge_v = [0, 0, 1]\nradiance = [1, 1, 1]\npower = [1, 1, 1]",
            "not both",
        ),
        ("edge_u = [1, 0, 0]\nedge_v = [0, 0, 1]", "needs `radiance`"),
        (
            "edge_u = [1, 0, 0]\nedge_v = [0, 0, 1]\nradiance = [1, -1, 1]",
            "lights[0].radiance",
        ),
        (
            "edge_u = [1, 0, 0]\nedge_v = [0, 0, 1]\npower = [-1, 1, 1]",
            "lights[0].power",
        ),
        (
            "edge_u = [1e30, 0, 0]\nedge_v = [0, 0, 1]\nradiance = [1, 1, 1]",
            "lights[0].edge_u",
        ),
        // Reaching into the translucent sphere's bounding box.
        (
            "edge_u = [4, 0, 0]\nedge_v = [0, 0, 1]\nradiance = [1, 1, 1]\nposition = [0, 1.0, 0]",
            "lights[0].position",
        ),
        // No light cache until the rectangle has one.
        (
            "edge_u = [1, 0, 0]\nedge_v = [0, 0, 1]\nradiance = [1, 1, 1]\ncache = \"x.lcache\"",
            "cache",
        ),
    ];
    for (body, want) in cases {
        let pos = if body.contains("position") {
            ""
        } else {
            "position = [0, 3, 0]\n"
        };
        let light = format!("[[lights]]\ntype = \"rect\"\n{pos}{body}\n");
        let e = parse_scene("t.toml", &scene_src(&light, camera))
            .err()
            .unwrap_or_else(|| panic!("{body} accepted"));
        let msg = e.to_string();
        assert!(msg.contains(want) && msg.contains("t.toml"), "{body}: {msg}");
    }
    // Tilted beside the box (its own bounding box overlaps the sphere's; the rectangle does not).
    let light = "[[lights]]\ntype = \"rect\"\nposition = [1.1, 1.1, 0]\nedge_u = [2, -2, 0]\nedge_v = [0, 0, 1]\n\
                 radiance = [1, 1, 1]\ntwo_sided = true\n";
    parse_scene("t.toml", &scene_src(light, camera)).unwrap_or_else(|e| panic!("{e}"));
    // Edges typed with three decimals (a frame rotated 30 degrees about z, then tilted): cos
    // 6e-4 between them, taken as perpendicular.
    let light = "[[lights]]\ntype = \"rect\"\nposition = [0, 3, 0]\nedge_u = [0.866, 0.5, 0.0]\n\
                 edge_v = [0.354, -0.612, 0.707]\nradiance = [1, 1, 1]\n";
    parse_scene("t.toml", &scene_src(light, camera)).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn one_scattering_event_agrees_with_single_scattering_under_a_rect_light() {
    // Spherical-rectangle sampling and MIS with phase sampling in the reference, spherical-
    // rectangle sampling alone in the fast path (one light sample per view step); the
    // rectangle faces the sphere from the upper left front, its normal edge_u x edge_v
    // pointing at the origin.
    let lights = "[[lights]]\ntype = \"rect\"\nposition = [-1.5, 1.5, 1.5]\nedge_u = [0.6, 0.6, 0.0]\n\
                  edge_v = [0.3, -0.3, 0.6]\npower = [40.0, 40.0, 40.0]";
    let material = "sigma_s = [1.6, 1.2, 0.8]\nsigma_a = [0.4, 0.8, 1.2]\ng = 0.3\neta = 1.3";
    let render = "view_step = 0.02\nshadow_step = 0.02\nspp = 1\nlight_path = \"straight\"";
    let scene = sphere_scene(material, render, lights, 30.0, 16);
    let Light::Rect { ref rect, .. } = scene.lights[0] else {
        panic!("not a rect light")
    };
    assert!(rect.normal().dot(-rect.centre().normalize()) > 0.99);
    assert_single_scattering_agrees("rect light", &scene, true);
}

/// With light caches on, a rectangle light over a forward-scattering medium (g = 0.8, where
/// the SH cache's truncation is too coarse) is marched while the point light beside it keeps
/// its `(D, B)` cache and is looked up.
#[test]
fn rect_lights_are_marched_beside_a_cached_point_light() {
    let lights = "[[lights]]\ntype = \"rect\"\nposition = [0, 2.5, 0]\nedge_u = [1, 0, 0]\nedge_v = [0, 0, 1]\n\
                  power = [30, 30, 30]\n[[lights]]\ntype = \"point\"\nposition = [2, 2, 2]\nintensity = [5, 5, 5]\n";
    // A smooth boundary: a rough one has no light caches (its lights are all marched).
    let src = scene_src(lights, "position = [0, 0, 4]\nlook_at = [0, 0, 0]").replace("g = 0.2", "g = 0.8");
    let scene = parse_scene("t.toml", &src).unwrap_or_else(|e| panic!("{e}")).scene;
    // edge_u x edge_v = x cross z = -y: the panel faces down onto the sphere.
    let Light::Rect { ref rect, .. } = scene.lights[0] else {
        panic!("not a rect light")
    };
    assert_eq!(rect.normal(), Vec3::NEG_Y);
    let dir = tempfile::tempdir().unwrap();
    let opts = translucent::prepare::PrepareOptions {
        cache: translucent::prepare::CacheMode::Dir(dir.path().to_path_buf()),
        light_cache: translucent::prepare::CacheMode::Dir(dir.path().to_path_buf()),
        ..Default::default()
    };
    let prepared = translucent::prepare::prepare(scene, &opts).unwrap_or_else(|e| panic!("{e:#}"));
    use translucent::prepare::light_cache::LightCacheKind;
    let kinds: Vec<(usize, LightCacheKind)> = prepared.light_reports().iter().map(|r| (r.light, r.kind)).collect();
    assert!(
        matches!(
            kinds[..],
            [
                (0, LightCacheKind::Marched { .. } | LightCacheKind::MarchedExact),
                (1, LightCacheKind::Delta)
            ]
        ),
        "the rect light marched, a cache for the point light: {kinds:?}"
    );
    let out = translucent::render::render(&prepared, None);
    assert!(out.stats.light_cache_lookups > 0 && out.stats.shadow_marches > 0);
    assert!(out.film.layer("single").unwrap().iter().any(|p| p.x > 0.0));
}

/// `translucent info` lists the light with its name filled in and states its normal, area,
/// sides, radiance derived from `power`, and that it is marched.
#[test]
fn info_reports_the_rect_light() {
    let dir = tempfile::tempdir().unwrap();
    let light = "[[lights]]\ntype = \"rectangle\"\nposition = [0, 3, 0]\nedge_u = [2, 0, 0]\nedge_v = [0, 0, 0.5]\n\
                 power = [6.2831855, 6.2831855, 6.2831855]\ntwo_sided = true\n";
    std::fs::write(
        dir.path().join("s.toml"),
        scene_src(light, "position = [0, 0, 4]\nlook_at = [0, 0, 0]"),
    )
    .unwrap();
    let out = crate::util::command(dir.path())
        .args(["info", "s.toml"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("type = \"rect\"") && text.contains("name = \"light0\""),
        "{text}"
    );
    // Two-sided, A = 1, power 2 pi: radiance 1. The normal x cross z is -y.
    let line = text
        .lines()
        .find(|l| l.starts_with("# lights[0]"))
        .unwrap_or_else(|| panic!("{text}"));
    for want in [
        "normal [0.0000, -1.0000, 0.0000]",
        "area 1 ",
        "two-sided",
        "radiance [1.000000,",
        "(light caches: see below)",
    ] {
        assert!(line.contains(want), "{want}: {line}");
    }
}

/// A diffuse plane under a rectangle light, seen through one pixel from above (through the
/// back of the one-sided light, which does not occlude): its radiance `albedo / pi * E` with
/// `E` from Lambert's formula, in the fast path (`other` layer) and the reference alike.
#[test]
fn a_diffuse_plane_sees_lamberts_irradiance() {
    let src = "[camera]\nposition = [0.7, 5.0, 0.2]\nlook_at = [0.7, 0.0, 0.2]\nup = [0.0, 0.0, -1.0]\nfov = 10\n\
               resolution = [5, 5]\n[render]\nseed = 1\n\
               [[lights]]\ntype = \"rect\"\nposition = [0, 1.5, 0]\nedge_u = [1.2, 0, 0]\nedge_v = [0, 0, 0.8]\n\
               radiance = [2, 2, 2]\n\
               [materials.grey]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
               [[objects]]\ntype = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 1, 0]\nmaterial = \"grey\"\n";
    let scene = parse_scene("t.toml", src).unwrap_or_else(|e| panic!("{e}")).scene;
    let Light::Rect { ref rect, .. } = scene.lights[0] else {
        panic!("not a rect light")
    };
    assert_eq!(rect.normal(), Vec3::NEG_Y, "x cross z is -y: the light faces the plane");
    let ray = scene.camera.ray(2, 2, Vec2::splat(0.5));
    let t = -ray.o.y / ray.d.y;
    let p = ray.o + ray.d * t;
    let want = 0.5 / std::f64::consts::PI * lambert(&corners(rect), p.as_dvec3(), DVec3::Y, 2.0);
    let prepared = Prepared::procedural(scene.clone());
    let mut rng = Pcg32::new(4, 4);
    let n = 20_000;
    let (mut fast, mut fast2, mut refr, mut refr2) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..n {
        let f = prepared.trace(&ray, &mut rng, &mut Stats::default()).combined().x as f64;
        let r = reference::trace(&mut Context::new(&scene, &mut rng, &mut Stats::default()), &ray, 4)
            .combined()
            .x as f64;
        (fast, fast2, refr, refr2) = (fast + f, fast2 + f * f, refr + r, refr2 + r * r);
    }
    for (what, s, s2) in [("fast", fast, fast2), ("reference", refr, refr2)] {
        let mean = s / n as f64;
        let se = ((s2 / n as f64 - mean * mean).max(0.0) / n as f64).sqrt();
        assert!(
            se > 0.0 && (mean - want).abs() <= 4.0 * se,
            "{what}: {mean} +- {se} vs {want}"
        );
    }
}
