//! Memory refused before it is taken (issue 12, item 5): a render whose film and a bake whose
//! grid cannot fit are refused with the estimate and what would fit, before allocating.
//!
//! Each runs the binary under a 4 GiB address-space cap (`ulimit -v`, which
//! `translucent::memory::available_bytes` reads): an allocation past the cap would abort the
//! process (signal, exit 134), so the CLI's error exit (2) with the message shows that the refusal came
//! first, whatever memory the test machine has. The same cap lets a small render and bake
//! through. Linux only (the cap is read from /proc).
#![cfg(target_os = "linux")]

use std::path::Path;
use std::process::Output;

/// The address-space cap, KiB (4 GiB).
const CAP_KIB: u64 = 4 << 20;

fn capped(dir: &Path, args: &[&str]) -> Output {
    std::process::Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {CAP_KIB} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_translucent"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("sh runs the binary")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_film_that_cannot_fit_is_refused_before_it_is_allocated() {
    let dir = tempfile::tempdir().unwrap();
    // 8192 x 8192 pixels at translucent::image::film::PEAK_BYTES_PER_PIXEL bytes each (18 GiB
    // at 288), past the 4 GiB cap.
    let o = capped(
        dir.path(),
        &[
            "render",
            "--size",
            "8192x8192",
            "--cache",
            "off",
            "--light-cache",
            "off",
            "-q",
            "-o",
            "big.exr",
        ],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    let need = translucent::image::film::estimated_peak_bytes(8192, 8192, 0) as f64 / (1u64 << 30) as f64;
    assert!(need > 4.0, "{need}");
    assert!(
        e.contains(&format!("a 8192 x 8192 render needs about {need:.1} GiB of memory but")),
        "{e}"
    );
    assert!(e.contains("pixels would fit (--size or camera.resolution)"), "{e}");
    assert!(!dir.path().join("big.exr").exists());
    // Under the same cap a small render goes through.
    let o = capped(
        dir.path(),
        &[
            "render",
            "--size",
            "8x6",
            "--spp",
            "1",
            "--cache",
            "off",
            "--light-cache",
            "off",
            "-q",
            "-o",
            "small.exr",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.path().join("small.exr").exists());
}

#[test]
fn a_bake_whose_grid_cannot_fit_is_refused_before_it_is_allocated() {
    let dir = tempfile::tempdir().unwrap();
    // The default sphere at 1600 voxels across: about 4.3 M needed bricks of 4 KiB (baked
    // values and final array), some 17 GiB, past the cap.
    let o = capped(
        dir.path(),
        &["bake", "-o", "c", "--resolution", "1600", "--no-light-cache", "-q"],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("-voxel cache ("), "{e}");
    assert!(e.contains("GiB of memory but"), "{e}");
    assert!(e.contains("a voxel size of at least"), "{e}");
    let written = std::fs::read_dir(dir.path().join("c"))
        .map(|d| {
            d.flatten()
                .filter(|f| f.path().extension().is_some_and(|x| x == "tcache"))
                .count()
        })
        .unwrap_or(0);
    assert_eq!(written, 0, "no cache is written");
    // Under the same cap a small bake goes through.
    let o = capped(
        dir.path(),
        &["bake", "-o", "c", "--resolution", "8", "--no-light-cache", "-q"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}
