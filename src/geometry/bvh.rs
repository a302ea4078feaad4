//! Bounding volume hierarchy over primitive boxes: closest-hit, any-hit and all-hits queries.
//! World space, scene units.
//!
//! Built with the `obvhs` crate (PLOC builder, Meister and Bittner 2018, with reinsertion
//! optimisation, converted to an 8-wide compressed BVH, Ylitie et al. 2017). It was chosen
//! over a hand-written binned-SAH BVH because it depends on our glam (0.34, within its
//! `>=0.33, <0.35`), builds deterministically without its `parallel` feature (so images do
//! not depend on the thread count), and keeps the primitive test in our hands: traversal
//! calls a closure with a primitive index, so the watertight test of [`super::triangle`] is
//! the only ray-primitive test in the renderer.
//!
//! Robustness: obvhs's slab test has no rounding allowance (pbrt-v4 scales the far slab by
//! `1 + 2 gamma(3)`), so a triangle lying in a box face could be culled by a ray grazing that
//! face. Primitive boxes are therefore grown by a relative margin ([`BOX_PAD`]) before the
//! build; the compressed nodes round outward on top of that.

use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb as ObAabb;
use obvhs::cwbvh::builder::build_cwbvh;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray as ObRay, RayHit};
use obvhs::{Boundable, BvhBuildParams};

use super::aabb::Aabb;

/// Relative growth of each primitive box, times the largest coordinate magnitude (many times
/// the f32 rounding of a slab test, far below any feature size).
pub const BOX_PAD: f32 = 1e-5;

struct Padded(ObAabb);

impl Boundable for Padded {
    fn aabb(&self) -> ObAabb {
        self.0
    }
}

/// A BVH over `n` primitives, each known only by its index and box.
pub struct Bvh {
    tree: Option<CwBvh>,
}

impl std::fmt::Debug for Bvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let nodes = self.tree.as_ref().map_or(0, |t| t.nodes.len());
        write!(f, "Bvh {{ nodes: {nodes} }}")
    }
}

impl Bvh {
    /// Builds the hierarchy over `boxes` (primitive `i` has box `boxes[i]`).
    pub fn build(boxes: &[Aabb]) -> Bvh {
        if boxes.is_empty() {
            return Bvh { tree: None };
        }
        let prims: Vec<Padded> = boxes
            .iter()
            .map(|b| {
                let pad = BOX_PAD * (1.0 + b.min.abs().max(b.max.abs()).max_element());
                Padded(ObAabb::new(
                    Vec3A::from(b.min - Vec3::splat(pad)),
                    Vec3A::from(b.max + Vec3::splat(pad)),
                ))
            })
            .collect();
        let tree = build_cwbvh(&prims, BvhBuildParams::medium_build(), &mut Duration::default());
        Bvh { tree: Some(tree) }
    }

    fn ray(o: Vec3, d: Vec3, t_max: f32) -> ObRay {
        // `+ 0.0` turns negative zeros into positive ones: obvhs's slab test misses boxes for
        // an axis-aligned direction with a -0.0 component (found with a shadow ray along +z
        // whose direction came out as (-0, -0, 1)).
        ObRay::new(Vec3A::from(o), Vec3A::from(d + Vec3::ZERO), 0.0, t_max)
    }

    /// The closest primitive hit with `t < t_max`: `hit(i, t_best)` tests primitive `i` and
    /// returns its `t` when it is hit before `t_best`. Returns the primitive and its `t`.
    #[inline]
    pub fn closest(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        mut hit: impl FnMut(usize, f32) -> Option<f32>,
    ) -> Option<(usize, f32)> {
        let tree = self.tree.as_ref()?;
        let mut rh = RayHit::none();
        let found = tree.ray_traverse(Self::ray(o, d, t_max), &mut rh, |r, id| {
            hit(tree.primitive_indices[id] as usize, r.tmax).unwrap_or(f32::INFINITY)
        });
        found.then(|| (tree.primitive_indices[rh.primitive_id as usize] as usize, rh.t))
    }

    /// True when any primitive is hit with `t < t_max` (stops at the first one found).
    #[inline]
    pub fn any(&self, o: Vec3, d: Vec3, t_max: f32, mut hit: impl FnMut(usize, f32) -> Option<f32>) -> bool {
        let Some(tree) = self.tree.as_ref() else {
            return false;
        };
        !tree.ray_traverse_miss(Self::ray(o, d, t_max), |r, id| {
            hit(tree.primitive_indices[id] as usize, r.tmax).unwrap_or(f32::INFINITY)
        })
    }

    /// Calls `visit(i)` for every primitive whose box the ray meets before `t_max` (each
    /// primitive once), for queries that need every crossing, such as parity counts.
    #[inline]
    pub fn for_each_candidate(&self, o: Vec3, d: Vec3, t_max: f32, mut visit: impl FnMut(usize)) {
        let Some(tree) = self.tree.as_ref() else {
            return;
        };
        tree.ray_traverse_anyhit(Self::ray(o, d, t_max), |_, id| {
            visit(tree.primitive_indices[id] as usize)
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::triangle::RayTri;
    use crate::sampling::Pcg32;

    fn random_soup(rng: &mut Pcg32, n: usize) -> Vec<[Vec3; 3]> {
        let mut v = || Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 4.0 - 2.0;
        (0..n)
            .map(|_| {
                let c = v();
                [c, c + v() * 0.3, c + v() * 0.3]
            })
            .collect()
    }

    fn boxes(tris: &[[Vec3; 3]]) -> Vec<Aabb> {
        tris.iter()
            .map(|t| Aabb::new(t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2])))
            .collect()
    }

    /// The BVH's closest hit equals a brute-force loop over all triangles, for random rays
    /// and random triangle soups of several sizes (including one triangle); any-hit agrees.
    #[test]
    fn closest_hit_equals_brute_force() {
        let mut rng = Pcg32::new(11, 5);
        for n in [1usize, 2, 7, 100, 2000] {
            let tris = random_soup(&mut rng, n);
            let bvh = Bvh::build(&boxes(&tris));
            for _ in 0..500 {
                let o = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 8.0 - 4.0;
                let d = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5).normalize();
                let rt = RayTri::new(o, d);
                let test = |i: usize, tm: f32| rt.intersect(tris[i][0], tris[i][1], tris[i][2], tm).map(|h| h.t);
                let brute = (0..n)
                    .filter_map(|i| test(i, f32::INFINITY).map(|t| (i, t)))
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                let fast = bvh.closest(o, d, f32::INFINITY, test);
                match (brute, fast) {
                    (None, None) => {}
                    (Some((_, tb)), Some((i, tf))) => {
                        assert_eq!(tb, tf, "n = {n}");
                        assert_eq!(test(i, f32::INFINITY), Some(tf));
                    }
                    other => panic!("n = {n}: brute force and BVH disagree: {other:?}"),
                }
                assert_eq!(bvh.any(o, d, f32::INFINITY, test), brute.is_some());
                if let Some((_, tb)) = brute {
                    assert!(!bvh.any(o, d, tb * 0.999, test));
                }
            }
        }
    }

    #[test]
    fn empty_bvh_hits_nothing() {
        let bvh = Bvh::build(&[]);
        assert!(bvh
            .closest(Vec3::ZERO, Vec3::X, f32::INFINITY, |_, _| Some(1.0))
            .is_none());
        assert!(!bvh.any(Vec3::ZERO, Vec3::X, f32::INFINITY, |_, _| Some(1.0)));
    }

    /// Builds are deterministic (no thread pool, no hashing), so renders do not depend on
    /// when or where the scene was loaded: two builds answer every query identically.
    #[test]
    fn builds_are_deterministic() {
        let mut rng = Pcg32::new(21, 2);
        let tris = random_soup(&mut rng, 500);
        let (a, b) = (Bvh::build(&boxes(&tris)), Bvh::build(&boxes(&tris)));
        for _ in 0..500 {
            let o = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 8.0 - 4.0;
            let d = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5).normalize();
            let rt = RayTri::new(o, d);
            let test = |i: usize, tm: f32| rt.intersect(tris[i][0], tris[i][1], tris[i][2], tm).map(|h| h.t);
            assert_eq!(
                a.closest(o, d, f32::INFINITY, test),
                b.closest(o, d, f32::INFINITY, test)
            );
        }
    }
}
