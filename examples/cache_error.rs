//! Prints the cached-vs-procedural density error of the default scene's fbm at several cache
//! resolutions (100,000 random points inside the sphere). `cargo run --release --example cache_error`.
use glam::Vec3;
use translucent::field::grid::bake::bake;
use translucent::geometry::Aabb;
use translucent::sampling::Pcg32;
use translucent::scene::{parse_scene, DEFAULT_SCENE};

fn main() {
    let scene = parse_scene("default", DEFAULT_SCENE).unwrap().scene;
    let m = scene.objects()[0].medium().unwrap();
    let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    let ball = |b: &Aabb| Vec3::ZERO.clamp(b.min, b.max).length() <= 1.0;
    for n in [96u32, 128, 160, 192, 256, 320, 384] {
        let h = 2.0 / n as f32;
        let (g, _) = bake::<f32>(&bounds, h, 0.0, |p| m.density().eval(p), ball, None).unwrap();
        let mut rng = Pcg32::new(5, 0);
        let (mut sum, mut max, mut k) = (0.0f64, 0.0f32, 0);
        while k < 100_000 {
            let p = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
            if p.length() >= 1.0 {
                continue;
            }
            k += 1;
            let e = (g.sample(p) - m.density().eval(p)).abs();
            sum += e as f64;
            max = max.max(e);
        }
        println!(
            "resolution {n:4}: mean abs error {:.3e}, max abs error {:.3e}",
            sum / k as f64,
            max
        );
    }
}
