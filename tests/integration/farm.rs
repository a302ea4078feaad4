//! The render-farm driver (`tools/farm/distribute.py`) on a real local Dask cluster: a scheduler and
//! two worker processes on 127.0.0.1, one of which is killed while it runs a tile (found through
//! Linux's /proc). Every process logs to a file in the test's folder, and a failure prints them
//! all.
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

/// The cluster's processes (scheduler, workers, driver), killed when dropped so a failing test
/// leaves no cluster behind. Each one's standard output and error go to files in the test's
/// folder (files, not pipes: a pipe nobody reads fills up and blocks the writer), and Dask's
/// scratch space is there too (not the shared `/tmp/dask-scratch-space` of other runs).
struct Procs(Vec<(String, Child)>);

impl Procs {
    fn spawn(&mut self, dir: &Path, name: &str, cmd: &mut Command) -> usize {
        let out = std::fs::File::create(dir.join(format!("{name}.stdout"))).unwrap();
        let err = std::fs::File::create(dir.join(format!("{name}.stderr"))).unwrap();
        let child = cmd
            .env("DASK_TEMPORARY_DIRECTORY", dir.join("dask-scratch"))
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .spawn()
            .unwrap_or_else(|e| panic!("{name} starts: {e}"));
        self.0.push((name.to_string(), child));
        self.0.len() - 1
    }

    fn kill(&mut self, i: usize) {
        let c = &mut self.0[i].1;
        c.kill().unwrap();
        c.wait().unwrap();
    }
}

impl Drop for Procs {
    fn drop(&mut self) {
        for (_, c) in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// On a failing test (any panic: an assert, a timeout, an unwrap), prints every log the run
/// wrote: the driver's, the scheduler's and the workers' standard output and error, and the
/// driver's task logs (`out/farm-logs/*.log`). Declared before `Procs`, so it runs after the
/// processes are killed and their logs are complete.
struct LogsOnFailure<'a>(&'a Path);

impl Drop for LogsOnFailure<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("{}", logs(self.0));
        }
    }
}

/// Every `*.stdout`, `*.stderr` and `*.log` file in `dir` and `dir/out/farm-logs`, in name order.
fn logs(dir: &Path) -> String {
    let mut files: Vec<PathBuf> = [dir.to_path_buf(), dir.join("out/farm-logs")]
        .iter()
        .filter_map(|d| std::fs::read_dir(d).ok())
        .flatten()
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            p.extension()
                .is_some_and(|x| x == "stdout" || x == "stderr" || x == "log")
        })
        .collect();
    files.sort();
    let mut text = format!("==== logs of the farm run in {}\n", dir.display());
    for f in files {
        let body = std::fs::read_to_string(&f).unwrap_or_else(|e| format!("(unreadable: {e})"));
        text += &format!("==== {}\n{body}\n", f.strip_prefix(dir).unwrap_or(&f).display());
    }
    text
}

/// The `translucent render` processes whose parent is `pid` (Linux's /proc).
fn render_children(pid: u32) -> Vec<u32> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .filter_map(Result::ok)
        .filter_map(|e| e.file_name().to_str()?.parse::<u32>().ok())
        .filter(|child| {
            // `PID (COMM) STATE PPID ...`; COMM may hold spaces and parentheses.
            let stat = std::fs::read_to_string(format!("/proc/{child}/stat")).unwrap_or_default();
            let ppid = stat
                .rfind(')')
                .and_then(|i| stat[i + 1..].split_whitespace().nth(1)?.parse::<u32>().ok());
            let cmdline = std::fs::read(format!("/proc/{child}/cmdline")).unwrap_or_default();
            let mut args = cmdline.split(|&b| b == 0);
            ppid == Some(pid)
                && args.next().is_some_and(|a| a.ends_with(b"translucent"))
                && args.next() == Some(b"render".as_slice())
        })
        .collect()
}

fn wait_for(what: &str, timeout: Duration, mut ready: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ready() {
        assert!(
            start.elapsed() < timeout,
            "timed out after {timeout:?} waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn a_local_cluster_renders_4_tiles_x_2_frames_identically_despite_a_killed_worker() {
    let Some(python) = farm_python() else { return };
    let bin = env!("CARGO_BIN_EXE_translucent");
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 512 samples: a tile runs for a good part of a second, long enough to be caught running.
    let scene = TURNTABLE
        .replace("[12, 10]", "[24, 16]")
        .replace("spp = 1\n", "spp = 512\n");
    assert!(scene.contains("spp = 512"));
    std::fs::write(d.join("s.toml"), scene).unwrap();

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
    // the loopback interface; from here on a failure prints every log of the run.
    let _logs = LogsOnFailure(d);
    let sched_file = d.join("scheduler.json");
    let mut procs = Procs(Vec::new());
    procs.spawn(
        d,
        "scheduler",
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
            .arg(&sched_file),
    );
    wait_for("the scheduler file", Duration::from_secs(60), || {
        std::fs::read_to_string(&sched_file)
            .is_ok_and(|s| serde_json::from_str::<serde_json::Value>(&s).is_ok_and(|v| v["address"].is_string()))
    });
    let info: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&sched_file).unwrap()).unwrap();
    let address = info["address"].as_str().unwrap().to_string();
    assert!(address.starts_with("tcp://127.0.0.1:"), "{address}");
    let mut workers = Vec::new();
    for w in 0..2 {
        workers.push(
            procs.spawn(
                d,
                &format!("worker-{w}"),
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
                        "--name",
                        &format!("worker-{w}"),
                    ])
                    .arg("--scheduler-file")
                    .arg(&sched_file),
            ),
        );
    }

    let driver = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/farm/distribute.py");
    let run = procs.spawn(
        d,
        "driver",
        Command::new(&python)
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
            .current_dir(d),
    );
    // Once the first tile is written (the bake is done), kill a worker while it runs a tile,
    // and that tile's render with it, as when a node dies: tiles and merges remain, and the
    // interrupted tile must be run again on the other worker. The limits are generous: under
    // load (CI's two cores shared) starting Python processes that import distributed takes
    // seconds each.
    let tiles = d.join("out/tiles");
    // A driver that stops early fails the test at once with its status (and the logs), rather
    // than as a timeout waiting for a tile or a worker that will never come.
    let driver_alive = |procs: &mut Procs| {
        if let Some(st) = procs.0[run].1.try_wait().unwrap() {
            panic!("distribute.py exited ({st}) before a worker was killed");
        }
    };
    wait_for("the first tile", Duration::from_secs(180), || {
        driver_alive(&mut procs);
        std::fs::read_dir(&tiles).is_ok_and(|r| {
            r.filter_map(Result::ok)
                .any(|e| e.path().extension().is_some_and(|x| x == "exr"))
        })
    });
    let mut victim = None;
    wait_for("a worker running a tile", Duration::from_secs(120), || {
        driver_alive(&mut procs);
        victim = workers.iter().find_map(|&w| {
            let renders = render_children(procs.0[w].1.id());
            (!renders.is_empty()).then_some((w, renders))
        });
        victim.is_some()
    });
    let (w, renders) = victim.unwrap();
    procs.kill(w);
    for pid in renders {
        let _ = Command::new("kill").args(["-KILL", &pid.to_string()]).status();
    }
    let mut status = None;
    wait_for("the driver to finish", Duration::from_secs(180), || {
        status = procs.0[run].1.try_wait().unwrap();
        status.is_some()
    });
    let err = std::fs::read_to_string(d.join("driver.stderr")).unwrap();
    assert!(status.unwrap().success(), "distribute.py failed: {err}");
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
    // The scheduler saw the worker go, and the driver saw one worker at the end.
    let scheduler = std::fs::read_to_string(d.join("scheduler.stderr")).unwrap();
    let gone = format!("name: {} ", procs.0[w].0);
    assert!(
        scheduler
            .lines()
            .any(|l| l.contains("Remove worker addr") && l.contains(&gone)),
        "{scheduler}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["workers"], 1, "{summary}");
    // The caches were baked once, by the bake task: it ran once, and no render baked.
    let task_logs = d.join("out/farm-logs");
    let bake = std::fs::read_to_string(task_logs.join("bake.log")).unwrap();
    assert_eq!(bake.matches("$ [").count(), 1, "{bake}");
    let mut renders = 0;
    for e in std::fs::read_dir(&task_logs).unwrap() {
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
    // Passed: the logs are there for `--nocapture` (timings of a slow run).
    println!("{}", logs(d));
}
