//! Tests of `tracking.rs`: residual ratio tracking exact in a constant medium, and both ratio
//! trackings (over the majorant grid's cells and over its global bound) unbiased against the
//! closed-form transmittance of a linear density grid.

use std::sync::Arc;

use glam::{IVec3, UVec3};

use super::*;
use crate::field::grid::{GridTransform, SparseGrid, BRICK_VOXELS};
use crate::field::{ConstantDensity, DensityField};
use crate::scene::parse_scene;
use crate::stats::Stats;

/// `d(p) = 0.3 + 0.8 p.x + 0.4 p.y - 0.2 p.z` on 2 x 2 x 2 bricks of voxel size 0.1 (object
/// space `[0, 1.5]^3` inside every lookup's corners): trilinear interpolation reproduces
/// it exactly, so the optical depth of a segment is its length times `d` at its midpoint.
fn linear(p: Vec3) -> f32 {
    0.3 + 0.8 * p.x + 0.4 * p.y - 0.2 * p.z
}

fn linear_grid() -> SparseGrid<f32> {
    let (mut data, mut ranges, mut table) = (Vec::new(), Vec::new(), Vec::new());
    for bz in 0..2 {
        for by in 0..2 {
            for bx in 0..2 {
                table.push((data.len() / BRICK_VOXELS) as u32);
                let start = data.len();
                for z in 0..8 {
                    for y in 0..8 {
                        for x in 0..8 {
                            let i = IVec3::new(bx * 8 + x, by * 8 + y, bz * 8 + z);
                            data.push(linear(i.as_vec3() * 0.1));
                        }
                    }
                }
                let b = &data[start..];
                ranges.push(b.iter().copied().fold(f32::INFINITY, f32::min));
                ranges.push(b.iter().copied().fold(f32::NEG_INFINITY, f32::max));
            }
        }
    }
    SparseGrid::new(
        GridTransform::uniform(0.1),
        IVec3::ZERO,
        UVec3::splat(2),
        table,
        vec![0.0],
        data,
        ranges,
    )
    .unwrap()
}

/// A medium of chromatic `sigma_t` (1, 3, 6) with density `density`.
fn medium(density: DensityField) -> Medium {
    let src = "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\n[materials.m]\ntype = \"translucent\"\n\
               sigma_s = [0.5, 2.0, 5.0]\nsigma_a = [0.5, 1.0, 1.0]\n[[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n";
    let scene = parse_scene("t.toml", src).unwrap().scene;
    let mut m = scene.objects()[0].medium().unwrap().clone();
    m.set_density(density);
    m
}

/// Mean and standard error per channel of `n` estimates, and the lookups per estimate.
fn estimates(e: &mut impl InsideTransmittance, m: &Medium, x: Vec3, w: Vec3, len: f32, n: usize) -> (Rgb, Rgb, f64) {
    let scene = parse_scene("t.toml", "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\n")
        .unwrap()
        .scene;
    let (mut rng, mut stats) = (Pcg32::new(4, 9), Stats::default());
    let ctx = &mut Context::new(&scene, &mut rng, &mut stats);
    let (mut s, mut s2) = (Rgb::ZERO, Rgb::ZERO);
    for _ in 0..n {
        let t = e.estimate(ctx, m, FieldFrame::Translate(Vec3::ZERO), x, w, len, 1.0);
        s += t;
        s2 += t * t;
    }
    let mean = s / n as f32;
    let se = ((s2 / n as f32 - mean * mean).max(Rgb::ZERO) / n as f32).powf(0.5);
    (mean, se, stats.density_evals as f64 / n as f64)
}

#[test]
fn residual_ratio_tracking_is_exact_in_a_constant_medium() {
    let m = medium(DensityField::Constant(ConstantDensity { value: 0.7 }));
    let (x, w, len) = (Vec3::ZERO, Vec3::new(0.6, 0.0, 0.8), 0.9);
    let exact = (-m.sigma_t() * 0.7 * len).exp();
    let scene = parse_scene("t.toml", "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\n")
        .unwrap()
        .scene;
    let (mut rng, mut stats) = (Pcg32::new(4, 9), Stats::default());
    let ctx = &mut Context::new(&scene, &mut rng, &mut stats);
    for _ in 0..100 {
        let t = ResidualRatioTracking.estimate(ctx, &m, FieldFrame::Translate(Vec3::ZERO), x, w, len, 1.0);
        assert!(((t - exact) / exact).abs().max_element() < 1e-5, "{t} vs {exact}");
    }
    assert_eq!(stats.density_evals, 0, "the control is the whole density: no lookup");
    // The seed's ratio tracking agrees within its noise.
    let (old, old_se, _) = estimates(&mut RatioTracking, &m, x, w, len, 40_000);
    for c in 0..3 {
        assert!(
            (old[c] - exact[c]).abs() <= 3.0 * old_se[c],
            "channel {c}: {old} +- {old_se} vs {exact}"
        );
    }
}

/// Residual ratio tracking over the cells of the density's majorant grid, or (`collapsed`)
/// over its one global bound, whatever [`majorants_of`] would choose.
struct Residual {
    collapsed: bool,
}

impl InsideTransmittance for Residual {
    fn estimate(
        &mut self,
        ctx: &mut Context,
        m: &Medium,
        frame: FieldFrame,
        x: Vec3,
        w: Vec3,
        len: f32,
        scale: f32,
    ) -> Rgb {
        ctx.stats.shadow_marches += 1;
        let grid = m.density().majorants();
        let grid = if self.collapsed {
            Cow::Owned(grid.collapsed())
        } else {
            grid
        };
        residual_ratio_over(ctx, m, frame, x, w, len, m.sigma_t() * scale, &grid)
    }
}

#[test]
fn both_ratio_trackings_are_unbiased_in_a_linear_grid() {
    let m = medium(DensityField::Grid(Arc::new(linear_grid())));
    // Across several cells, and from inside the grid to past its end (the background 0).
    let cases = [
        (Vec3::new(0.1, 0.2, 0.3), Vec3::new(1.0, 0.5, 0.2).normalize(), 1.2),
        (Vec3::new(1.4, 1.3, 0.1), Vec3::new(-0.7, -0.2, 0.6).normalize(), 1.5),
        (Vec3::new(0.3, 0.7, 0.7), Vec3::new(0.0, 1.0, 0.0), 0.75),
    ];
    for (x, w, len) in cases {
        let end = x + w * len;
        let inside = end.cmplt(Vec3::splat(1.5)).all() && end.cmpgt(Vec3::ZERO).all();
        // Past the grid's last voxels the lookups fade to the background: no closed form.
        let exact = inside.then(|| (-m.sigma_t() * (linear(0.5 * (x + end)) * len)).exp());
        let (new, new_se, new_evals) = estimates(&mut Residual { collapsed: false }, &m, x, w, len, 40_000);
        let (old, old_se, old_evals) = estimates(&mut RatioTracking, &m, x, w, len, 40_000);
        // Over the global bound (the grid's mean as the control): unbiased too.
        let (one, one_se, _) = estimates(&mut Residual { collapsed: true }, &m, x, w, len, 40_000);
        for c in 0..3 {
            let se = (one_se[c] * one_se[c] + old_se[c] * old_se[c]).sqrt();
            assert!(
                (one[c] - old[c]).abs() <= 3.0 * se,
                "{x}: channel {c}: {one} +- {one_se} vs {old} +- {old_se}"
            );
            if let Some(exact) = exact {
                assert!(
                    (one[c] - exact[c]).abs() <= 3.0 * one_se[c],
                    "{x}: channel {c}: {one} +- {one_se} vs {exact}"
                );
            }
        }
        for c in 0..3 {
            let se = (new_se[c] * new_se[c] + old_se[c] * old_se[c]).sqrt();
            assert!(
                (new[c] - old[c]).abs() <= 3.0 * se,
                "{x} {w}: channel {c}: {new} +- {new_se} vs {old} +- {old_se}"
            );
            if let Some(exact) = exact {
                assert!(
                    (new[c] - exact[c]).abs() <= 3.0 * new_se[c],
                    "{x}: channel {c}: {new} +- {new_se} vs {exact}"
                );
                assert!(
                    (old[c] - exact[c]).abs() <= 3.0 * old_se[c],
                    "{x}: channel {c}: {old} +- {old_se} vs {exact}"
                );
            }
        }
        eprintln!("{x}: new {new} +- {new_se} ({new_evals} lookups), old {old} +- {old_se} ({old_evals})");
        // The control carries most of the depth: fewer lookups and less noise (the module
        // docs quote these figures).
        assert!(new_evals < old_evals, "{new_evals} vs {old_evals} lookups");
        for c in 0..3 {
            assert!(new_se[c] < 0.3 * old_se[c], "channel {c}: {new_se} vs {old_se}");
        }
    }
}
