//! The render-farm driver (`tools/distribute.py`) on a real local Dask cluster: a scheduler and
//! two worker processes on 127.0.0.1, one of which is killed during the run.
//!
//! The driver needs Python with `dask` and `distributed`: `.ci/run` creates the pinned virtual
//! environment `target/farm-venv` and sets `TRANSLUCENT_FARM_PYTHON` to its interpreter. Without
//! one (`$TRANSLUCENT_FARM_PYTHON`, else `target/farm-venv/bin/python`) the test prints a note
//! and passes without checking, as the pyopenvdb tests do.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use super::tiles::TURNTABLE;

/// The Python with `distributed`, or `None` (with a note) when there is none. One named by
/// `TRANSLUCENT_FARM_PYTHON` must work: CI sets it, and a broken one fails the test.
fn farm_python() -> Option<PathBuf> {
    let named = std::env::var_os("TRANSLUCENT_FARM_PYTHON").map(PathBuf::from);
    let python = named
        .clone()
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target/farm-venv/bin/python"));
    let ok = Command::new(&python)
        .args(["-c", "import dask, distributed"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok || named.is_none(),
        "TRANSLUCENT_FARM_PYTHON={} cannot import dask and distributed",
        python.display()
    );
    if !ok {
        println!(
            "note: {} with dask and distributed is absent (.ci/run creates it); skipping the render-farm cluster test",
            python.display()
        );
        return None;
    }
    Some(python)
}

/// Kills the processes it holds when dropped, so a failing test leaves no cluster behind.
struct Procs(Vec<Child>);

impl Drop for Procs {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn wait_for(what: &str, timeout: Duration, mut ready: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ready() {
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn a_local_cluster_renders_4_tiles_x_2_frames_identically_despite_a_killed_worker() {
    let Some(python) = farm_python() else { return };
    let bin = env!("CARGO_BIN_EXE_translucent");
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.toml"), TURNTABLE.replace("[12, 10]", "[24, 16]")).unwrap();

    // The one-process renders, with caches of their own.
    for f in ["1", "2"] {
        let st = Command::new(bin)
            .args(["render", "s.toml", "--frame", f, "--no-png", "--reproducible", "-q"])
            .args([
                "--cache",
                "ref-cache",
                "--light-cache",
                "ref-cache",
                "-o",
                &format!("ref.{f}.exr"),
            ])
            .current_dir(d)
            .status()
            .unwrap();
        assert!(st.success());
    }

    // A scheduler and two worker processes (no nanny, so killing one kills that worker) on
    // the loopback interface.
    let sched_file = d.join("scheduler.json");
    let mut procs = Procs(Vec::new());
    let quiet = || Stdio::null();
    procs.0.push(
        Command::new(&python)
            .args([
                "-m",
                "distributed.cli.dask_scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
            ])
            .arg(&sched_file)
            .stdout(quiet())
            .stderr(quiet())
            .spawn()
            .expect("dask scheduler starts"),
    );
    wait_for("the scheduler file", Duration::from_secs(30), || {
        std::fs::read_to_string(&sched_file)
            .is_ok_and(|s| serde_json::from_str::<serde_json::Value>(&s).is_ok_and(|v| v["address"].is_string()))
    });
    let info: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&sched_file).unwrap()).unwrap();
    let address = info["address"].as_str().unwrap().to_string();
    assert!(address.starts_with("tcp://127.0.0.1:"), "{address}");
    for _ in 0..2 {
        procs.0.push(
            Command::new(&python)
                .args([
                    "-m",
                    "distributed.cli.dask_worker",
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--host",
                    "127.0.0.1",
                    "--no-dashboard",
                ])
                .arg("--scheduler-file")
                .arg(&sched_file)
                .stdout(quiet())
                .stderr(quiet())
                .spawn()
                .expect("dask worker starts"),
        );
    }

    let driver = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/distribute.py");
    let mut run = Command::new(&python)
        .arg(driver)
        .args([
            "s.toml",
            "--frames",
            "1-2",
            "--tiles",
            "4",
            "--scheduler",
            &address,
            "--threads",
            "1",
        ])
        .args([
            "--binary",
            bin,
            "-o",
            "out/frame.####.exr",
            "--cache-dir",
            "cache",
            "--summary",
            "summary.json",
        ])
        .args(["--", "--reproducible"])
        .current_dir(d)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Kill one worker as soon as the first tile is written: tiles and merges remain.
    let tiles = d.join("out/tiles");
    wait_for("the first tile", Duration::from_secs(60), || {
        std::fs::read_dir(&tiles).is_ok_and(|r| {
            r.filter_map(Result::ok)
                .any(|e| e.path().extension().is_some_and(|x| x == "exr"))
        })
    });
    procs.0[1].kill().unwrap();
    procs.0[1].wait().unwrap();
    let start = Instant::now();
    loop {
        if run.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = run.kill();
            panic!("the driver did not finish");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let out = run.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "distribute.py failed: {err}");
    assert!(err.contains("merge-2 done") && err.contains("[11/11]"), "{err}");

    // The merged frames are the one-process renders, byte for byte.
    for f in ["1", "2"] {
        let farm = std::fs::read(d.join(format!("out/frame.000{f}.exr"))).unwrap();
        let one = std::fs::read(d.join(format!("ref.{f}.exr"))).unwrap();
        assert!(
            farm == one,
            "frame {f} from the farm differs from the one-process render"
        );
    }
    // The worker was gone before the end.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["workers"], 1, "{summary}");
    // The caches were baked once, by the bake task: it ran once, and no render baked.
    let logs = d.join("out/farm-logs");
    let bake = std::fs::read_to_string(logs.join("bake.log")).unwrap();
    assert_eq!(bake.matches("$ [").count(), 1, "{bake}");
    let mut renders = 0;
    for e in std::fs::read_dir(&logs).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("render-") {
            let log = std::fs::read_to_string(&p).unwrap();
            assert!(!log.contains("baked"), "{name} baked a cache: {log}");
            assert!(log.contains("light cache: light 0 over object 0 from"), "{name}: {log}");
            renders += 1;
        }
    }
    assert_eq!(renders, 8);
    // The cache folder holds what the bake wrote and nothing more (one file per cache).
    let caches = std::fs::read_dir(d.join("cache")).unwrap().count();
    let reference = std::fs::read_dir(d.join("ref-cache")).unwrap().count();
    assert_eq!(caches, reference);
}
