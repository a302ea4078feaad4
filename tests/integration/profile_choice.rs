//! Issue 29: which diffusion profile a scene gets and what `info` says of it, and Burley's
//! normalized diffusion (`multiple_scattering = "burley"`) end to end.
//!
//! The rule (docs/dipole.md, "Which profile"): a scene gets the model it names. `"tabulated"`
//! and `"burley"` at a boundary index the profile table lacks are load errors at `eta` naming
//! the table's indices; nothing falls back to the dipole, so no user is silently given another
//! model; `info` says per object which profile serves it and why.

/// A scene of two spheres of material `a` and `b` (TOML bodies), lit by a point light.
fn two_spheres(a: &str, b: &str) -> String {
    format!(
        "[camera]\nposition = [0.0, 0.0, 6.0]\nlook_at = [0.0, 0.0, 0.0]\nresolution = [16, 16]\n\n\
         [render]\nspp = 1\ndipole_points = 4000\n\n\
         [[lights]]\ntype = \"point\"\nposition = [2.0, 2.0, 4.0]\nintensity = [10.0, 10.0, 10.0]\n\n\
         [materials.a]\ntype = \"translucent\"\nsigma_s = [2.0, 2.0, 2.0]\nsigma_a = [0.1, 0.2, 0.3]\nroughness = 0.0\n{a}\n\n\
         [materials.b]\ntype = \"translucent\"\nsigma_s = [2.0, 2.0, 2.0]\nsigma_a = [0.1, 0.2, 0.3]\nroughness = 0.0\n{b}\n\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [-1.2, 0.0, 0.0]\nradius = 1.0\nmaterial = \"a\"\n\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [1.2, 0.0, 0.0]\nradius = 1.0\nmaterial = \"b\"\n"
    )
}

/// `translucent info` of `src`, its stdout and whether it succeeded, with stderr.
fn info(src: &str) -> (bool, String, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, src).unwrap();
    let out = super::util::run(dir.path(), &["info", path.to_str().unwrap()]);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The `# multiple scattering` line of object `i`.
fn line(out: &str, i: usize) -> String {
    let head = format!("# multiple scattering   object {i}: ");
    out.lines()
        .find(|l| l.starts_with(&head))
        .unwrap_or_else(|| panic!("no {head:?} in\n{out}"))
        .to_string()
}

#[test]
fn info_names_each_objects_profile_and_why() {
    let (ok, out, err) = info(&two_spheres(
        "eta = 1.3\nmultiple_scattering = \"tabulated\"",
        "eta = 1.3\nmultiple_scattering = \"dipole\"",
    ));
    assert!(ok, "{err}");
    let (a, b) = (line(&out, 0), line(&out, 1));
    assert!(
        a.contains("the tabulated profile") && a.contains("as asked (multiple_scattering = \"tabulated\")"),
        "{a}"
    );
    assert!(
        b.contains("the dipole") && b.contains("as asked") && b.contains("\"tabulated\" would give"),
        "{b}"
    );
    // An index no table will hold: the dipole, and why "tabulated" is not offered.
    let (ok, out, err) = info(&two_spheres(
        "eta = 2.5\nmultiple_scattering = \"dipole\"",
        "eta = 1.5\nmultiple_scattering = \"burley\"",
    ));
    assert!(ok, "{err}");
    let (a, b) = (line(&out, 0), line(&out, 1));
    assert!(
        a.contains("the dipole") && a.contains("\"tabulated\" is not available here") && a.contains("2.5"),
        "{a}"
    );
    assert!(
        b.contains("Burley's normalized diffusion") && b.contains("as asked"),
        "{b}"
    );
}

/// `"tabulated"` or `"burley"` where the table lacks the index: a load error at the material's
/// `eta`, naming the model and the dipole as the way out; never the dipole in its place.
#[test]
fn an_index_the_table_lacks_is_a_load_error_not_a_fall_back() {
    for model in ["tabulated", "burley"] {
        let (ok, out, err) = info(&two_spheres(
            &format!("eta = 2.5\nmultiple_scattering = \"{model}\""),
            "eta = 1.3",
        ));
        assert!(!ok, "{model}: loaded\n{out}");
        assert!(
            err.contains("materials.a.eta")
                && err.contains(&format!("multiple_scattering = \"{model}\" needs the profile table"))
                && err.contains("2.5")
                && err.contains("\"dipole\""),
            "{model}: {err}"
        );
    }
}

/// Burley's profile is scaled to the table's albedo, so the asked `diffuse_reflectance` is
/// rendered back (single and multiple layers, per unit entered flux) within 2 % per channel
/// on a slab-like sphere at eta 1.3, as the tabulated profile's is
/// (`tabulated::tabulated_colour_round_trips_through_a_rendered_slab`).
#[test]
fn burley_colour_round_trips_through_a_rendered_slab() {
    crate::tabulated::assert_colours_round_trip("burley", &[[0.7, 0.4, 0.15], [0.05, 0.2, 0.5]]);
}

/// Burley's radial profile against the reference, the bins of `tabulated::radial_table` (the
/// same scene, seed and reference, so its reference column is that test's): `cargo test
/// --release --test integration profile_choice::burley_radial_table -- --ignored --nocapture`.
#[test]
#[ignore = "measurement for docs/dipole.md; run with --ignored --nocapture"]
fn burley_radial_table() {
    let edges = [0.0, 1.0, 2.0, 3.0, 4.5, 6.0, 8.0, 10.0];
    for eta in [1.0, 1.3] {
        for albedo in [0.95, 0.99] {
            let rows = crate::tabulated::radial_bins("burley", albedo, eta, &edges, 256);
            for (k, bin) in rows.into_iter().enumerate() {
                let (b, r, se) = (bin.fast, bin.reference, bin.se);
                println!(
                    "eta {eta} albedo {albedo} r {}..{} mfp: burley {b:.4e}, reference {r:.4e} +- {se:.1e}, ratio {:.3}",
                    edges[k],
                    edges[k + 1],
                    b / r
                );
            }
        }
    }
}
