//! Cryptomatte (issue 31): an edge pixel between two objects carries both ids with the
//! coverage each has of it, every pixel's coverages sum to its alpha, and the header the
//! binary writes holds the specification's metadata with a manifest that decodes to the ids
//! in the pixels, beside the preview layer of the ids' colours.

use std::collections::BTreeMap;

use translucent::image::cryptomatte::{
    id_of_name, murmur3_x86_32, preview_rgb, type_key, MATERIAL_TYPE, OBJECT_TYPE, RANKS,
};
use translucent::image::exr_io::{read_exr, read_exr_meta};
use translucent::image::Film;
use translucent::prepare::Prepared;
use translucent::render::render;

use super::scene;

/// The `(id, coverage)` pairs of pixel `i` of type `t`, rank by rank.
fn ranks(film: &Film, t: &str, i: usize) -> Vec<(f32, f32)> {
    (0..RANKS)
        .map(|r| {
            let layer = format!("{t}{:02}", r / 2);
            let (id, cov) = if r % 2 == 0 { ("R", "G") } else { ("B", "A") };
            (
                value(film, &format!("{layer}.{id}"), i),
                value(film, &format!("{layer}.{cov}"), i),
            )
        })
        .collect()
}

/// The value of channel `name` at pixel `i`, whether the film holds it as a single channel
/// or as a component of an RGB layer.
fn value(film: &Film, name: &str, i: usize) -> f32 {
    if let Some(c) = film.channel(name) {
        return c[i];
    }
    let (layer, c) = name.rsplit_once('.').unwrap();
    let k = ["R", "G", "B"].iter().position(|x| *x == c).unwrap();
    film.layer(layer).unwrap_or_else(|| panic!("no channel {name}"))[i][k]
}

/// Two opaque quads at z = -5 meet at x = 0, the centre of a 3 x 3 image's middle column:
/// `left` (material `red`) covers x < 0 and `right` (material `blue`) x > 0. The middle
/// column's pixels carry both objects' and both materials' ids, each with about half the
/// samples (binomial error), ranks 0 and 1; the outer columns carry one id at coverage 1.
#[test]
fn a_half_covered_edge_pixel_carries_both_ids() {
    let dir = tempfile::tempdir().unwrap();
    let quad = |name: &str, x0: f32, x1: f32| {
        let p = dir.path().join(name);
        std::fs::write(
            &p,
            format!("v {x0} -100 -5\nv {x1} -100 -5\nv {x1} 100 -5\nv {x0} 100 -5\nf 1 2 3\nf 1 3 4\n"),
        )
        .unwrap();
        p.display().to_string()
    };
    let (left, right) = (quad("left.obj", -100.0, 0.0), quad("right.obj", 0.0, 100.0));
    let spp = 1024;
    let src = format!(
        "[camera]\nposition = [0.0, 0.0, 0.0]\nlook_at = [0.0, 0.0, -1.0]\nfov = 30.0\nresolution = [3, 3]\n\n\
         [render]\nspp = {spp}\naovs = [\"cryptomatte\"]\n\n\
         [materials.red]\ntype = \"diffuse\"\nalbedo = [0.5, 0.1, 0.1]\n\n\
         [materials.blue]\ntype = \"diffuse\"\nalbedo = [0.1, 0.1, 0.5]\n\n\
         [[objects]]\ntype = \"mesh\"\npath = {left:?}\nmaterial = \"red\"\n\n\
         [[objects]]\ntype = \"mesh\"\npath = {right:?}\nmaterial = \"blue\"\n"
    );
    let film = render(&Prepared::procedural(scene(&src).scene), None).film;
    let (o_left, o_right) = (id_of_name("objects[0]"), id_of_name("objects[1]"));
    let (m_red, m_blue) = (id_of_name("red"), id_of_name("blue"));
    let se = (0.25 / spp as f32).sqrt();
    for y in 0..3 {
        for (t, a, b) in [(OBJECT_TYPE, o_left, o_right), (MATERIAL_TYPE, m_red, m_blue)] {
            assert_eq!(ranks(&film, t, y * 3)[..2], [(a, 1.0), (0.0, 0.0)], "{t} left column");
            assert_eq!(
                ranks(&film, t, y * 3 + 2)[..2],
                [(b, 1.0), (0.0, 0.0)],
                "{t} right column"
            );
            let mid = ranks(&film, t, y * 3 + 1);
            let mut ids = [mid[0].0, mid[1].0];
            ids.sort_by_key(|f| f.to_bits());
            let mut want = [a, b];
            want.sort_by_key(|f| f.to_bits());
            assert_eq!(ids, want, "{t} middle column: {mid:?}");
            for (_, c) in &mid[..2] {
                assert!((c - 0.5).abs() < 4.0 * se, "{t} middle column: {mid:?}");
            }
            assert!(mid[0].1 >= mid[1].1, "ranked by coverage: {mid:?}");
            assert!((mid[0].1 + mid[1].1 - 1.0).abs() < 1e-5, "{mid:?}");
            assert_eq!(mid[2..], [(0.0, 0.0); RANKS - 2]);
        }
    }
}

/// The binary writes Cryptomatte's channels and metadata: for each type its name, hash and
/// conversion under the key of its name, a manifest that decodes to each name's id, every id
/// in the pixels named by the manifest, the coverages of each pixel summing to its alpha
/// within 1e-5, and the preview layer holding the coverage-weighted colours of its names (two translucent spheres sharing a material, partly overlapping, and an opaque
/// floor, against the background).
#[test]
fn the_binary_writes_the_manifest_and_coverages_that_sum_to_alpha() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        "[camera]\nposition = [0.0, 1.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\nresolution = [24, 16]\n\n\
         [render]\nspp = 6\nview_steps = 4\nshadow_steps = 4\n\n\
         [[lights]]\ntype = \"point\"\nposition = [2.0, 3.0, 3.0]\nintensity = [20.0, 20.0, 20.0]\n\n\
         [materials.wax]\ntype = \"translucent\"\nsigma_s = [1.5, 1.0, 0.5]\nsigma_a = [0.5, 1.0, 1.5]\n\n\
         [materials.floor]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [-0.6, 0.0, 0.0]\nradius = 0.8\nmaterial = \"wax\"\n\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [0.6, 0.2, -0.5]\nradius = 0.8\nmaterial = \"wax\"\n\n\
         [[objects]]\ntype = \"plane\"\npoint = [0.0, -0.8, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"floor\"\n",
    )
    .unwrap();
    let out = crate::util::command(dir.path())
        .args([
            "render",
            "s.toml",
            "-o",
            "c.exr",
            "--no-png",
            "-q",
            "--cache",
            "off",
            "--light-cache",
            "off",
        ])
        .args(["--aov", "cryptomatte"])
        .output()
        .expect("the binary runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let path = dir.path().join("c.exr");
    let meta = read_exr_meta(&path).unwrap();
    let film = read_exr(&path).unwrap();
    for (t, names) in [
        (OBJECT_TYPE, vec!["objects[0]", "objects[1]", "objects[2]"]),
        (MATERIAL_TYPE, vec!["floor", "wax"]),
    ] {
        let key = type_key(t);
        let attr = |n: &str| {
            meta.cryptomatte
                .get(&format!("cryptomatte/{key}/{n}"))
                .unwrap_or_else(|| panic!("no cryptomatte/{key}/{n} in {:?}", meta.cryptomatte))
                .as_str()
        };
        assert_eq!(attr("name"), t);
        assert_eq!(attr("hash"), "MurmurHash3_32");
        assert_eq!(attr("conversion"), "uint32_to_float32");
        let manifest: BTreeMap<String, String> = serde_json::from_str(attr("manifest")).unwrap();
        assert_eq!(manifest.keys().map(String::as_str).collect::<Vec<_>>(), names);
        let ids: Vec<u32> = manifest
            .iter()
            .map(|(n, hex)| {
                let bits = u32::from_str_radix(hex, 16).unwrap();
                assert_eq!(bits, id_of_name(n).to_bits(), "{n}");
                bits
            })
            .collect();
        let (mut edges, mut kinds) = (0, std::collections::BTreeSet::new());
        let mut previews = std::collections::BTreeSet::new();
        for i in 0..24 * 16 {
            let r = ranks(&film, t, i);
            let sum: f32 = r.iter().map(|p| p.1).sum();
            let alpha = film.channel("A").unwrap()[i];
            assert!(
                (sum - alpha).abs() <= 1e-5,
                "{t} pixel {i}: coverages {r:?} sum to {sum}, alpha {alpha}"
            );
            for &(id, c) in &r {
                if c > 0.0 {
                    assert!(
                        ids.contains(&id.to_bits()),
                        "{t} pixel {i}: id {id} not in the manifest"
                    );
                    kinds.insert(id.to_bits());
                }
            }
            edges += (r[1].1 > 0.0) as u32;
            // The preview layer `T.R/G/B`: the coverage-weighted colours of the pixel's names
            // (at most three here, so all of them ranked), zero on the background.
            let mut want = [0.0f32; 3];
            for &(id, c) in r.iter().filter(|p| p.1 > 0.0) {
                let name = names.iter().find(|n| id_of_name(n).to_bits() == id.to_bits()).unwrap();
                let colour = preview_rgb(murmur3_x86_32(name.as_bytes(), 0));
                for k in 0..3 {
                    want[k] += c * colour[k];
                }
            }
            for (k, ch) in ["R", "G", "B"].iter().enumerate() {
                let got = value(&film, &format!("{t}.{ch}"), i);
                let tolerance = 1e-5 * want[k].abs().max(1.0);
                assert!(
                    (got - want[k]).abs() <= tolerance,
                    "{t}.{ch} pixel {i}: {got}, want {} from {r:?}",
                    want[k]
                );
            }
            if r[0].1 == 1.0 {
                previews.insert(value(&film, &format!("{t}.G"), i).to_bits());
            }
        }
        // Each name's whole pixels show one colour, distinct between names.
        assert_eq!(previews.len(), names.len(), "{t}: one preview colour per name");
        assert_eq!(kinds.len(), names.len(), "{t}: every name is seen");
        assert!(edges > 0, "{t}: some pixel carries two ids");
    }
}
