//! What several benchmarks share (each bench is a crate of its own and includes this by
//! `mod common;`): the camera rays of a scene that hit an object, and shading a set of them
//! one shaded point each.

use std::hint::black_box;

use glam::Vec2;
use translucent::geometry::Ray;
use translucent::prepare::Prepared;
use translucent::sampling::Pcg32;
use translucent::scene::Scene;
use translucent::stats::Stats;

/// Camera rays through an `n` x `n` grid of pixel centres that hit an object.
pub fn rays(scene: &Scene, n: u32) -> Vec<Ray> {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut v = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let r = scene
                .camera
                .ray(w * (2 * i + 1) / (2 * n), h * (2 * j + 1) / (2 * n), Vec2::splat(0.5));
            if scene.intersect(&r, 0.0, f32::INFINITY).is_some() {
                v.push(r);
            }
        }
    }
    v
}

/// Shades the first point along each ray of `rays` (one generator, seeded alike every call),
/// returning the counters.
pub fn shade_all(prepared: &Prepared, rays: &[Ray]) -> Stats {
    let mut stats = Stats::default();
    let mut rng = Pcg32::new(1, 1);
    for r in rays {
        black_box(prepared.shade_point(r, &mut rng, &mut stats));
    }
    stats
}
