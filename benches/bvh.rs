//! BVH and mesh benchmarks on the Stanford bunny (volumes/bunny.obj, 3674 triangles): BVH
//! build time, closest-hit and any-hit (shadow) rays per second, and the single-scattering
//! cost per shaded point of the bunny scene against the same scene with an analytic sphere.
//!
//!   cargo bench --bench bvh

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::Vec3;
use translucent::geometry::aabb::Aabb;
use translucent::geometry::bvh::Bvh;
use translucent::geometry::mesh::{Mesh, MeshData};
use translucent::geometry::obj::load_obj;
use translucent::geometry::sphere::Sphere;
use translucent::geometry::{Ray, Shape};
use translucent::prepare::Prepared;
use translucent::sampling::Pcg32;
use translucent::scene::parse_scene;
use translucent::stats::Stats;

fn volumes() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/volumes"))
}

fn bunny() -> MeshData {
    load_obj(&volumes().join("bunny.obj")).expect("volumes/bunny.obj")
}

/// Rays from a sphere around the mesh toward random points of its bounds: most hit.
fn rays(mesh: &Mesh, n: usize) -> Vec<Ray> {
    let b = mesh.bounds();
    let (c, r) = ((b.min + b.max) * 0.5, b.extent().length());
    let mut rng = Pcg32::new(1, 1);
    let v = |rng: &mut Pcg32| Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
    (0..n)
        .map(|_| {
            let o = c + (v(&mut rng) * 2.0 - 1.0).normalize_or(Vec3::X) * r;
            let target = b.min + v(&mut rng) * b.extent();
            Ray::new(o, (target - o).normalize())
        })
        .collect()
}

fn bench_bvh(c: &mut Criterion) {
    let data = bunny();
    let boxes: Vec<Aabb> = data
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| data.positions[i as usize]);
            Aabb::new(a.min(b).min(c), a.max(b).max(c))
        })
        .collect();
    c.bench_function("bvh_build_bunny", |b| b.iter(|| Bvh::build(black_box(&boxes))));
    c.bench_function("mesh_new_bunny", |b| {
        b.iter(|| Mesh::new(black_box(data.clone()), Vec3::ZERO).unwrap())
    });

    let (mesh, _) = Mesh::new(data, Vec3::ZERO).unwrap();
    let rays = rays(&mesh, 10_000);
    let mut g = c.benchmark_group("bunny_rays");
    g.throughput(Throughput::Elements(rays.len() as u64));
    g.bench_function("closest_hit", |b| {
        b.iter(|| {
            rays.iter()
                .filter(|r| mesh.intersect(r, 0.0, f32::INFINITY).is_some())
                .count()
        })
    });
    g.bench_function("any_hit", |b| {
        b.iter(|| rays.iter().filter(|r| mesh.occluded(r, 0.0, f32::INFINITY)).count())
    });
    // Points spread over the bounding box, where the inside test must cast its rays.
    let (lo, ext) = (mesh.bounds().min, mesh.bounds().extent());
    let mut rng = Pcg32::new(2, 2);
    let points: Vec<Vec3> = (0..rays.len())
        .map(|_| lo + Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * ext)
        .collect();
    g.bench_function("inside_test", |b| {
        b.iter(|| points.iter().filter(|&&p| mesh.contains(p)).count())
    });
    g.finish();
}

/// Single scattering per shaded point: the bunny scene (its dipole turned off, so the figure
/// stays the mesh's single-scattering cost), and the same scene with the bunny replaced by an
/// analytic sphere of its bounding radius at equal settings.
fn bench_shading(c: &mut Criterion) {
    let path = volumes().join("bunny.toml");
    let src = std::fs::read_to_string(&path).expect("volumes/bunny.toml");
    let src = src.replace("multiple_scattering = \"dipole\"", "multiple_scattering = \"none\"");
    let loaded = parse_scene(&path.display().to_string(), &src).expect("volumes/bunny.toml");
    let bunny_scene = loaded.scene;
    let mut sphere_scene = bunny_scene.clone();
    let b = bunny_scene.objects()[0].shape().bounds().unwrap();
    sphere_scene.edit_objects(|o| {
        o[0].set_shape(Shape::Sphere(Sphere {
            centre: (b.min + b.max) * 0.5,
            radius: b.extent().max_element() * 0.5,
        }))
    });
    let mut g = c.benchmark_group("shade_point");
    for (name, scene) in [("bunny", &bunny_scene), ("sphere", &sphere_scene)] {
        // Camera rays through the image centre region that hit the translucent object.
        let cam = &scene.camera;
        let rays: Vec<Ray> = (0..cam.height)
            .step_by(8)
            .flat_map(|y| (0..cam.width).step_by(8).map(move |x| (x, y)))
            .map(|(x, y)| cam.ray(x, y, glam::Vec2::splat(0.5)))
            .filter(|r| scene.intersect(r, 0.0, f32::INFINITY).is_some_and(|h| h.object == 0))
            .collect();
        g.throughput(Throughput::Elements(rays.len() as u64));
        let prepared = Prepared::procedural(scene.clone());
        g.bench_function(name, |bch| {
            bch.iter(|| {
                let mut rng = Pcg32::new(7, 7);
                let mut stats = Stats::default();
                rays.iter()
                    .map(|r| prepared.shade_point(r, &mut rng, &mut stats))
                    .sum::<Vec3>()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_bvh, bench_shading);
criterion_main!(benches);
