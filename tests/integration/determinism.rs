//! Images do not depend on the thread count: every pixel draws from its own generator seeded
//! by (scene seed, x, y), so 1 and 2 rayon threads give bit-identical films and equal counts.

use translucent::camera::Camera;
use translucent::render::{render, RenderOutput};
use translucent::scene::{parse_scene, StepRule, DEFAULT_SCENE};

fn render_with_threads(threads: usize) -> RenderOutput {
    let mut loaded = parse_scene("default.toml", DEFAULT_SCENE).unwrap();
    let c = &loaded.desc.camera;
    loaded.scene.camera = Camera::new(c.position.into(), c.look_at.into(), c.up.into(), c.fov, 24, 20);
    loaded.scene.settings.view = StepRule::Count(12);
    loaded.scene.settings.shadow = StepRule::Count(12);
    loaded.scene.settings.spp = 2;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| render(&loaded.scene, None))
}

#[test]
fn one_and_two_threads_give_bit_identical_images() {
    let a = render_with_threads(1);
    let b = render_with_threads(2);
    assert_eq!(a.stats, b.stats);
    assert_eq!(a.film.layers.len(), b.film.layers.len());
    for ((name_a, pa), (name_b, pb)) in a.film.layers.iter().zip(&b.film.layers) {
        assert_eq!(name_a, name_b);
        let bits = |px: &[glam::Vec3]| -> Vec<[u32; 3]> { px.iter().map(|p| p.to_array().map(f32::to_bits)).collect() };
        assert_eq!(bits(pa), bits(pb), "layer {name_a:?} differs");
    }
    assert!(a.stats.shaded_points > 0);
}
