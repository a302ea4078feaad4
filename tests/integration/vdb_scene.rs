//! OpenVDB grids in scenes: `type = "vdb"` density and colour fields (values, transforms,
//! errors), a VDB density rendered against the same values in a `.tcache` (bit-identical
//! images), and `translucent bake --format vdb` read back by the reference library.

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{DVec3, IVec3, Vec3};
use translucent::field::grid::file::{read_grid, write_grid};
use translucent::field::grid::CacheKey;
use translucent::field::{ColourField, DensityField};
use translucent::prepare::Prepared;
use translucent::render::render;
use translucent::scene::parse_scene;
use translucent::vdb::{GridTree, Transform, Tree, VdbFile, VdbGrid};

fn volumes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("volumes")
}

/// A scene around one translucent sphere of radius 1.6 with the given fields.
fn sphere_scene(density: &str, colour: &str, resolution: u32) -> String {
    format!(
        r#"
[camera]
position = [0.0, 0.3, 6.0]
fov = 34.0
resolution = [{resolution}, {resolution}]
[render]
view_steps = 24
shadow_steps = 12
spp = 1
[[lights]]
type = "directional"
direction = [0.3, -0.6, 1.0]
irradiance = [3.0, 3.0, 3.0]
[materials.cloud]
type = "translucent"
sigma_t = [8.0, 8.0, 8.0]
albedo = [0.9, 0.9, 0.9]
eta = 1.0
density = {density}
colour = {colour}
[[objects]]
type = "sphere"
radius = 1.6
material = "cloud"
"#
    )
}

/// Writes a small float grid (and a vec3s grid) with `transform` to `path`.
fn write_test_vdb(path: &Path, transform: Transform) -> (Tree<f32>, Tree<Vec3>) {
    let mut pts = Vec::new();
    let mut cols = Vec::new();
    for z in -6..6 {
        for y in -5..7 {
            for x in -9..4 {
                let p = IVec3::new(x, y, z);
                let v = 0.1 + 0.02 * (x + 2 * y + 3 * z + 40) as f32;
                pts.push((p, v));
                cols.push((p, Vec3::new(0.5, 0.25 + 0.01 * (x + 9) as f32, 0.75)));
            }
        }
    }
    let d = Tree::from_active_voxels(0.0f32, pts);
    let c = Tree::from_active_voxels(Vec3::ONE, cols);
    let grids = vec![
        VdbGrid::new("density", transform, GridTree::Float(d.clone().into())),
        VdbGrid::new("color", transform, GridTree::Vec3(c.clone().into())),
    ];
    VdbFile::new(grids).write(path).unwrap();
    (d, c)
}

#[test]
fn vdb_fields_hold_the_files_values_where_its_transform_and_the_placement_put_them() {
    let dir = tempfile::tempdir().unwrap();
    let transform = Transform::ScaleTranslate {
        scale: DVec3::new(0.05, 0.0625, 0.04),
        translation: DVec3::new(0.1, -0.2, 0.05),
    };
    let (d, c) = write_test_vdb(&dir.path().join("t.vdb"), transform);
    let src = sphere_scene(
        r#"{ type = "vdb", path = "t.vdb", translate = [0.25, 0.0, -0.5], scale = 2.0 }"#,
        r#"{ type = "vdb", path = "t.vdb" }"#,
        8,
    );
    let (dg, cg) = vdb_fields(dir.path(), &src);
    // Density: object space = 2 * (file world) + translate; colour: the file's world.
    let density_place =
        glam::DMat4::from_translation(DVec3::new(0.25, 0.0, -0.5)) * glam::DMat4::from_scale(DVec3::splat(2.0));
    check_vdb_fields(
        &dg,
        &cg,
        (&d, &c),
        &transform,
        density_place,
        glam::DMat4::IDENTITY,
        1e-5,
    );
}

/// The density and colour grids of the scene `src` (its VDB files in `dir`).
fn vdb_fields(
    dir: &Path,
    src: &str,
) -> (
    std::sync::Arc<translucent::field::grid::SparseGrid<f32>>,
    std::sync::Arc<translucent::field::grid::SparseGrid<[f32; 3]>>,
) {
    let file = dir.join("s.toml").display().to_string();
    let loaded = parse_scene(&file, src).unwrap_or_else(|e| panic!("{e}"));
    let m = loaded.scene.objects()[0].medium().unwrap();
    let (DensityField::Grid(dg), ColourField::Grid(cg)) = (m.density(), m.colour()) else {
        panic!("vdb fields load as f32 grids");
    };
    (dg.clone(), cg.clone())
}

/// Every voxel of the written trees `(d, c)` (index box of `write_test_vdb`, one voxel wider)
/// is found where the file's `transform` and then each field's placement matrix put it.
fn check_vdb_fields(
    dg: &translucent::field::grid::SparseGrid<f32>,
    cg: &translucent::field::grid::SparseGrid<[f32; 3]>,
    (d, c): (&Tree<f32>, &Tree<Vec3>),
    transform: &Transform,
    density_place: glam::DMat4,
    colour_place: glam::DMat4,
    tol: f32,
) {
    for z in -8..8 {
        for y in -7..9 {
            for x in -11..6 {
                let ijk = IVec3::new(x, y, z);
                let world = transform.index_to_world(ijk.as_dvec3());
                let p = density_place.transform_point3(world).as_vec3();
                assert!((dg.sample(p) - d.value_at(ijk)).abs() < tol, "density at {ijk}");
                let q = colour_place.transform_point3(world).as_vec3();
                assert!((cg.sample(q) - c.value_at(ijk)).length() < tol, "colour at {ijk}");
            }
        }
    }
}

#[test]
fn rotated_and_sheared_vdb_grids_hold_their_values_where_file_and_placement_put_them() {
    // A sheared, mirrored file transform, then a placement that scales, rotates and moves it.
    let dir = tempfile::tempdir().unwrap();
    let m = glam::DMat4::from_cols(
        glam::DVec4::new(0.05, 0.01, 0.0, 0.0),
        glam::DVec4::new(0.0, -0.04, 0.02, 0.0),
        glam::DVec4::new(0.01, 0.0, 0.06, 0.0),
        glam::DVec4::new(0.1, -0.2, 0.05, 1.0),
    );
    let transform = Transform::Affine { world_from_index: m };
    let (d, c) = write_test_vdb(&dir.path().join("t.vdb"), transform);
    let src = sphere_scene(
        r#"{ type = "vdb", path = "t.vdb", translate = [0.25, 0.0, -0.5], rotate = [20, -35, 50], scale = 2.0 }"#,
        r#"{ type = "vdb", path = "t.vdb", rotate = [0, 90, 0] }"#,
        8,
    );
    let (dg, cg) = vdb_fields(dir.path(), &src);
    assert!(dg.transform().axes.is_some() && cg.transform().axes.is_some());
    // The transform survives a trip through a cache file.
    write_grid(&dir.path().join("d.tcache"), dg.as_ref(), &CacheKey::default()).unwrap();
    let (back, _) = read_grid::<f32>(&dir.path().join("d.tcache")).unwrap();
    assert_eq!(back.transform(), dg.transform());
    let r = |deg: [f64; 3]| {
        let r = DVec3::from_array(deg) * (std::f64::consts::PI / 180.0);
        glam::DMat4::from_quat(
            glam::DQuat::from_rotation_z(r.z) * glam::DQuat::from_rotation_y(r.y) * glam::DQuat::from_rotation_x(r.x),
        )
    };
    let density_place = glam::DMat4::from_translation(DVec3::new(0.25, 0.0, -0.5))
        * r([20.0, -35.0, 50.0])
        * glam::DMat4::from_scale(DVec3::splat(2.0));
    check_vdb_fields(&dg, &cg, (&d, &c), &transform, density_place, r([0.0, 90.0, 0.0]), 1e-4);
}

#[test]
fn a_grid_rotated_by_its_transform_renders_like_the_same_values_stored_rotated() {
    // File A: values v(i, j, k) with a map that turns the index axes 90 degrees about z, so
    // that index (i, j, k) sits at h (-j, i, k). File B: the same values stored axis-aligned
    // at index (-j, i, k). Both describe one field; their renders agree to rounding.
    let dir = tempfile::tempdir().unwrap();
    let h = 1.0 / 16.0;
    let v = |p: IVec3| 0.2 + 0.03 * ((p.x * 7 + p.y * 3 + p.z * 5).rem_euclid(11)) as f32;
    let mut a = Vec::new();
    let mut b = Vec::new();
    for k in 0..20 {
        for j in 0..24 {
            for i in 0..16 {
                let p = IVec3::new(i, j, k);
                a.push((p, v(p)));
                b.push((IVec3::new(-j, i, k), v(p)));
            }
        }
    }
    let turn = Transform::Unitary {
        world_from_index: glam::DMat4::from_rotation_z(std::f64::consts::FRAC_PI_2)
            * glam::DMat4::from_scale(DVec3::splat(h)),
    };
    for (name, voxels, t) in [("a.vdb", a, turn), ("b.vdb", b, Transform::uniform(h, DVec3::ZERO))] {
        let g = VdbGrid::new(
            "density",
            t,
            GridTree::Float(Tree::from_active_voxels(0.0f32, voxels).into()),
        );
        VdbFile::new(vec![g]).write(&dir.path().join(name)).unwrap();
    }
    let file = dir.path().join("s.toml").display().to_string();
    let scene = |vdb: &str| {
        format!(
            r#"
[camera]
position = [-0.6, 0.7, 4.0]
look_at = [-0.75, 0.75, 0.6]
fov = 40.0
resolution = [24, 24]
[render]
view_steps = 64
shadow_steps = 32
spp = 1
[[lights]]
type = "point"
position = [-3.0, 3.0, 3.0]
intensity = [20.0, 20.0, 20.0]
[materials.smoke]
type = "translucent"
sigma_t = [6.0, 6.0, 6.0]
albedo = [0.9, 0.8, 0.7]
density = {{ type = "vdb", path = "{vdb}" }}
[[objects]]
type = "volume"
material = "smoke"
"#
        )
    };
    let la = parse_scene(&file, &scene("a.vdb")).unwrap_or_else(|e| panic!("{e}"));
    let lb = parse_scene(&file, &scene("b.vdb")).unwrap_or_else(|e| panic!("{e}"));
    let (ba, bb) = (
        la.scene.objects()[0].shape().bounds().unwrap(),
        lb.scene.objects()[0].shape().bounds().unwrap(),
    );
    assert!((ba.min - bb.min).abs().max_element() < 1e-5 && (ba.max - bb.max).abs().max_element() < 1e-5);
    let (ra, rb) = (
        render(&Prepared::procedural(la.scene.clone()), None),
        render(&Prepared::procedural(lb.scene.clone()), None),
    );
    let (ia, ib) = (ra.film.combined(), rb.film.combined());
    let peak = ib.iter().map(|p| p.max_element()).fold(0.0f32, f32::max);
    assert!(peak > 0.0, "the volume is lit");
    let worst = ia
        .iter()
        .zip(ib)
        .map(|(x, y)| (*x - *y).abs().max_element())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-3 * peak, "max difference {worst} (peak {peak})");
}

#[test]
fn bad_vdb_fields_fail_naming_the_key_and_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    write_test_vdb(&dir.path().join("t.vdb"), Transform::uniform(0.05, DVec3::ZERO));
    let flat = Transform::Affine {
        world_from_index: glam::DMat4::from_scale(DVec3::new(0.05, 0.05, 0.0)),
    };
    write_test_vdb(&dir.path().join("flat.vdb"), flat);
    std::fs::write(dir.path().join("junk.vdb"), b"not a vdb file at all").unwrap();
    let file = dir.path().join("s.toml").display().to_string();
    let white = r#"{ type = "constant" }"#;
    let cases = [
        (
            r#"{ type = "vdb", path = "missing.vdb" }"#,
            white,
            "density.path",
            "missing.vdb",
        ),
        (
            r#"{ type = "vdb", path = "junk.vdb" }"#,
            white,
            "density.path",
            "junk.vdb",
        ),
        (
            r#"{ type = "vdb", path = "t.vdb", grid = "smoke" }"#,
            white,
            "density.grid",
            r#"no grid named "smoke"; it holds "density" (float), "color" (vec3s)"#,
        ),
        (
            r#"{ type = "vdb", path = "t.vdb", grid = "color" }"#,
            white,
            "density.grid",
            "holds vec3s values; this field needs a float grid",
        ),
        (
            r#"{ type = "constant" }"#,
            r#"{ type = "vdb", path = "t.vdb", grid = "density" }"#,
            "colour.grid",
            "needs a vec3s grid",
        ),
        (
            r#"{ type = "vdb", path = "flat.vdb" }"#,
            white,
            "density.path",
            "singular",
        ),
        (
            r#"{ type = "vdb", path = "t.vdb", rotate = [0, 1e40, 0] }"#,
            white,
            "density.rotate",
            "finite",
        ),
        (
            r#"{ type = "vdb", path = "t.vdb", scale = 0 }"#,
            white,
            "density.scale",
            "must be > 0",
        ),
    ];
    for (density, colour, key, what) in cases {
        let err = parse_scene(&file, &sphere_scene(density, colour, 8))
            .unwrap_err()
            .to_string();
        assert!(err.contains(&format!("materials.cloud.{key}")), "{density}: {err}");
        assert!(err.contains(what), "{density}: {err}");
    }
}

#[test]
fn the_cloud_scene_loads_its_reference_vdb() {
    let loaded = translucent::scene::load_scene(&volumes().join("cloud.toml")).unwrap();
    let m = loaded.scene.objects()[0].medium().unwrap();
    let DensityField::Grid(g) = m.density() else {
        panic!("a grid density");
    };
    // tools/assets/make_cloud_vdb.py: densities in [0, 1], peak 1, voxel 1/32, world origin at index 0.
    assert_eq!(g.transform().voxel_size, [1.0 / 32.0; 3]);
    assert_eq!(g.max_channel(0), 1.0);
    assert!(g.allocated_bricks() > 50);
    // Every voxel of every leaf and the random probes equal the reference library's values.
    let dir = tempfile::tempdir().unwrap();
    let Some(dump) = reference_dump(&volumes().join("cloud.vdb"), &dir.path().join("dump.json")) else {
        return;
    };
    let ColourField::Grid(c) = m.colour() else {
        panic!("a grid colour");
    };
    let floats = |v: &serde_json::Value| -> Vec<f32> {
        v.as_array().map_or_else(
            || vec![v.as_f64().unwrap() as f32],
            |a| a.iter().map(|x| x.as_f64().unwrap() as f32).collect(),
        )
    };
    let ivec = |v: &serde_json::Value| {
        let a: Vec<i32> = v
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_i64().unwrap() as i32)
            .collect();
        IVec3::new(a[0], a[1], a[2])
    };
    for grid in dump["grids"].as_array().unwrap() {
        let ours = |ijk: IVec3| -> Vec<f32> {
            if grid["name"] == "density" {
                vec![g.value_at(ijk)]
            } else {
                c.value_at(ijk).to_array().to_vec()
            }
        };
        for leaf in grid["leaves"].as_array().unwrap() {
            let o = ivec(&leaf["origin"]);
            for (n, v) in leaf["values"].as_array().unwrap().iter().enumerate() {
                let ijk = o + IVec3::new((n >> 6) as i32, (n >> 3 & 7) as i32, (n & 7) as i32);
                assert_eq!(floats(v), ours(ijk), "{} at {ijk}", grid["name"]);
            }
        }
        for p in grid["probes"].as_array().unwrap() {
            let ijk = ivec(&p["ijk"]);
            assert_eq!(floats(&p["value"]), ours(ijk), "{} probe {ijk}", grid["name"]);
        }
    }
}

#[test]
fn a_vdb_density_renders_bit_identically_to_the_same_values_in_a_tcache() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(volumes().join("cloud.vdb"), dir.path().join("cloud.vdb")).unwrap();
    let file = dir.path().join("s.toml").display().to_string();
    let vdb_fields = (
        r#"{ type = "vdb", path = "cloud.vdb", grid = "density" }"#,
        r#"{ type = "vdb", path = "cloud.vdb", grid = "color" }"#,
    );
    let a = parse_scene(&file, &sphere_scene(vdb_fields.0, vdb_fields.1, 40)).unwrap();
    let m = a.scene.objects()[0].medium().unwrap();
    let (DensityField::Grid(dg), ColourField::Grid(cg)) = (m.density(), m.colour()) else {
        panic!("vdb fields load as f32 grids");
    };
    write_grid(&dir.path().join("d.tcache"), dg.as_ref(), &CacheKey::default()).unwrap();
    write_grid(&dir.path().join("c.tcache"), cg.as_ref(), &CacheKey::default()).unwrap();
    let b = parse_scene(
        &file,
        &sphere_scene(
            r#"{ type = "grid", path = "d.tcache" }"#,
            r#"{ type = "grid", path = "c.tcache" }"#,
            40,
        ),
    )
    .unwrap();
    let (ra, rb) = (
        render(&Prepared::procedural(a.scene.clone()), None),
        render(&Prepared::procedural(b.scene.clone()), None),
    );
    assert!(ra.stats.cache_lookups > 0);
    assert!(
        ra.film.combined().iter().any(|p| p.max_element() > 0.0),
        "the cloud is visible"
    );
    for ((na, la), (nb, lb)) in ra.film.layers.iter().zip(&rb.film.layers) {
        assert_eq!(na, nb);
        let same = la
            .iter()
            .zip(lb)
            .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits));
        assert!(same, "layer {na:?} differs");
    }
}

/// Runs the reference library's dump of `path` (tools/vdb_dump.py), or `None` when
/// /usr/bin/python3 with pyopenvdb is absent.
fn reference_dump(path: &Path, out: &Path) -> Option<serde_json::Value> {
    let ok = Command::new("/usr/bin/python3")
        .args(["-c", "import pyopenvdb"])
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        println!("note: /usr/bin/python3 with pyopenvdb is absent; skipping the reference-library check");
        return None;
    }
    let tool = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/vdb/tools/vdb_dump.py");
    let st = Command::new("/usr/bin/python3")
        .arg(tool)
        .arg(path)
        .arg(out)
        .status()
        .unwrap();
    assert!(st.success(), "vdb_dump.py failed on {}", path.display());
    Some(serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap())
}

#[test]
fn baked_caches_exported_as_vdb_read_back_identically_in_the_reference_library() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    let src = sphere_scene(
        r#"{ type = "fbm", octaves = 3, frequency = 1.5, min = 0.05, max = 1.2 }"#,
        r#"{ type = "fbm_blend", a = [1.0, 0.5, 0.25], b = [0.9, 0.9, 1.0], octaves = 2 }"#,
        8,
    );
    std::fs::write(&scene, src).unwrap();
    let bake = |format: &str, out: &str| {
        let o = crate::util::command(dir.path())
            .args(["bake", "-q", "--resolution", "24", "--format", format, "-o", out])
            .arg(&scene)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    bake("vdb", "vdb");
    bake("tcache", "tc");
    let vdb_path = dir.path().join("vdb/cloud-object0.vdb");
    let names: Vec<String> = std::fs::read_dir(dir.path().join("vdb"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["cloud-object0.vdb"], "one .vdb per object, no .tcache left");
    let mut caches: Vec<PathBuf> = std::fs::read_dir(dir.path().join("tc"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    caches.sort();
    let density = caches.iter().find_map(|p| read_grid::<f32>(p).ok()).unwrap().0;
    let colour = caches.iter().find_map(|p| read_grid::<[f32; 3]>(p).ok()).unwrap().0;

    // The export holds what lies inside the object (radius 1.6 about the origin, the world
    // space the file is in): the cache's value there, the inactive background outside.
    let inside = |ijk: IVec3| {
        let p = density.transform().world_from_index(ijk.as_vec3()).as_dvec3();
        p.length_squared() < 1.6f64 * 1.6
    };
    let want_density = |ijk: IVec3| if inside(ijk) { density.value_at(ijk) } else { 0.0 };
    let want_colour = |ijk: IVec3| if inside(ijk) { colour.value_at(ijk) } else { Vec3::ONE };

    // Our own reader first (runs everywhere): every active voxel lies inside the object,
    // although the cache's bricks reach beyond it.
    let ours = VdbFile::read(&vdb_path).unwrap();
    assert_eq!(ours.grids.len(), 2);
    let tree = ours
        .grids
        .iter()
        .find(|g| g.name == "density")
        .unwrap()
        .float_tree()
        .unwrap();
    let mut active = 0;
    for leaf in &tree.leaves {
        for n in 0..512 {
            if leaf.is_active(n) {
                active += 1;
                assert!(
                    inside(leaf.voxel(n)),
                    "active voxel {} outside the object",
                    leaf.voxel(n)
                );
            }
        }
    }
    let d = density.voxel_dims().as_ivec3();
    let outside_in_cache = (0..d.x * d.y * d.z)
        .map(|k| density.index_min() + IVec3::new(k % d.x, k / d.x % d.y, k / (d.x * d.y)))
        .filter(|&ijk| density.value_at(ijk) != 0.0 && !inside(ijk))
        .count();
    assert!(
        active > 1000 && outside_in_cache > 1000,
        "{active} active, {outside_in_cache} cached outside"
    );
    let Some(dump) = reference_dump(&vdb_path, &dir.path().join("dump.json")) else {
        return;
    };
    let grids = dump["grids"].as_array().unwrap();
    let find = |n: &str| {
        grids
            .iter()
            .find(|g| g["name"] == n)
            .unwrap_or_else(|| panic!("grid {n}"))
    };
    let vs = density.transform().voxel_size[0] as f64;
    let origin = Vec3::from_array(density.transform().origin).as_dvec3();
    for (name, vtype, bg) in [("density", "float", vec![0.0]), ("color", "vec3s", vec![1.0; 3])] {
        let g = find(name);
        assert_eq!(g["class"], "fog volume", "{name}");
        assert_eq!(g["value_type"], vtype, "{name}");
        let b = &g["background"];
        let b: Vec<f64> = b.as_array().map_or_else(
            || vec![b.as_f64().unwrap()],
            |a| a.iter().map(|x| x.as_f64().unwrap()).collect(),
        );
        assert_eq!(b, bg, "{name} background");
        assert_eq!(g["map_type"], "UniformScaleTranslateMap", "{name}");
        let p0 = &g["index_to_world"][0];
        let p1 = &g["index_to_world"][1];
        for k in 0..3 {
            assert_eq!(p0[k].as_f64().unwrap(), origin[k], "{name} origin");
        }
        assert!(
            (p1[0].as_f64().unwrap() - p0[0].as_f64().unwrap() - vs).abs() < 1e-12,
            "{name} voxel size"
        );
        let mut leaves = 0;
        for leaf in g["leaves"].as_array().unwrap() {
            leaves += 1;
            let o = leaf["origin"].as_array().unwrap();
            let o = IVec3::new(
                o[0].as_i64().unwrap() as i32,
                o[1].as_i64().unwrap() as i32,
                o[2].as_i64().unwrap() as i32,
            );
            for (n, v) in leaf["values"].as_array().unwrap().iter().enumerate() {
                let ijk = o + IVec3::new((n >> 6) as i32, (n >> 3 & 7) as i32, (n & 7) as i32);
                if name == "density" {
                    assert_eq!(v.as_f64().unwrap() as f32, want_density(ijk), "density at {ijk}");
                } else {
                    let c = want_colour(ijk);
                    let r: Vec<f32> = v
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|x| x.as_f64().unwrap() as f32)
                        .collect();
                    assert_eq!(r, c.to_array(), "colour at {ijk}");
                }
            }
        }
        assert!(leaves > 10, "{name}: {leaves} leaves");
        // Probes everywhere (inside, between and far outside the leaves) match the cache.
        for p in g["probes"].as_array().unwrap() {
            let a = p["ijk"].as_array().unwrap();
            let ijk = IVec3::new(
                a[0].as_i64().unwrap() as i32,
                a[1].as_i64().unwrap() as i32,
                a[2].as_i64().unwrap() as i32,
            );
            if name == "density" {
                assert_eq!(p["value"].as_f64().unwrap() as f32, want_density(ijk), "probe {ijk}");
            } else {
                let r: Vec<f32> = p["value"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap() as f32)
                    .collect();
                assert_eq!(r, want_colour(ijk).to_array(), "probe {ijk}");
            }
        }
    }
}

/// A scene viewing `objects` (TOML) in front of a grey background, no lights.
fn volume_scene(material_extra: &str, objects: &str) -> String {
    format!(
        r#"
[camera]
position = [0.0, 0.0, 5.0]
fov = 0.01
resolution = [1, 1]
[render]
view_steps = 2000
spp = 1
background = [1.0, 1.0, 1.0]
[materials.block]
type = "translucent"
sigma_t = [0.5, 1.0, 2.0]
albedo = [0.0, 0.0, 0.0]
density = {{ type = "vdb", path = "block.vdb" }}
{material_extra}
{objects}
"#
    )
}

/// A 32^3-voxel cube of density 0.5 made of level-1 tiles, voxel size 1/16, at index 0..31.
fn write_block(path: &Path) {
    let mut tiles = Vec::new();
    for z in 0..4 {
        for y in 0..4 {
            for x in 0..4 {
                tiles.push(translucent::vdb::Tile {
                    origin: IVec3::new(x, y, z) * 8,
                    level: 1,
                    value: 0.5f32,
                    active: true,
                });
            }
        }
    }
    let tree = Tree::new(0.0f32, vec![], tiles).unwrap();
    let g = VdbGrid::new(
        "density",
        Transform::uniform(1.0 / 16.0, DVec3::ZERO),
        GridTree::Float(tree.into()),
    );
    VdbFile::new(vec![g]).write(path).unwrap();
}

#[test]
fn a_volume_is_an_invisible_box_around_its_grid_and_attenuates_by_beer_lambert() {
    let dir = tempfile::tempdir().unwrap();
    write_block(&dir.path().join("block.vdb"));
    let file = dir.path().join("s.toml").display().to_string();
    // Centre the cube (index 15.5 = 0.96875 units) on the origin.
    let objects = "[[objects]]\ntype = \"volume\"\ntranslate = [-0.96875, -0.96875, -0.96875]\nmaterial = \"block\"";
    let loaded = parse_scene(&file, &volume_scene("", objects)).unwrap_or_else(|e| panic!("{e}"));
    let o = &loaded.scene.objects()[0];
    let b = o.shape().bounds().unwrap();
    // The support (index 0..31) plus the one voxel trilinear interpolation reaches beyond it.
    let (lo, hi) = (-1.0 / 16.0 - 0.96875, 32.0 / 16.0 - 0.96875);
    assert!((b.min - Vec3::splat(lo)).abs().max_element() < 1e-6, "{:?}", b);
    assert!((b.max - Vec3::splat(hi)).abs().max_element() < 1e-6, "{:?}", b);
    assert_eq!(
        o.medium().unwrap().eta(),
        1.0,
        "eta 1 by default (the volume's medium; the shared material keeps its own)"
    );
    // Through the middle: 31 voxels at 0.5 plus two one-voxel ramps = 16 voxel lengths of
    // density 1, so the optical depth is sigma_t * 16 / 16 = sigma_t.
    let out = render(&Prepared::procedural(loaded.scene.clone()), None);
    let got = out.film.combined()[0];
    let want = Vec3::new(0.5f32, 1.0, 2.0).map(|s| (-s).exp());
    assert!(((got - want) / want).abs().max_element() < 1e-3, "{got} vs {want}");
    // A material that gives eta keeps it; a volume needs a grid density and no dipole.
    let glass = parse_scene(&file, &volume_scene("eta = 1.5", objects)).unwrap();
    assert_eq!(glass.scene.objects()[0].medium().unwrap().eta(), 1.5);
    let dipole = volume_scene("multiple_scattering = \"dipole\"", objects);
    let e = parse_scene(&file, &dipole).unwrap_err().to_string();
    assert!(
        e.contains("objects[0].material") && e.contains("needs a sphere or mesh surface"),
        "{e}"
    );
    let floor = "[materials.floor]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]";
    let on_floor = volume_scene(floor, &objects.replace("\"block\"", "\"floor\""));
    let e = parse_scene(&file, &on_floor).unwrap_err().to_string();
    assert!(
        e.contains("objects[0].material") && e.contains("not translucent"),
        "{e}"
    );
    let constant =
        volume_scene("", objects).replace(r#"{ type = "vdb", path = "block.vdb" }"#, "{ type = \"constant\" }");
    let e = parse_scene(&file, &constant).unwrap_err().to_string();
    assert!(e.contains("has no grid density"), "{e}");
}

/// A fixture file of the OpenVDB crate (`crates/vdb/tests/data/vdb`).
fn vdb_fixture(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("crates/vdb/tests/data/vdb")
        .join(name)
}

#[test]
fn info_lists_the_grids_of_a_vdb_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = crate::util::command(dir.path())
        .arg("info")
        .arg(vdb_fixture("two_grids.vdb"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    for want in [
        "\"density\"",
        "\"surface\"",
        "level set",
        "half precision",
        "full precision",
        "UniformScaleMap",
    ] {
        assert!(text.contains(want), "missing {want:?} in:\n{text}");
    }
    assert!(text.contains("index bounds") && text.contains("world bounds") && text.contains("background"));
    // A truncated file is a clear error with the byte offset, exit code 2, no panic.
    let bad = dir.path().join("bad.vdb");
    std::fs::write(&bad, &std::fs::read(vdb_fixture("two_grids.vdb")).unwrap()[..500]).unwrap();
    let out = crate::util::command(dir.path()).arg("info").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("at byte"));
}
