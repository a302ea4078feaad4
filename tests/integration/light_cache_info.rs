//! `translucent info` on light caches (issue 24): per object and light, the share of a baked
//! cache's cells above the interpolation error bound and whether the auto rule uses the cache
//! or marches the light, read from the files already in the cache folder (nothing is baked);
//! before a bake it says the share is not known yet.

use std::path::Path;

use crate::util::{command, ok};

/// `translucent info s.toml` in `dir`: its standard output.
fn info(dir: &Path) -> String {
    let out = command(dir).args(["info", "s.toml"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A sphere (eta 1, straight connection) under a point light and a wide sphere light at g 0
/// (SH-cached), with the density `density`.
fn scene(density: &str) -> String {
    format!(
        "[camera]\nposition = [0, 0, 4]\nresolution = [8, 8]\n\
         [render]\nlight_path = \"straight\"\nlight_cache_resolution = 24\nshadow_steps = 24\n\
         [[lights]]\ntype = \"point\"\nposition = [2, 3, 4]\nintensity = [20, 20, 20]\n\
         [[lights]]\ntype = \"sphere\"\nposition = [0.0, 4.5, 0.0]\nradius = 3.0\nradiance = [0.4, 0.4, 0.4]\n\
         [materials.m]\ntype = \"translucent\"\nsigma_s = [1.5, 1.0, 0.6]\nsigma_a = [0.3, 0.5, 0.9]\ng = 0\n\
         eta = 1.0\nmultiple_scattering = \"none\"\n{density}\
         [[objects]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"m\"\n"
    )
}

/// Before a bake `info` says each cache is not baked yet; after `bake` it gives the same
/// flagged count per light as the bake report and says the cache is used. A medium whose
/// delta cache is mostly above the bound (fbm detail finer than its voxels) is reported as
/// not used, marched, with its share.
#[test]
fn info_gives_each_light_caches_flagged_share_and_the_rules_verdict() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), scene("")).unwrap();
    let before = info(dir.path());
    for l in 0..2 {
        let what = if l == 0 { "light cache" } else { "SH light cache" };
        let want = format!("object 0, light {l}: {what} not baked yet");
        assert!(before.contains(&want), "{want}: {before}");
    }
    let out = command(dir.path()).args(["bake", "s.toml"]).output().unwrap();
    let bake = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The bake report's flagged counts, light by light.
    let counts: Vec<&str> = bake
        .lines()
        .filter_map(|l| l.trim().strip_prefix("computed"))
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    assert_eq!(counts.len(), 2, "{bake}");
    let after = info(dir.path());
    for (l, n) in counts.iter().enumerate() {
        let line = after
            .lines()
            .find(|x| x.contains(&format!("object 0, light {l}:")) && x.contains("cells ("))
            .unwrap_or_else(|| panic!("light {l}: {after}"));
        assert!(line.contains(&format!(": used: {n} cells (")), "{n}: {line}");
    }
    let fbm = "density = { type = \"fbm\", octaves = 4, frequency = 24.0, seed = 3, offset = 0.5, scale = 1.5, \
               min = 0.0, max = 2.0 }\n";
    std::fs::write(dir.path().join("s.toml"), scene(fbm)).unwrap();
    ok(dir.path(), &["bake", "s.toml"]);
    let text = info(dir.path());
    let line = text
        .lines()
        .find(|x| x.contains("object 0, light 0: light cache"))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(
        line.contains("not used, marched: ") && line.contains("% of its cells are above"),
        "{line}"
    );
}
