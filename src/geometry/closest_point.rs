//! The closest point of a triangle mesh to a point: the query behind texture fields (a point
//! inside a mesh takes the texture at the UV of its nearest surface point). Any space the
//! triangles are given in (texture fields use the mesh's field space, its model file's
//! coordinates), scene units.
//!
//! The triangle test is Ericson's (Real-Time Collision Detection, 2005, section 5.1.5): the
//! Voronoi region of the point among the triangle's vertices, edges and face, giving the
//! point and its barycentrics. The hierarchy is a small binary BVH of its own (median split
//! of the centroids on the longest axis, leaves of up to [`LEAF`] triangles), searched
//! nearest box first with the best squared distance as the bound. `obvhs` (the ray BVH of
//! [`super::bvh`]) offers ray traversal only: its 8-wide compressed nodes quantise child boxes
//! against a parent, and a distance search over them would need the decoding that its
//! traversal keeps private, so a 60-line tree here is simpler and exact.

use glam::{Vec2, Vec3};

use super::aabb::Aabb;

/// Most triangles in a leaf.
const LEAF: usize = 4;

/// The closest point of one triangle `(a, b, c)` to `p`, with its barycentrics (weights of
/// `a`, `b`, `c`).
pub fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> (Vec3, [f32; 3]) {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, [1.0 - v, v, 0.0]);
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, [0.0, 1.0 - w, w]);
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (a + ab * v + ac * w, [1.0 - v - w, v, w])
}

/// The nearest surface point found by [`Surface::closest`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    /// The point on the surface.
    pub point: Vec3,
    /// Its triangle.
    pub triangle: usize,
    /// Its barycentrics in that triangle.
    pub bary: [f32; 3],
    /// Distance from the query point, scene units.
    pub distance: f32,
}

enum Node {
    Leaf { boxed: Aabb, first: u32, count: u32 },
    Inner { boxed: Aabb, left: u32, right: u32 },
}

impl Node {
    fn bounds(&self) -> &Aabb {
        match self {
            Node::Leaf { boxed, .. } | Node::Inner { boxed, .. } => boxed,
        }
    }
}

/// Triangles with optional corner UVs and their distance hierarchy.
pub struct Surface {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    uvs: Option<Vec<[Vec2; 3]>>,
    order: Vec<u32>,
    nodes: Vec<Node>,
}

impl std::fmt::Debug for Surface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Surface")
            .field("triangles", &self.triangles.len())
            .field("uvs", &self.uvs.is_some())
            .finish()
    }
}

fn box_of(ps: [Vec3; 3]) -> Aabb {
    Aabb::new(ps[0].min(ps[1]).min(ps[2]), ps[0].max(ps[1]).max(ps[2]))
}

fn distance2_to_box(p: Vec3, b: &Aabb) -> f32 {
    (b.min - p).max(p - b.max).max(Vec3::ZERO).length_squared()
}

impl Surface {
    /// The surface of `triangles` over `positions` (indices checked by the caller, such as
    /// [`super::Mesh::new`]); `uvs`, when given, parallel to `triangles`. Panics on an empty
    /// triangle list.
    pub fn new(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>, uvs: Option<Vec<[Vec2; 3]>>) -> Surface {
        assert!(!triangles.is_empty(), "a surface needs a triangle");
        let mut s = Surface {
            order: (0..triangles.len() as u32).collect(),
            positions,
            triangles,
            uvs,
            nodes: Vec::new(),
        };
        let centroids: Vec<Vec3> = (0..s.triangles.len())
            .map(|i| s.triangle(i).iter().sum::<Vec3>() / 3.0)
            .collect();
        let mut order = std::mem::take(&mut s.order);
        s.build(&mut order, 0, &centroids);
        s.order = order;
        s
    }

    /// The vertices of triangle `i`.
    #[inline]
    pub fn triangle(&self, i: usize) -> [Vec3; 3] {
        self.triangles[i].map(|k| self.positions[k as usize])
    }

    /// The UV of triangle `i` at barycentrics `b`, `None` without UVs.
    #[inline]
    pub fn uv(&self, i: usize, b: [f32; 3]) -> Option<Vec2> {
        let c = self.uvs.as_ref()?[i];
        Some(c[0] * b[0] + c[1] * b[1] + c[2] * b[2])
    }

    /// True when the surface has UVs.
    pub fn has_uvs(&self) -> bool {
        self.uvs.is_some()
    }

    /// The unit geometric normal of triangle `i` (by its winding).
    pub fn normal(&self, i: usize) -> Vec3 {
        let [a, b, c] = self.triangle(i);
        (b - a).cross(c - a).normalize_or_zero()
    }

    /// The ratio of triangle `i`'s UV area to its area (UV units squared per scene unit
    /// squared), 0 without UVs: the scale that turns a length on the surface into a
    /// footprint in the texture.
    pub fn uv_per_area(&self, i: usize) -> f32 {
        let Some(uv) = self.uvs.as_ref().map(|u| u[i]) else {
            return 0.0;
        };
        let [a, b, c] = self.triangle(i);
        let area = (b - a).cross(c - a).length();
        let (e1, e2) = (uv[1] - uv[0], uv[2] - uv[0]);
        let uv_area = (e1.x * e2.y - e1.y * e2.x).abs();
        if area > 0.0 {
            uv_area / area
        } else {
            0.0
        }
    }

    /// A hash of the UVs' bit patterns (for cache keys), 0 without UVs.
    pub fn uv_hash(&self) -> u64 {
        let mut h = xxhash_rust::xxh3::Xxh3::new();
        for c in self.uvs.iter().flatten().flatten() {
            h.update(&c.x.to_bits().to_le_bytes());
            h.update(&c.y.to_bits().to_le_bytes());
        }
        h.digest()
    }

    fn build(&mut self, order: &mut [u32], first: usize, centroids: &[Vec3]) -> u32 {
        let boxed = order.iter().fold(box_of(self.triangle(order[0] as usize)), |b, &i| {
            let t = box_of(self.triangle(i as usize));
            Aabb::new(b.min.min(t.min), b.max.max(t.max))
        });
        let index = self.nodes.len() as u32;
        if order.len() <= LEAF {
            self.nodes.push(Node::Leaf {
                boxed,
                first: first as u32,
                count: order.len() as u32,
            });
            return index;
        }
        self.nodes.push(Node::Leaf {
            boxed,
            first: 0,
            count: 0,
        });
        let (lo, hi) = order.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &i| {
            (lo.min(centroids[i as usize]), hi.max(centroids[i as usize]))
        });
        let axis = (hi - lo).max_position();
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |&a, &b| {
            centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
        });
        let (l, r) = order.split_at_mut(mid);
        let left = self.build(l, first, centroids);
        let right = self.build(r, first + mid, centroids);
        self.nodes[index as usize] = Node::Inner { boxed, left, right };
        index
    }

    /// The nearest point of the surface to `p`. Ties keep the triangle met first, and the
    /// search order depends on `p` and the tree only, so the answer is deterministic.
    pub fn closest(&self, p: Vec3) -> Nearest {
        let mut best = (f32::INFINITY, 0usize, Vec3::ZERO, [0.0; 3]);
        let mut stack = vec![0u32];
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n as usize];
            if distance2_to_box(p, node.bounds()) >= best.0 {
                continue;
            }
            match *node {
                Node::Leaf { first, count, .. } => {
                    for &t in &self.order[first as usize..(first + count) as usize] {
                        let [a, b, c] = self.triangle(t as usize);
                        let (q, bary) = closest_on_triangle(p, a, b, c);
                        let d2 = (q - p).length_squared();
                        if d2 < best.0 {
                            best = (d2, t as usize, q, bary);
                        }
                    }
                }
                Node::Inner { left, right, .. } => {
                    let dl = distance2_to_box(p, self.nodes[left as usize].bounds());
                    let dr = distance2_to_box(p, self.nodes[right as usize].bounds());
                    // The nearer child is popped first.
                    if dl <= dr {
                        stack.extend([right, left]);
                    } else {
                        stack.extend([left, right]);
                    }
                }
            }
        }
        Nearest {
            point: best.2,
            triangle: best.1,
            bary: best.3,
            distance: best.0.sqrt(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::tessellate::torus;
    use crate::sampling::Pcg32;

    /// The hierarchy's answer is the brute-force minimum over every triangle, and the point
    /// is its barycentric combination.
    #[test]
    fn closest_point_equals_brute_force() {
        let data = torus(1.5, 0.5, 30, 14);
        let s = Surface::new(data.positions.clone(), data.triangles.clone(), None);
        let mut rng = Pcg32::new(3, 5);
        for _ in 0..500 {
            let p = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 6.0 - 3.0;
            let brute = (0..data.triangles.len())
                .map(|i| {
                    let [a, b, c] = s.triangle(i);
                    (closest_on_triangle(p, a, b, c).0 - p).length()
                })
                .fold(f32::INFINITY, f32::min);
            let n = s.closest(p);
            assert!((n.distance - brute).abs() < 1e-5, "{p}: {} vs {brute}", n.distance);
            let [a, b, c] = s.triangle(n.triangle);
            let q = a * n.bary[0] + b * n.bary[1] + c * n.bary[2];
            assert!((q - n.point).length() < 1e-5);
        }
    }

    /// Each Voronoi region of the triangle: vertex, edge and face points.
    #[test]
    fn triangle_regions() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        assert_eq!(
            closest_on_triangle(Vec3::new(-1.0, -1.0, 0.5), a, b, c).1,
            [1.0, 0.0, 0.0]
        );
        let (q, w) = closest_on_triangle(Vec3::new(0.5, -2.0, 0.0), a, b, c);
        assert_eq!((q, w), (Vec3::new(0.5, 0.0, 0.0), [0.5, 0.5, 0.0]));
        let (q, _) = closest_on_triangle(Vec3::new(0.2, 0.3, 4.0), a, b, c);
        assert!((q - Vec3::new(0.2, 0.3, 0.0)).length() < 1e-6);
        let (q, _) = closest_on_triangle(Vec3::new(1.0, 1.0, 0.0), a, b, c);
        assert!((q - Vec3::new(0.5, 0.5, 0.0)).length() < 1e-6);
    }
}
