//! Issue 27: image textures. Run: `cargo bench --bench texture`.
//!
//! Group `texture_bake`: a generated 2048 x 2048 sRGB PNG (a vein pattern) as the colour of
//! the default scene's unit sphere (lat-long), read and mip-mapped (`load`), and baked into
//! a colour cache at the default resolution (`bake`, voxel size 2 / DEFAULT_CACHE_RESOLUTION,
//! filtered over one voxel, the bake the prepare stage runs).
//!
//! Group `texture_mesh_bake`: the bake on a mesh, where each voxel's texture value needs a
//! closest-point query over the triangles: `volumes/leaf_veins.toml`'s leaf (`leaf_uv.obj`,
//! 6396 triangles, 1.9 x 1.9 x 0.06 in its model space), its 256^2 colour map baked at the
//! default resolution over the bricks the prepare stage bakes (`colour_texture`), beside the
//! same bake of a constant colour (`constant`: the bake's own cost, no field work) and of the
//! default fbm blend (`fbm_blend`: six octaves of noise per voxel). `(texture - constant) /
//! voxels` is the texture field's cost per voxel, closest point included; the voxel count is
//! printed once.
//!
//! Group `texture_render`: the default scene per shaded point (100 view and 100 shadow
//! steps, density cache baked, light caches off), its colour a constant, its fbm blend baked,
//! and the 2048^2 texture baked: a baked texture is read as a trilinear cache lookup like the
//! baked fbm, so the two should cost the same (issue 27's target: within 5 %).

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec3;

use translucent::field::grid::bake::bake;
use translucent::geometry::Aabb;
use translucent::prepare::field_cache::voxel_size;
use translucent::prepare::{prepare, CacheMode, PrepareOptions};
use translucent::scene::{load_scene, parse_scene, Scene, DEFAULT_CACHE_RESOLUTION, DEFAULT_SCENE};
use translucent::texture::{Encoding, Texture};

mod common;
use common::{rays, shade_all};

/// A `n x n` RGB PNG of dark veins (ridges of two sine waves) on a warm ground.
fn write_veins(path: &Path, n: u32) {
    let mut data = Vec::with_capacity((n * n * 3) as usize);
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
            let a = (x * 37.0 + (y * 9.0).sin() * 2.0).sin();
            let b = (y * 23.0 + (x * 13.0).sin() * 3.0).sin();
            let vein = (1.0 - a.abs()).powi(12).max((1.0 - b.abs()).powi(16));
            let c = |ground: f32, dark: f32| ((ground + (dark - ground) * vein) * 255.0) as u8;
            data.extend([c(0.95, 0.45), c(0.85, 0.2), c(0.7, 0.2)]);
        }
    }
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut enc = png::Encoder::new(file, n, n);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header().unwrap().write_image_data(&data).unwrap();
}

fn scene_with_colour(colour: &str) -> Scene {
    let line = DEFAULT_SCENE.lines().find(|l| l.starts_with("colour = ")).unwrap();
    let src = DEFAULT_SCENE.replace(line, &format!("colour = {colour}"));
    parse_scene("default", &src).unwrap().scene
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("veins.png");
    write_veins(&png, 2048);
    let texture = format!("{{ type = \"texture\", path = \"{}\" }}", png.display());

    let mut g = c.benchmark_group("texture_bake");
    g.sample_size(10);
    g.bench_function("load_2048", |b| {
        b.iter(|| black_box(Texture::load(&png, Encoding::Srgb).unwrap()))
    });
    let scene = scene_with_colour(&texture);
    let mut medium = scene.objects()[0].medium().unwrap().clone();
    let h = 2.0 / DEFAULT_CACHE_RESOLUTION as f32;
    medium.set_texture_footprint(h);
    let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    let ball = |b: &Aabb| Vec3::ZERO.clamp(b.min, b.max).length() <= 1.0;
    let colour = medium.colour();
    let (_, stats) = bake::<[f32; 3]>(&bounds, h, Vec3::ONE, |p| colour.eval(p), ball, None).unwrap();
    println!("texture_bake: {} evaluations", stats.evaluations);
    g.bench_function("bake_2048_default_resolution", |b| {
        b.iter(|| {
            let colour = medium.colour();
            black_box(bake::<[f32; 3]>(&bounds, h, Vec3::ONE, |p| colour.eval(p), ball, None).unwrap())
        })
    });
    g.finish();

    mesh_bake(c);

    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().join("cache")),
        ..Default::default()
    };
    let constant = prepare(
        scene_with_colour("{ type = \"constant\", value = [1.0, 0.7, 0.5] }"),
        &opts,
    )
    .unwrap();
    let fbm = prepare(parse_scene("default", DEFAULT_SCENE).unwrap().scene, &opts).unwrap();
    let textured = prepare(scene_with_colour(&texture), &opts).unwrap();
    let rays = rays(constant.scene(), 6);
    let mut g = c.benchmark_group("texture_render");
    g.sample_size(20);
    for (name, p) in [
        ("constant", &constant),
        ("fbm_cached", &fbm),
        ("texture_cached", &textured),
    ] {
        g.bench_function(name, |b| b.iter(|| shade_all(p, &rays)));
    }
    g.finish();
}

/// The colour bakes of `texture_mesh_bake` (see the module doc) on the leaf mesh.
fn mesh_bake(c: &mut Criterion) {
    let leaf = concat!(env!("CARGO_MANIFEST_DIR"), "/volumes/leaf_veins.toml");
    let scene = load_scene(Path::new(leaf)).unwrap().scene;
    let object = &scene.objects()[0];
    let shape = object.shape();
    let h = voxel_size(&scene.settings.cache, shape);
    let mut medium = object.medium().unwrap().clone();
    medium.set_texture_footprint(h);
    let blend = scene_with_colour("{ type = \"fbm_blend\", a = [1.0, 0.7, 0.5], b = [0.6, 0.3, 0.2] }");
    let blend = blend.objects()[0].medium().unwrap().colour().clone();
    // The bricks the prepare stage bakes: those whose world image meets the shape.
    let bounds = shape.object_bounds().unwrap();
    let frame = shape.field_frame();
    let needed = |b: &Aabb| shape.overlaps_box(&frame.world_box(b));
    let colour = medium.colour();
    let (_, stats) = bake::<[f32; 3]>(&bounds, h, Vec3::ONE, |p| colour.eval(p), needed, None).unwrap();
    println!(
        "texture_mesh_bake: voxel {h:.5}, {} evaluations, {} allocated and {} tile bricks",
        stats.evaluations, stats.allocated_bricks, stats.tile_bricks
    );
    let mut g = c.benchmark_group("texture_mesh_bake");
    g.sample_size(10);
    g.bench_function("colour_texture", |b| {
        b.iter(|| black_box(bake::<[f32; 3]>(&bounds, h, Vec3::ONE, |p| colour.eval(p), needed, None).unwrap()))
    });
    g.bench_function("constant", |b| {
        b.iter(|| {
            black_box(bake::<[f32; 3]>(&bounds, h, Vec3::ONE, |_| Vec3::new(1.0, 0.7, 0.5), needed, None).unwrap())
        })
    });
    g.bench_function("fbm_blend", |b| {
        b.iter(|| black_box(bake::<[f32; 3]>(&bounds, h, Vec3::ONE, |p| blend.eval(p), needed, None).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
