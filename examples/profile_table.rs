//! Regenerates `data/profile_table.bin`, the tabulated diffusion profile (issue 29; format and
//! meaning in `src/medium/profile_table.rs`), with the half-space Monte Carlo of
//! `src/medium/half_space_mc.rs`:
//!
//! `cargo run --release --example profile_table -- [--out data/profile_table.bin] [--rel-se 1e-3]
//! [--max-paths 4000000] [--etas 1,1.1,1.2,1.3,1.4,1.5,1.6,1.7]`
//!
//! Per (eta, albedo) a pilot of 32 x 256 paths measures the per-path spread of the total
//! reflectance; the row is then traced with enough paths (32 batches, at most `--max-paths`) for
//! a relative standard error of `--rel-se` on it, and records the paths, events and wall time
//! (the pilot's included). Progress goes to stderr, one line per row, with the exact
//! `1 - H(1) sqrt(1 - albedo)` beside the total at eta 1. Deterministic: the same arguments give
//! the same file (the wall times aside), for any thread count; each row's seed is its eta's value
//! and albedo's index, so a row does not depend on which other etas the run holds. Each line
//! also gives, per exit-radius group, its share of the multiple flux and the flux-weighted
//! relative standard error of its 16 exit bins (the noise of the radius-dependent exit
//! distribution, table format 3).

use std::time::Instant;

use translucent::medium::chandrasekhar::normal_incidence_reflectance;
use translucent::medium::half_space_mc::{estimate, exit_bin_weight, HalfSpace, RadialGrid, EXIT_BINS, EXIT_GROUPS};
use translucent::medium::profile_table::{albedo_grid, ProfileTable, Row, ALBEDOS, ETAS};

const BATCHES: u64 = 32;
const PILOT: u64 = 256;

fn main() {
    let mut out = String::from("data/profile_table.bin");
    let mut rel_se = 1e-3f64;
    let mut max_paths = 4_000_000u64;
    let mut etas: Vec<f32> = ETAS.to_vec();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || it.next().unwrap_or_else(|| panic!("{a} needs a value")).clone();
        match a.as_str() {
            "--out" => out = value(),
            "--rel-se" => rel_se = value().parse().expect("--rel-se: a number"),
            "--max-paths" => max_paths = value().parse().expect("--max-paths: an integer"),
            "--etas" => {
                etas = value()
                    .split(',')
                    .map(|e| e.parse().expect("--etas: numbers"))
                    .collect()
            }
            _ => panic!("unknown argument {a} (see the file's doc)"),
        }
    }
    let grid = RadialGrid::PBRT;
    let albedos = albedo_grid(ALBEDOS);
    let start = Instant::now();
    let mut rows = Vec::new();
    for &eta in &etas {
        for (i, &albedo) in albedos.iter().enumerate() {
            let t0 = Instant::now();
            let medium = HalfSpace {
                albedo,
                g: 0.0,
                eta: eta as f64,
            };
            // Seeded by the index's value, not its place in --etas: a row is the same whichever
            // etas are generated with it.
            let seed = 0x2900_0000 + ((eta as f64 * 1000.0).round() as u64 * 1000 + i as u64);
            let pilot = estimate(medium, grid, BATCHES, PILOT, seed);
            let (mean, se) = pilot.total;
            let pilot_paths = pilot.paths;
            let est = if mean > 0.0 && se > rel_se * mean {
                let need = (pilot_paths as f64 * (se / (rel_se * mean)).powi(2)).ceil() as u64;
                let per = need.min(max_paths).div_ceil(BATCHES);
                estimate(medium, grid, BATCHES, per, seed ^ 0xffff)
            } else {
                pilot
            };
            let wall = t0.elapsed().as_secs_f32();
            let exact = if eta == 1.0 {
                format!(", exact {:.5}", normal_incidence_reflectance(albedo))
            } else {
                String::new()
            };
            // The exit bins' noise: per radius group, the flux-weighted relative standard error of
            // its bins (how far the group's shape may be off), and the group's share of the flux.
            let noise: Vec<String> = (0..EXIT_GROUPS)
                .map(|g| {
                    let flux = est.group_flux(g);
                    let err: f64 = (0..EXIT_BINS).map(|k| est.exit_se[g][k] * exit_bin_weight(k)).sum();
                    let share = flux / est.multiple.0.max(1e-300);
                    format!("{:.0}%:{:.1}%", 100.0 * share, 100.0 * err / flux.max(1e-300))
                })
                .collect();
            eprintln!(
                "eta {eta} albedo {albedo:.6}: {} paths, total {:.5} +- {:.5}{exact}, multiple {:.5}, lost {:.1e}, {wall:.2} s, exit groups (share:noise) {}",
                est.paths, est.total.0, est.total.1, est.multiple.0, est.lost, noise.join(" ")
            );
            let f = |v: (f64, f64)| (v.0 as f32, v.1 as f32);
            rows.push(Row {
                paths: est.paths,
                events: est.events,
                wall_s: wall,
                total: f(est.total),
                single: f(est.single),
                multiple: f(est.multiple),
                lost: est.lost as f32,
                profile: est.profile.iter().map(|v| *v as f32).collect(),
                profile_se: est.profile_se.iter().map(|v| *v as f32).collect(),
                exit: est.exit.iter().flatten().map(|v| *v as f32).collect(),
            });
        }
    }
    let table = ProfileTable {
        etas,
        albedos,
        grid,
        rows,
    };
    let bytes = table.encode();
    std::fs::write(&out, &bytes).unwrap_or_else(|e| panic!("{out}: {e}"));
    eprintln!(
        "wrote {out}: {} bytes, {:.1} s",
        bytes.len(),
        start.elapsed().as_secs_f32()
    );
}
