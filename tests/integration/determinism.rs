//! Images do not depend on the thread count: every pixel draws from its own generator seeded
//! by (scene seed, x, y), so 1 and 2 rayon threads give bit-identical films and equal counts.
//! And the counts are exact: with no early termination, every shaded point costs
//! `1 + V (1 + S L)` density evaluations (entry sample, V view steps, S shadow steps to each
//! of L lights), the paper's `V S L` plus the view samples, and the equiangular points'
//! share on top of that with `view_sampling = "mis"`.

use translucent::camera::Camera;
use translucent::prepare::Prepared;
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
    pool.install(|| render(&Prepared::procedural(loaded.scene.clone()), None))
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

#[test]
fn every_shaded_point_costs_one_plus_v_times_one_plus_s_l_density_evaluations() {
    // The default scene's density is at least 0.05, so no step is skipped, and at most 1.5
    // over chords of at most 2, an optical depth below the cut-off ln(1e4) / 2.25 (see
    // `march::cutoff`), so no march stops early.
    // With `view_sampling = "mis"` (the default) each of the L point lights adds E =
    // ceil(V / 2) equiangular points, each costing one density and one colour lookup and one
    // shadow march: `1 + V (1 + S L) + L E (1 + S)`. None is dropped: the density is positive
    // and the whole chord's optical depth is below the cut-off.
    let out = render_with_threads(2);
    let (v, s, l) = (12, 12, 3);
    let e = translucent::integrator::single_scatter::equiangular_samples(v as u32) as u64;
    assert_eq!(e, 6);
    assert!(out.stats.shaded_points > 0);
    assert_eq!(
        out.stats.density_evals,
        out.stats.shaded_points * (1 + v * (1 + s * l) + l * e * (1 + s))
    );
    // The colour function is counted as noise, not as density: one per view and equiangular
    // point.
    assert_eq!(
        out.stats.noise_evals,
        out.stats.density_evals + out.stats.shaded_points * (v + l * e)
    );
    // The view strata alone: the paper's count.
    let mut loaded = parse_scene("default.toml", DEFAULT_SCENE).unwrap();
    let c = &loaded.desc.camera;
    loaded.scene.camera = Camera::new(c.position.into(), c.look_at.into(), c.up.into(), c.fov, 8, 6);
    loaded.scene.settings.view = StepRule::Count(12);
    loaded.scene.settings.shadow = StepRule::Count(12);
    loaded.scene.settings.view_sampling = translucent::sampling::ViewSampling::Transmittance;
    let out = render(&Prepared::procedural(loaded.scene), None);
    assert!(out.stats.shaded_points > 0);
    assert_eq!(out.stats.density_evals, out.stats.shaded_points * (1 + v * (1 + s * l)));
}

/// A pixel's value depends on nothing but the pixel: rendering the pixels one by one in
/// reverse order, or column by column, gives the parallel render's bits, under both samplers.
#[test]
fn pixels_do_not_depend_on_the_order_they_are_rendered_in() {
    use translucent::integrator::aovs::AovPixel;
    use translucent::render::render_pixel;
    use translucent::sampling::SamplerKind;
    use translucent::stats::Stats;
    for sampler in [SamplerKind::Sobol, SamplerKind::Independent] {
        let mut loaded = parse_scene("default.toml", DEFAULT_SCENE).unwrap();
        let c = &loaded.desc.camera;
        let (w, h) = (10u32, 8u32);
        loaded.scene.camera = Camera::new(c.position.into(), c.look_at.into(), c.up.into(), c.fov, w, h);
        loaded.scene.settings.view = StepRule::Count(6);
        loaded.scene.settings.shadow = StepRule::Count(6);
        loaded.scene.settings.sampler = sampler;
        let prepared = Prepared::procedural(loaded.scene);
        let parallel = render(&prepared, None).film.layers[0].1.clone();
        let bits = |p: glam::Vec3| p.to_array().map(f32::to_bits);
        let mut stats = Stats::default();
        for y in (0..h).rev() {
            for x in (0..w).rev() {
                let mut aov = AovPixel::new(prepared.scene(), prepared.scene().settings.aovs);
                let l = render_pixel(&prepared, x, y, &mut stats, &mut aov).combined();
                assert_eq!(bits(l), bits(parallel[(y * w + x) as usize]), "{sampler:?} ({x}, {y})");
            }
        }
        for x in 0..w {
            for y in 0..h {
                let mut aov = AovPixel::new(prepared.scene(), prepared.scene().settings.aovs);
                let l = render_pixel(&prepared, x, y, &mut stats, &mut aov).combined();
                assert_eq!(bits(l), bits(parallel[(y * w + x) as usize]), "{sampler:?} ({x}, {y})");
            }
        }
    }
}
