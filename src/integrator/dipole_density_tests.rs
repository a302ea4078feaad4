//! The dipole cloud's lattice sum against the surface integral it stands for, on a unit sphere
//! lit from +z, as a function of the points' spacing over `z_r`: the measurement behind
//! [`AUTO_SPACING_SPHERE`], [`AUTO_SPACING_MESH`] and [`SPARSE_FACTOR`].

use super::*;
use crate::integrator::dipole_points::fibonacci_directions;
use crate::medium::fresnel::fr_dielectric;
use crate::quadrature::gauss_legendre;
use glam::{DVec3, Vec3};
use std::f64::consts::PI;

const ETA: f32 = 1.3;

/// A grey medium of reduced albedo `albedo` whose `z_r` is `z_r` (g = 0).
fn dipole(albedo: f32, z_r: f32) -> Dipole {
    let sigma_t = 1.0 / z_r;
    Dipole::new(
        Vec3::splat(sigma_t * (1.0 - albedo)),
        Vec3::splat(sigma_t * albedo),
        0.0,
        ETA,
    )
}

/// Irradiance transmitted into the unit sphere at `y` from a unit directional light along +z.
fn irradiance(y: DVec3) -> f64 {
    let c = y.z;
    if c <= 0.0 {
        0.0
    } else {
        (1.0 - fr_dielectric(c as f32, ETA)) as f64 * c
    }
}

fn rd(d: &Dipole, r: f64) -> f64 {
    d.rd(r as f32).x as f64
}

/// Where a cloud's points sit: the sphere's lattice, or a mesh's area-spread points (on an
/// icosphere of level 6, 81,920 triangles, projected onto the unit sphere so that only their
/// distribution differs).
#[derive(Clone, Copy, Debug)]
enum Layout {
    Lattice,
    Mesh,
}

/// The unit vectors of `n` points in `layout`.
fn layout_points(layout: Layout, n: u32) -> Vec<DVec3> {
    match layout {
        Layout::Lattice => fibonacci_directions(n).map(|y| y.as_dvec3()).collect(),
        Layout::Mesh => {
            use std::sync::OnceLock;
            static MESH: OnceLock<crate::geometry::mesh::Mesh> = OnceLock::new();
            let mesh = MESH.get_or_init(|| {
                let data = crate::geometry::tessellate::icosphere(1.0, 6);
                crate::geometry::mesh::Mesh::new(data, Vec3::ZERO).unwrap().0
            });
            mesh.surface_points(n)
                .iter()
                .map(|s| s.p.as_dvec3().normalize())
                .collect()
        }
    }
}

/// The cloud's sum at each of `xs` over `n` points of `layout` (each of area `4 pi / n`),
/// brute force.
fn cloud_sums(d: &Dipole, layout: Layout, n: u32, xs: &[DVec3]) -> Vec<f64> {
    let area = 4.0 * PI / n as f64;
    let ys: Vec<(DVec3, f64)> = layout_points(layout, n)
        .into_iter()
        .map(|y| (y, irradiance(y) * area))
        .filter(|&(_, e)| e > 0.0)
        .collect();
    xs.iter()
        .map(|&x| ys.iter().map(|&(y, e)| rd(d, (x - y).length()) * e).sum())
        .collect()
}

/// `M(x) = int Rd(|x - y|) E(y) dA(y)` over the unit sphere, by quadrature in geodesic polar
/// coordinates about `x` (`theta = pi u^2` crowds the nodes where `Rd` peaks; `phi` by the
/// trapezoid rule, exact to high order for a periodic integrand).
fn surface_integral(d: &Dipole, x: DVec3) -> f64 {
    let (t1, t2) = x.any_orthonormal_pair();
    let phis = 256;
    gauss_legendre(0.0, 1.0, 48, |u| {
        let theta = PI * u * u;
        let (st, ct) = theta.sin_cos();
        let r = 2.0 * (0.5 * theta).sin();
        let ring: f64 = (0..phis)
            .map(|j| {
                let phi = 2.0 * PI * (j as f64 + 0.5) / phis as f64;
                irradiance(ct * x + st * (phi.cos() * t1 + phi.sin() * t2))
            })
            .sum::<f64>()
            * (2.0 * PI / phis as f64);
        rd(d, r) * ring * st * 2.0 * PI * u
    })
}

/// Evaluation points over the lit cap (angle from the light below 80 degrees), a Fibonacci
/// spiral of the cap.
fn lit_points(count: u32) -> Vec<DVec3> {
    let z_min = (80f64).to_radians().cos();
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|i| {
            let z = 1.0 - (1.0 - z_min) * (i as f64 + 0.5) / count as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64 + 0.3;
            DVec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// The cloud sum's relative RMS error over `points` (RMS of the error over the mean of `M`)
/// and its largest relative error, for `n` points of `layout` on a medium of `z_r`.
fn cloud_error(layout: Layout, albedo: f32, z_r: f32, n: u32, points: &[DVec3]) -> (f64, f64) {
    let d = dipole(albedo, z_r);
    let (mut se, mut sum, mut worst) = (0.0, 0.0, 0.0f64);
    let sums = cloud_sums(&d, layout, n, points);
    for (&x, &m) in points.iter().zip(&sums) {
        let exact = surface_integral(&d, x);
        let e = m - exact;
        se += e * e;
        sum += exact;
        worst = worst.max((e / exact).abs());
    }
    let k = points.len() as f64;
    ((se / k).sqrt() / (sum / k), worst)
}

/// The lattice of spacing `ratio z_r` on the unit sphere: its point count for `z_r`.
fn points_for(ratio: f32, z_r: f32) -> u32 {
    (4.0 * std::f32::consts::PI / (ratio * z_r).powi(2)).round() as u32
}

#[test]
fn the_quadrature_integrates_a_uniformly_lit_plane_to_the_total_reflectance() {
    // A medium 1000 times finer than the sphere sees a plane: M at the sub-light point is
    // E Rd_total with E = 1 - F(1).
    let d = dipole(0.9, 1e-3);
    let m = surface_integral(&d, DVec3::Z);
    let expected = (1.0 - fr_dielectric(1.0, ETA)) as f64 * d.total_reflectance().x as f64;
    assert!((m / expected - 1.0).abs() < 2e-3, "{m} vs {expected}");
}

#[test]
fn the_auto_spacing_keeps_the_sum_within_one_percent_and_sparse_is_visibly_worse() {
    let points = lit_points(24);
    for (layout, ratio) in [
        (Layout::Lattice, AUTO_SPACING_SPHERE),
        (Layout::Mesh, AUTO_SPACING_MESH),
    ] {
        for albedo in [0.5, 0.95] {
            let z_r = 0.05;
            let (auto_rms, _) = cloud_error(layout, albedo, z_r, points_for(ratio, z_r), &points);
            assert!(auto_rms < 0.01, "{layout:?}, albedo {albedo}: {auto_rms}");
            let sparse = points_for(SPARSE_FACTOR * ratio, z_r);
            let (sparse_rms, _) = cloud_error(layout, albedo, z_r, sparse, &points);
            assert!(
                sparse_rms > 2.0 * auto_rms,
                "{layout:?}, albedo {albedo}: {sparse_rms} vs {auto_rms}"
            );
        }
    }
}

#[test]
fn auto_points_follow_the_area_over_the_spacing_squared_within_bounds() {
    let z_r = 0.05;
    let n = auto_points(4.0 * std::f32::consts::PI, z_r, 0.5);
    assert!(n.abs_diff(points_for(0.5, z_r).max(AUTO_MIN_POINTS)) <= 1, "{n}");
    assert!((spacing(4.0 * std::f32::consts::PI, n) / (0.5 * z_r) - 1.0).abs() < 1e-3);
    assert_eq!(auto_points(1.0, 10.0, 0.5), AUTO_MIN_POINTS);
    assert_eq!(auto_points(1.0e6, 1e-4, 0.5), AUTO_MAX_POINTS);
    assert_eq!(auto_points(1.0, 0.0, 0.5), AUTO_MAX_POINTS);
}

#[test]
#[ignore = "a measurement: prints the table in docs/dipole.md"]
fn spacing_error_table() {
    let points = lit_points(64);
    let ratios = [4.0f32, 2.0, 1.0, 0.5, 0.25, 0.125];
    println!(
        "| points | albedo | z_r | {} |",
        ratios.map(|r| format!("s/z_r {r}")).join(" | ")
    );
    for layout in [Layout::Lattice, Layout::Mesh] {
        for albedo in [0.3f32, 0.7, 0.9, 0.99] {
            for z_r in [0.2f32, 0.05, 0.02] {
                let cells: Vec<String> = ratios
                    .iter()
                    .map(|&r| {
                        let (rms, worst) = cloud_error(layout, albedo, z_r, points_for(r, z_r), &points);
                        format!("{:.2} % ({:.1} %)", 100.0 * rms, 100.0 * worst)
                    })
                    .collect();
                println!("| {layout:?} | {albedo} | {z_r} | {} |", cells.join(" | "));
            }
        }
    }
}
