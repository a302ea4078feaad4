//! Issue 27's tests of painted looks in the diffusion: a `diffuse_reflectance` map renders its
//! texels as the multiple layer's reflectance (against the dipole's analytic total diffuse
//! reflectance, and against the old meaning of the same map as an albedo `colour`), the map is
//! baked into the colour cache as the inverted albedo (its own cache key), and a density map
//! gives each exit point its own profile shape.
//!
//! Uniform illumination: a constant environment light around a sphere lights every surface
//! point alike, and on a sphere the area within chord `c` of a point is `pi c^2` (Archimedes),
//! so `sum_i Rd(|x - x_i|) A_i` over the sphere is the plane's integral of `Rd`, the total
//! diffuse reflectance: `M(x) = E R_total` up to the points' quadrature, with no curvature term.

use std::path::Path;
use std::sync::Arc;

use glam::Vec3;

use super::texture_tests::write_png;
use crate::field::ColourField;
use crate::integrator::dipole_points::{build_clouds, DipoleCloud};
use crate::medium::dipole::{boundary_a, total_diffuse_reflectance};
use crate::prepare::{prepare_fields, CacheMode, PrepareOptions};
use crate::scene::{parse_scene, LoadedScene};
use crate::spectrum::Rgb;

/// Three latitude bands of reflectance, 8-bit linear: top (v in [2/3, 1]), middle, bottom;
/// three rows each, so bilinear filtering reads a band's texel alone within a row of its centre.
const BANDS: [[u8; 3]; 3] = [[204, 128, 51], [128, 128, 128], [51, 204, 128]];

/// A point at the centre row of band `k` and longitude `u`, on the unit sphere (the lat-long map:
/// `u = 0.5 + atan2(x, -z) / 2 pi`, `v = 1 - acos(y) / pi`).
fn band_point(k: usize, u: f32) -> Vec3 {
    let v = 1.0 - (k as f32 + 0.5) / 3.0;
    let (theta, phi) = ((1.0 - v) * std::f32::consts::PI, (u - 0.5) * std::f32::consts::TAU);
    Vec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos())
}

fn texel(k: usize) -> Rgb {
    Rgb::from_array(BANDS[k].map(|b| b as f32 / 255.0))
}

/// A unit sphere of `material` (under the dipole unless it names its `multiple_scattering`).
fn scene_in(dir: &Path, light: &str, material: &str, render: &str) -> LoadedScene {
    let model = if material.contains("multiple_scattering") {
        ""
    } else {
        "multiple_scattering = \"dipole\"\n"
    };
    let src = format!(
        "[camera]\nposition = [0, 0, 5]\n\n[render]\n{render}\n\n[[lights]]\n{light}\n\n\
         [materials.m]\ntype = \"translucent\"\nroughness = 0\n{model}{material}\n\n\
         [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n"
    );
    parse_scene(&dir.join("s.toml").display().to_string(), &src).unwrap_or_else(|e| panic!("{e}"))
}

const UNIFORM: &str = "type = \"environment\"\nradiance = [1, 1, 1]";
const BANDS_MAP: &str = "{ type = \"texture\", path = \"bands.png\", encoding = \"linear\" }";

fn write_bands(dir: &Path) {
    write_png(&dir.join("bands.png"), 8, 9, |_, j| BANDS[j as usize / 3]);
}

fn cloud(l: &LoadedScene) -> Arc<DipoleCloud> {
    build_clouds(&l.scene)[0].clone().expect("a dipole cloud")
}

/// The mean irradiance over the cloud's points (uniform up to the light sampling's noise).
fn mean_irradiance(c: &DipoleCloud) -> Rgb {
    let (p, a) = c
        .octree
        .points()
        .iter()
        .fold((Rgb::ZERO, 0.0f32), |(p, a), s| (p + s.power, a + s.area));
    p / a
}

/// A sphere painted with three reflectances, evenly lit, exits each band's texel as its
/// multiple-scattering reflectance `M / E` within 2 %, every channel (measured: at most 1.1 %,
/// mostly the noise of 64 environment samples per point; 16 gave 1.9 %; with the points'
/// quadrature, 100000 points at about a fifth of `z_r`, and the octree's clustering); the albedo
/// the map inverts to has the dipole's analytic total diffuse reflectance equal to the texel
/// (1e-4). The same map as an albedo `colour` (the old meaning of a painted colour) renders
/// `R(c)` instead, far from the texel: this test fails with it.
#[test]
fn a_painted_reflectance_is_the_reflectance_the_dipole_renders() {
    let dir = tempfile::tempdir().unwrap();
    write_bands(dir.path());
    let light = UNIFORM;
    let render = "dipole_points = 100000\nlight_samples = 64";
    let painted = scene_in(
        dir.path(),
        light,
        &format!("diffuse_reflectance = {BANDS_MAP}\nmean_free_path = 0.1\neta = 1.3"),
        render,
    );
    let m = painted.scene.objects()[0].medium().unwrap().clone();
    // The material scatters all it extinguishes; the colour field is the albedo.
    assert_eq!(m.sigma_a(), Rgb::ZERO);
    let c = cloud(&painted);
    let e = mean_irradiance(&c);
    let a = boundary_a(1.3) as f64;
    for k in 0..3 {
        for u in [0.2, 0.5, 0.8] {
            let x = band_point(k, u);
            let want = texel(k);
            let alpha = m.colour().eval(x);
            for ch in 0..3 {
                // The analytic reflectance of the point's reduced albedo (g = 0: alpha' = alpha).
                let r = total_diffuse_reflectance(alpha[ch] as f64, a) as f32;
                assert!(
                    (r - want[ch]).abs() < 1e-4,
                    "band {k} channel {ch}: R {r} vs {}",
                    want[ch]
                );
            }
            let got = c.radiant_exitance(x) / e;
            let err = ((got - want) / want).abs().max_element();
            assert!(err < 0.02, "band {k} u {u}: M / E {got} vs painted {want} ({err:.4})");
        }
    }
    // The same texels as an albedo tint of the same extinction: the dipole shows R(c), not c.
    let sigma_t = m.sigma_t().to_array().map(|s| s.to_string()).join(", ");
    let old = scene_in(
        dir.path(),
        light,
        &format!(
            "sigma_t = [{sigma_t}]\nalbedo = [1, 1, 1]\neta = 1.3\ncolour = {}",
            BANDS_MAP
        ),
        render,
    );
    let c_old = cloud(&old);
    let e_old = mean_irradiance(&c_old);
    for k in 0..3 {
        let got = c_old.radiant_exitance(band_point(k, 0.5)) / e_old;
        assert!(
            (got - texel(k)).abs().min_element() > 0.1,
            "band {k}: an albedo map shows {got}, the texel {}",
            texel(k)
        );
    }
}

/// Under `multiple_scattering = "tabulated"` the map inverts through the table: at each
/// band's centre the local coefficients' visible colour (the table's total reflectance, all
/// orders) is the texel within 2e-3 (the table's own inversion, `visible_albedo`'s test),
/// for forward scattering too; the dipole's inversion of the same texels gives other albedos
/// (by more than 0.01 in some band: the two models agree near a reflectance of 0.5).
#[test]
fn a_tabulated_reflectance_map_inverts_through_the_table() {
    use crate::medium::visible_albedo::visible_albedo;
    use crate::medium::MultipleScattering;
    let dir = tempfile::tempdir().unwrap();
    write_bands(dir.path());
    let material = |model: &str| {
        format!("diffuse_reflectance = {BANDS_MAP}\nmean_free_path = 0.1\ng = 0.5\nmultiple_scattering = \"{model}\"")
    };
    let table = scene_in(dir.path(), UNIFORM, &material("tabulated"), "");
    let dipole = scene_in(dir.path(), UNIFORM, &material("dipole"), "");
    let (t, d) = (
        table.scene.objects()[0].medium().unwrap(),
        dipole.scene.objects()[0].medium().unwrap(),
    );
    let mut differ = 0.0f32;
    for k in 0..3 {
        let x = band_point(k, 0.4);
        let alpha = t.colour().eval(x);
        let sigma_s = t.sigma_t() * alpha;
        let shown = visible_albedo(t.sigma_t() - sigma_s, sigma_s, 0.5, 1.3, MultipleScattering::Tabulated);
        assert!(
            (shown - texel(k)).abs().max_element() < 2e-3,
            "band {k}: {shown} vs {}",
            texel(k)
        );
        differ = differ.max((alpha - d.colour().eval(x)).abs().max_element());
    }
    assert!(differ > 1e-2, "the table's albedos are the dipole's within {differ}");
}

/// The reflectance map is baked into the colour cache as the albedo it inverts to, under a
/// key of its own (the same image as an albedo `colour` bakes another file), and the baked
/// field agrees with the direct one at the band centres within 1e-3.
#[test]
fn a_reflectance_map_bakes_its_inverted_albedo() {
    let dir = tempfile::tempdir().unwrap();
    write_bands(dir.path());
    let light = "type = \"directional\"\ndirection = [0, 0, -1]\nirradiance = [1, 1, 1]";
    let render = "cache_resolution = 24";
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().join("cache")),
        ..Default::default()
    };
    let bake = |material: &str| {
        let mut l = scene_in(dir.path(), light, material, render);
        let direct = l.scene.objects()[0].medium().unwrap().clone();
        let reports = prepare_fields(&mut l.scene, &opts).unwrap();
        let colour: Vec<_> = reports.iter().filter(|r| r.role.name() == "colour").collect();
        assert_eq!(colour.len(), 1);
        let cached = l.scene.objects()[0].medium().unwrap().colour().clone();
        assert!(matches!(cached, ColourField::Grid(_) | ColourField::GridHalf(_)));
        (colour[0].path.clone(), direct, cached)
    };
    let (path, direct, cached) = bake(&format!("diffuse_reflectance = {BANDS_MAP}\nmean_free_path = 0.1"));
    for k in 0..3 {
        // Inside the sphere below the band's centre, away from the band edges.
        let x = band_point(k, 0.5) * 0.9;
        let (d, b) = (direct.colour().eval(x), cached.eval(x));
        assert!((d - b).abs().max_element() < 1e-3, "band {k}: direct {d}, baked {b}");
        assert!(
            (d - texel(k)).abs().max_element() > 0.05,
            "band {k}: {d} is the albedo, not the texel"
        );
    }
    let (albedo_path, ..) = bake(&format!(
        "sigma_a = [1, 1, 1]\nsigma_s = [1, 1, 1]\ncolour = {BANDS_MAP}"
    ));
    assert_ne!(path, albedo_path);
}

/// A density map gives each exit point its own profile shape (issue 27): past the terminator
/// of a sphere lit from one side, where only diffused light exits, each half of a map of
/// densities 1 and 4 exits what a sphere of that density everywhere exits (1e-3: the same
/// points and powers, the exit point's profile), and those differ by more than a factor 2,
/// so one profile for the whole object (the mean's, the old behaviour) fails on one side.
#[test]
fn a_density_map_gives_each_exit_point_its_profile() {
    let dir = tempfile::tempdir().unwrap();
    // Four columns: densities 1, 1, 4, 4 (red 50 and 200 of 255, times 5.1).
    write_png(&dir.path().join("density.png"), 4, 1, |i, _| {
        if i < 2 {
            [50, 0, 0]
        } else {
            [200, 0, 0]
        }
    });
    let light = "type = \"directional\"\ndirection = [0, 0, 1]\nirradiance = [1, 1, 1]";
    let render = "dipole_points = 20000";
    let coefficients = "sigma_a = [2, 2, 2]\nsigma_s = [18, 18, 18]\neta = 1.3";
    let painted = scene_in(
        dir.path(),
        light,
        &format!("{coefficients}\ndensity = {{ type = \"texture\", path = \"density.png\", scale = 5.1 }}"),
        render,
    );
    let m = painted.scene.objects()[0].medium().unwrap().clone();
    let c = cloud(&painted);
    // Just past the terminator (lit: z < 0), on the +x side (u near 0.75: density 4) and the
    // -x side (u near 0.25: density 1).
    let mut exits = Vec::new();
    for x in [Vec3::new(0.99875, 0.0, 0.05), Vec3::new(-0.99875, 0.0, 0.05)] {
        let d = m.density().eval(x);
        let uniform = scene_in(
            dir.path(),
            light,
            &format!("{coefficients}\ndensity = {{ type = \"constant\", value = {d} }}"),
            render,
        );
        let (got, want) = (c.radiant_exitance(x).x, cloud(&uniform).radiant_exitance(x).x);
        assert!(
            want > 0.0 && (got - want).abs() < 1e-3 * want,
            "density {d}: {got} vs {want}"
        );
        exits.push((d, want));
    }
    assert!(
        (exits[0].0 - 4.0).abs() < 1e-3 && (exits[1].0 - 1.0).abs() < 1e-3,
        "{exits:?}"
    );
    // At the dense side's exit point, the thin medium would carry light farther.
    let thin = scene_in(dir.path(), light, coefficients, render);
    let at_thin = cloud(&thin).radiant_exitance(Vec3::new(0.99875, 0.0, 0.05)).x;
    assert!(
        at_thin > 2.0 * exits[0].1,
        "density 1: {at_thin}, density 4: {}",
        exits[0].1
    );
}

/// A painted map is a file of the scene: editing it changes the scene's hash and the colour
/// cache's key. Mistakes are errors naming their key: a `colour` beside the map, a map whose
/// mean reflectance is 1, an unknown key in the map's table, a missing image.
#[test]
fn a_reflectance_map_is_keyed_by_its_image_and_its_errors_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    write_bands(dir.path());
    let light = "type = \"directional\"\ndirection = [0, 0, -1]\nirradiance = [1, 1, 1]";
    let material = format!("diffuse_reflectance = {BANDS_MAP}\nmean_free_path = 0.1");
    let key = |l: &LoadedScene| {
        let m = l.scene.objects()[0].medium().unwrap();
        let shape = l.scene.objects()[0].shape();
        let h = crate::prepare::field_cache::voxel_size(&l.scene.settings.cache, shape);
        let role = crate::prepare::field_cache::FieldRole::Colour;
        crate::prepare::field_cache::field_key(m, role, shape, h, false)
            .expect("a procedural colour")
            .hash_hex()
    };
    let first = scene_in(dir.path(), light, &material, "");
    write_png(&dir.path().join("bands.png"), 8, 9, |i, j| {
        if (i, j) == (2, 4) {
            [255, 0, 0]
        } else {
            BANDS[j as usize / 3]
        }
    });
    let edited = scene_in(dir.path(), light, &material, "");
    assert_ne!(first.fingerprint.hash(), edited.fingerprint.hash());
    assert_ne!(key(&first), key(&edited));

    let error = |material: &str| {
        let src = format!(
            "[camera]\nposition = [0, 0, 5]\n\n[materials.m]\ntype = \"translucent\"\n{material}\n\n\
             [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n"
        );
        match parse_scene(&dir.path().join("s.toml").display().to_string(), &src) {
            Ok(_) => panic!("{material}: accepted"),
            Err(e) => e.to_string(),
        }
    };
    let e = error(&format!(
        "{material}\ncolour = {{ type = \"constant\", value = [0.5, 0.5, 0.5] }}"
    ));
    assert!(e.contains("materials.m.colour") && e.contains("painted map"), "{e}");
    write_png(&dir.path().join("white.png"), 2, 2, |_, _| [255, 255, 255]);
    let e = error("diffuse_reflectance = { type = \"texture\", path = \"white.png\" }\nmean_free_path = 0.1");
    assert!(
        e.contains("materials.m.diffuse_reflectance.path") && e.contains("mean reflectance"),
        "{e}"
    );
    let e = error("diffuse_reflectance = { type = \"texture\", pth = \"bands.png\" }\nmean_free_path = 0.1");
    assert!(
        e.contains("diffuse_reflectance") && e.contains("unknown field `pth`"),
        "{e}"
    );
    let e = error("diffuse_reflectance = { type = \"texture\", path = \"none.png\" }\nmean_free_path = 0.1");
    assert!(
        e.contains("materials.m.diffuse_reflectance.path") && e.contains("none.png"),
        "{e}"
    );
    let e = error("diffuse_reflectance = { type = \"texture\", path = \"bands.png\" }");
    assert!(e.contains("mean_free_path"), "{e}");
}
