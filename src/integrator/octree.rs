//! The octree of Jensen and Buhler 2002 ("A Rapid Hierarchical Rendering Technique for
//! Translucent Materials", section 3.2) over irradiance sample points. World space.
//!
//! Each point carries its surface area `A_i` (scene units^2) and its power `E_i A_i` (irradiance
//! already including the entry Fresnel transmission, times area). Each node stores its bounds,
//! the total area and power of its points and their irradiance-weighted centroid (weights:
//! luminance of the power; area when the node receives no light).
//!
//! [`Octree::radiant_exitance`] evaluates `M(x) = sum_i Rd(|x - p_i|) E_i A_i` hierarchically:
//! a node whose bounds do not contain `x` and whose solid-angle-like measure
//! `A_node / |x - centroid|^2` is below `epsilon` contributes `Rd(|x - centroid|) P_node`;
//! otherwise its children are visited, or, for a leaf, its points are summed one by one.
//!
//! The profile is any [`RadialProfile`]: the dipole, the tabulated profile or Burley's.
//!
//! **Error criterion.** `Rd` decreases with distance ([`crate::medium::dipole`]), and every
//! point of a node, and its centroid, lie in the node's bounds, so a clustered node's error is
//! at most `P_node (Rd(d_min) - Rd(d_max))` per channel, with `d_min` and `d_max` the nearest
//! and farthest distances from `x` to the bounds. [`Octree::radiant_exitance_bounded`] returns
//! the sum of these bounds with the estimate, so `|M_hier - M_exact| <= bound` holds exactly
//! (up to rounding); `epsilon = 0` is the brute-force sum.

use glam::Vec3;

use crate::geometry::Aabb;
use crate::medium::burley::Burley;
use crate::medium::dipole::Dipole;
use crate::medium::tabulated_profile::TabulatedProfile;
use crate::spectrum::{luminance, Rgb};

/// A radial diffusion profile `Rd(r)` the sum can use: the dipole or the tabulated profile
/// (issue 29), in inverse scene units squared, decreasing with distance for the error bound.
pub trait RadialProfile {
    /// `Rd` at squared distance `r2`.
    fn rd_squared(&self, r2: f32) -> Rgb;
}

impl RadialProfile for Dipole {
    #[inline]
    fn rd_squared(&self, r2: f32) -> Rgb {
        Dipole::rd_squared(self, r2)
    }
}

impl RadialProfile for Burley {
    #[inline]
    fn rd_squared(&self, r2: f32) -> Rgb {
        Burley::rd_squared(self, r2)
    }
}

impl RadialProfile for TabulatedProfile {
    #[inline]
    fn rd_squared(&self, r2: f32) -> Rgb {
        TabulatedProfile::rd_squared(self, r2)
    }
}

/// One irradiance sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplePoint {
    /// Position, world space.
    pub p: Vec3,
    /// Surface area the point stands for, scene units^2.
    pub area: f32,
    /// `E_i A_i`: transmitted irradiance times area (power), per channel.
    pub power: Rgb,
}

const NONE: u32 = u32::MAX;
/// Points per leaf.
const LEAF_SIZE: usize = 8;
/// Deepest level; coincident points end up in one leaf there.
const MAX_DEPTH: u32 = 24;
/// Traversal stack: at most 7 pending siblings per level.
const STACK: usize = 8 * (MAX_DEPTH as usize + 2);

#[derive(Clone, Debug)]
struct Node {
    bounds: Aabb,
    centroid: Vec3,
    area: f32,
    power: Rgb,
    /// Child node indices (`NONE` for empty octants); all `NONE` for a leaf.
    children: [u32; 8],
    /// Leaf point range `[start, end)` in `Octree::points`.
    start: u32,
    end: u32,
}

/// Per-light powers of an octree's nodes and points ([`Octree::light_powers`]): light `k` of
/// node `i` at `i * lights + k`, so one cluster's lights lie together.
#[derive(Clone, Debug, Default)]
pub struct LightPowers {
    lights: usize,
    nodes: Vec<Rgb>,
    points: Vec<Rgb>,
}

impl LightPowers {
    /// The number of lights.
    pub fn lights(&self) -> usize {
        self.lights
    }
}

/// An octree over sample points.
#[derive(Clone, Debug)]
pub struct Octree {
    nodes: Vec<Node>,
    points: Vec<SamplePoint>,
}

impl Octree {
    /// Builds the tree over `points` (reordered into leaf order).
    pub fn new(mut points: Vec<SamplePoint>) -> Octree {
        let mut tree = Octree {
            nodes: Vec::new(),
            points: Vec::new(),
        };
        if points.is_empty() {
            return tree;
        }
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for s in &points {
            lo = lo.min(s.p);
            hi = hi.max(s.p);
        }
        // A cube, so that children stay cubes and the area criterion means the same everywhere.
        let half = 0.5 * (hi - lo).max_element().max(1e-20);
        let c = 0.5 * (lo + hi);
        let cube = Aabb::new(c - Vec3::splat(half), c + Vec3::splat(half));
        let n = points.len();
        tree.build(&mut points, 0, n, cube, 0);
        tree.points = points;
        tree
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The points, in leaf order.
    pub fn points(&self) -> &[SamplePoint] {
        &self.points
    }

    fn build(&mut self, pts: &mut [SamplePoint], start: usize, end: usize, cell: Aabb, depth: u32) -> u32 {
        let slice = &pts[start..end];
        let mut area = 0.0f32;
        let mut power = Rgb::ZERO;
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        let (mut wsum, mut wp, mut asum_p) = (0.0f64, [0.0f64; 3], [0.0f64; 3]);
        for s in slice {
            area += s.area;
            power += s.power;
            lo = lo.min(s.p);
            hi = hi.max(s.p);
            let w = luminance(s.power).max(0.0) as f64;
            wsum += w;
            for k in 0..3 {
                wp[k] += w * s.p[k] as f64;
                asum_p[k] += s.area as f64 * s.p[k] as f64;
            }
        }
        let centroid = if wsum > 0.0 {
            Vec3::new((wp[0] / wsum) as f32, (wp[1] / wsum) as f32, (wp[2] / wsum) as f32)
        } else {
            let a = (area as f64).max(1e-30);
            Vec3::new((asum_p[0] / a) as f32, (asum_p[1] / a) as f32, (asum_p[2] / a) as f32)
        };
        // Rounding may push the weighted mean a hair outside the tight bounds: keep it inside,
        // which the error bound relies on.
        let centroid = centroid.clamp(lo, hi);
        let index = self.nodes.len() as u32;
        self.nodes.push(Node {
            bounds: Aabb::new(lo, hi),
            centroid,
            area,
            power,
            children: [NONE; 8],
            start: start as u32,
            end: end as u32,
        });
        if end - start <= LEAF_SIZE || depth >= MAX_DEPTH {
            return index;
        }
        // Partition into octants around the cell centre (bit 0: x, bit 1: y, bit 2: z).
        let mid = 0.5 * (cell.min + cell.max);
        let octant =
            |p: Vec3| (p.x >= mid.x) as usize | ((p.y >= mid.y) as usize) << 1 | ((p.z >= mid.z) as usize) << 2;
        pts[start..end].sort_unstable_by_key(|s| octant(s.p));
        let mut bounds = [start; 9];
        for (o, b) in bounds.iter_mut().enumerate().skip(1) {
            *b = start + pts[start..end].partition_point(|s| octant(s.p) < o);
        }
        for o in 0..8 {
            let (a, b) = (bounds[o], bounds[o + 1]);
            if a == b {
                continue;
            }
            let pick = |bit: usize, i: usize| {
                if o & bit != 0 {
                    (mid[i], cell.max[i])
                } else {
                    (cell.min[i], mid[i])
                }
            };
            let (x0, x1) = pick(1, 0);
            let (y0, y1) = pick(2, 1);
            let (z0, z1) = pick(4, 2);
            let child_cell = Aabb::new(Vec3::new(x0, y0, z0), Vec3::new(x1, y1, z1));
            let child = self.build(pts, a, b, child_cell, depth + 1);
            self.nodes[index as usize].children[o] = child;
        }
        index
    }

    /// `sum_i Rd(|x - p_i|) E_i A_i` over every point: the brute-force reference.
    pub fn radiant_exitance_exact(&self, x: Vec3, rd: &impl RadialProfile) -> Rgb {
        self.points.iter().fold(Rgb::ZERO, |acc, s| {
            acc + rd.rd_squared((x - s.p).length_squared()) * s.power
        })
    }

    /// The hierarchical sum at `x` with threshold `epsilon` (see the module docs).
    pub fn radiant_exitance(&self, x: Vec3, rd: &impl RadialProfile, epsilon: f32) -> Rgb {
        self.traverse::<false, _>(x, rd, epsilon).0
    }

    /// The hierarchical sum and a guaranteed bound on its error, per channel.
    pub fn radiant_exitance_bounded(&self, x: Vec3, rd: &impl RadialProfile, epsilon: f32) -> (Rgb, Rgb) {
        self.traverse::<true, _>(x, rd, epsilon)
    }

    /// Per node then per light, the powers of `lights` (trees over the same points in the
    /// same order as this one, so with the same nodes: the partition depends on positions
    /// only), and the same per point in leaf order: the tables of
    /// [`Self::radiant_exitance_by_light`].
    pub fn light_powers(&self, lights: &[Octree]) -> LightPowers {
        assert!(lights.iter().all(|l| l.nodes.len() == self.nodes.len()));
        let k = lights.len();
        LightPowers {
            lights: k,
            nodes: (0..self.nodes.len() * k)
                .map(|i| lights[i % k].nodes[i / k].power)
                .collect(),
            points: (0..self.points.len() * k)
                .map(|i| lights[i % k].points[i / k].power)
                .collect(),
        }
    }

    /// The hierarchical sum at `x` split by light: `out[k]` gets light `k`'s part. The
    /// traversal, its clusters and their centroids are this tree's, each weighted by each
    /// light's power from `powers` ([`Self::light_powers`]), so the parts sum to
    /// [`Self::radiant_exitance`] up to rounding when the lights' powers sum to this tree's.
    pub fn radiant_exitance_by_light(
        &self,
        x: Vec3,
        rd: &impl RadialProfile,
        epsilon: f32,
        powers: &LightPowers,
        out: &mut [Rgb],
    ) {
        let k = powers.lights;
        debug_assert!(out.len() == k && powers.nodes.len() == self.nodes.len() * k);
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = [0u32; STACK];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let i = stack[top] as usize;
            let node = &self.nodes[i];
            if !node.bounds.contains(x) {
                let d2 = (x - node.centroid).length_squared();
                if node.area < epsilon * d2 {
                    let w = rd.rd_squared(d2);
                    for (o, p) in out.iter_mut().zip(&powers.nodes[i * k..(i + 1) * k]) {
                        *o += w * *p;
                    }
                    continue;
                }
            }
            if node.children.iter().all(|&c| c == NONE) {
                for j in node.start as usize..node.end as usize {
                    let w = rd.rd_squared((x - self.points[j].p).length_squared());
                    for (o, p) in out.iter_mut().zip(&powers.points[j * k..(j + 1) * k]) {
                        *o += w * *p;
                    }
                }
                continue;
            }
            for &c in &node.children {
                if c != NONE {
                    stack[top] = c;
                    top += 1;
                }
            }
        }
    }

    fn traverse<const BOUND: bool, P: RadialProfile>(&self, x: Vec3, rd: &P, epsilon: f32) -> (Rgb, Rgb) {
        let mut sum = Rgb::ZERO;
        let mut bound = Rgb::ZERO;
        if self.nodes.is_empty() {
            return (sum, bound);
        }
        let mut stack = [0u32; STACK];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if !node.bounds.contains(x) {
                let d2 = (x - node.centroid).length_squared();
                if node.area < epsilon * d2 {
                    sum += rd.rd_squared(d2) * node.power;
                    if BOUND {
                        let near = (node.bounds.min - x).max(x - node.bounds.max).max(Vec3::ZERO);
                        let far = (x - node.bounds.min).abs().max((node.bounds.max - x).abs());
                        let spread = rd.rd_squared(near.length_squared()) - rd.rd_squared(far.length_squared());
                        bound += spread.max(Rgb::ZERO) * node.power;
                    }
                    continue;
                }
            }
            if node.children.iter().all(|&c| c == NONE) {
                for s in &self.points[node.start as usize..node.end as usize] {
                    sum += rd.rd_squared((x - s.p).length_squared()) * s.power;
                }
                continue;
            }
            for &c in &node.children {
                if c != NONE {
                    stack[top] = c;
                    top += 1;
                }
            }
        }
        (sum, bound)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Pcg32;

    fn cloud(n: usize, seed: u64, on_sphere: bool) -> Vec<SamplePoint> {
        let mut rng = Pcg32::new(seed, 11);
        (0..n)
            .map(|_| {
                let u = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
                let p = if on_sphere {
                    crate::sampling::uniform_sphere(u.truncate()) * 2.0
                } else {
                    u * 3.0 - Vec3::splat(1.5)
                };
                // Some points unlit, as on a shadowed side.
                let lit = if rng.next_f32() < 0.3 { 0.0 } else { 1.0 };
                SamplePoint {
                    p,
                    area: 16.0 * std::f32::consts::PI / n as f32,
                    power: Rgb::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * lit * 0.01,
                }
            })
            .collect()
    }

    fn profiles() -> [Dipole; 3] {
        [
            // skin1 at 10 mm per unit, spectralon, and a strongly absorbing medium.
            Dipole::new(Rgb::new(0.32, 1.7, 4.8), Rgb::new(7.4, 8.8, 10.1), 0.0, 1.3),
            Dipole::new(Rgb::ZERO, Rgb::new(11.6, 20.4, 14.9), 0.0, 1.3),
            Dipole::new(Rgb::splat(5.0), Rgb::splat(1.0), 0.0, 1.5),
        ]
    }

    #[test]
    fn hierarchical_sum_is_within_its_error_bound_of_the_brute_force_sum() {
        for (seed, on_sphere) in [(1u64, true), (2, false), (3, true)] {
            let tree = Octree::new(cloud(3000, seed, on_sphere));
            let mut rng = Pcg32::new(seed, 5);
            for rd in profiles() {
                for _ in 0..40 {
                    let x =
                        (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - Vec3::ONE).normalize() * 2.0;
                    let exact = tree.radiant_exitance_exact(x, &rd);
                    for eps in [0.01f32, 0.1, 1.0] {
                        let (h, bound) = tree.radiant_exitance_bounded(x, &rd, eps);
                        assert!(h.is_finite() && bound.is_finite() && h.min_element() >= 0.0);
                        assert_eq!(h, tree.radiant_exitance(x, &rd, eps));
                        // Summation order differs: allow float rounding on top of the bound.
                        let err = (h - exact).abs();
                        assert!(
                            err.cmple(bound + exact * 1e-4 + Rgb::splat(1e-30)).all(),
                            "eps {eps}: {h} vs {exact}, bound {bound}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn zero_threshold_is_the_brute_force_sum_and_error_falls_with_threshold() {
        let tree = Octree::new(cloud(5000, 9, true));
        let rd = profiles()[0];
        let x = Vec3::new(0.0, 0.0, 2.0);
        let exact = tree.radiant_exitance_exact(x, &rd);
        let (h0, b0) = tree.radiant_exitance_bounded(x, &rd, 0.0);
        // Same terms, different summation order: f32 rounding only.
        assert!((h0 - exact).abs().cmple(exact * 1e-4).all(), "{h0} vs {exact}");
        assert_eq!(b0, Rgb::ZERO);
        let mut prev = f32::INFINITY;
        for eps in [1.0f32, 0.3, 0.1, 0.03, 0.01] {
            let (_, b) = tree.radiant_exitance_bounded(x, &rd, eps);
            assert!(b.max_element() <= prev * (1.0 + 1e-5), "eps {eps}");
            prev = b.max_element();
        }
    }

    /// Split by light over trees of the same points, the parts sum to the whole sum.
    #[test]
    fn sums_by_light_add_up_to_the_sum() {
        let pts = cloud(3000, 5, true);
        let (a, b): (Vec<_>, Vec<_>) = pts
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let f = (i % 7) as f32 / 6.0;
                (
                    SamplePoint {
                        power: s.power * f,
                        ..*s
                    },
                    SamplePoint {
                        power: s.power * (1.0 - f),
                        ..*s
                    },
                )
            })
            .unzip();
        let whole = Octree::new(pts);
        let lights = whole.light_powers(&[Octree::new(a), Octree::new(b)]);
        for rd in profiles() {
            for x in [
                Vec3::new(0.3, 0.2, 0.93),
                Vec3::new(-0.9, 0.1, 0.4),
                Vec3::new(0.0, 0.0, -1.0),
            ] {
                for eps in [0.0, 0.05, 1.0] {
                    let mut out = [Rgb::ZERO; 2];
                    whole.radiant_exitance_by_light(x, &rd, eps, &lights, &mut out);
                    let m = whole.radiant_exitance(x, &rd, eps);
                    let err = (out[0] + out[1] - m).abs().max_element();
                    assert!(err <= 1e-5 * m.max_element(), "{} + {} vs {m}", out[0], out[1]);
                    assert!(out[0].min_element() > 0.0 && out[1].min_element() > 0.0);
                }
            }
        }
    }

    #[test]
    fn degenerate_clouds_are_fine() {
        let rd = profiles()[1];
        assert_eq!(
            Octree::new(Vec::new()).radiant_exitance(Vec3::ZERO, &rd, 0.1),
            Rgb::ZERO
        );
        // Many coincident points: depth limit, one leaf, still exact.
        let same = vec![
            SamplePoint {
                p: Vec3::ONE,
                area: 0.1,
                power: Rgb::ONE,
            };
            100
        ];
        let tree = Octree::new(same);
        let x = Vec3::new(3.0, 1.0, 1.0);
        let h = tree.radiant_exitance(x, &rd, 0.5);
        let e = tree.radiant_exitance_exact(x, &rd);
        assert!((h - e).abs().max_element() <= 1e-5 * e.max_element());
    }
}
/// Prints the measured error of the hierarchical sum against brute force (not a check):
/// `cargo test --lib octree::error_table -- --ignored --nocapture`.
#[cfg(test)]
mod error_table {
    use super::*;
    use crate::integrator::dipole_points::fibonacci_directions;

    #[test]
    #[ignore = "prints a table for the docs"]
    fn print_error_against_brute_force() {
        let n = 100_000;
        let area = 4.0 * std::f32::consts::PI / n as f32;
        let pts = fibonacci_directions(n)
            .map(|d| SamplePoint {
                p: d,
                area,
                power: Rgb::ONE * d.z.max(0.0) * area,
            })
            .collect();
        let tree = Octree::new(pts);
        // Unit sphere lit from +z; skin1 at 10 mm per unit and marble at 1 mm per unit.
        let media = [
            (
                "skin1 x10",
                Dipole::new(Rgb::new(0.32, 1.7, 4.8), Rgb::new(7.4, 8.8, 10.1), 0.0, 1.3),
            ),
            (
                "marble x1",
                Dipole::new(Rgb::new(0.0021, 0.0041, 0.0071), Rgb::new(2.19, 2.62, 3.0), 0.0, 1.5),
            ),
        ];
        for (name, rd) in media {
            for eps in [0.01f32, 0.05, 0.1, 0.3, 1.0] {
                let (mut lit, mut dark) = (0.0f32, 0.0f32);
                for q in fibonacci_directions(256) {
                    let e = tree.radiant_exitance_exact(q, &rd);
                    let h = tree.radiant_exitance(q, &rd, eps);
                    let rel = ((h - e) / e.max(Rgb::splat(1e-30))).abs().max_element();
                    if q.z > 0.3 {
                        lit = lit.max(rel);
                    } else if e.min_element() > 0.0 {
                        dark = dark.max(rel);
                    }
                }
                println!("{name} eps {eps}: worst relative error lit (z > 0.3) {lit:.2e}, elsewhere {dark:.2e}");
            }
        }
    }
}
