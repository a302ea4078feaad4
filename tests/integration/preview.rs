//! `translucent preview` (issue 26): the real window under Xvfb, captured from the X server
//! (XGetImage of the root window, through x11-dl, the loader minifb itself uses): it opens,
//! shows a non-black image from the first pass, and shows another image after the scene file
//! is edited; a save that breaks the file keeps the image; `S` writes it as EXR and `Q` quits
//! (keys sent with XSendEvent). Also: no display is one clear line and an error exit, and a
//! reload after a light moved re-bakes that light's cache alone.
//!
//! The Xvfb test needs the `Xvfb` binary (Debian's `xvfb`, which .ci/run installs): under
//! `CI=true` its absence fails the test; elsewhere the test prints why it is skipped.

use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use translucent::prepare::{prepare, CacheMode, PrepareOptions};
use translucent::preview::prepare_summary;
use translucent::scene::{parse_scene, DEFAULT_SCENE};

use super::util::command;

/// A child process ended when dropped (each of ours, by its own handle).
struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `Xvfb` on the `PATH`, if there is one.
fn xvfb() -> Option<std::path::PathBuf> {
    std::env::var_os("PATH")?
        .to_str()?
        .split(':')
        .map(|d| Path::new(d).join("Xvfb"))
        .find(|p| p.is_file())
}

/// Starts Xvfb on a free display (it picks it: `-displayfd`); the server and its `:N`.
fn start_xvfb(bin: &Path) -> (Killed, String) {
    let mut child = Command::new(bin)
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "320x240x24",
            "-br",
            "-nolisten",
            "tcp",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("Xvfb starts");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .expect("Xvfb names its display");
    let n: u32 = line.trim().parse().unwrap_or_else(|_| panic!("Xvfb wrote {line:?}"));
    (Killed(child), format!(":{n}"))
}

/// The root window of `display` as 8-bit RGB triples (its width and height first).
fn screenshot(display: &str) -> (usize, usize, Vec<[u8; 3]>) {
    use x11_dl::xlib;
    let xl = xlib::Xlib::open().expect("libX11 loads");
    let name = std::ffi::CString::new(display).unwrap();
    // SAFETY: Xlib calls on a display this function opens and closes; the image is read
    // within its bounds through its own get_pixel and freed through its own destroy_image.
    unsafe {
        let d = (xl.XOpenDisplay)(name.as_ptr());
        assert!(!d.is_null(), "cannot open {display}");
        let screen = (xl.XDefaultScreen)(d);
        let root = (xl.XRootWindow)(d, screen);
        let (w, h) = ((xl.XDisplayWidth)(d, screen), (xl.XDisplayHeight)(d, screen));
        let img = (xl.XGetImage)(d, root, 0, 0, w as u32, h as u32, (xl.XAllPlanes)(), xlib::ZPixmap);
        assert!(!img.is_null(), "XGetImage failed");
        let get = (*img).funcs.get_pixel.expect("get_pixel");
        let (rm, gm, bm) = ((*img).red_mask, (*img).green_mask, (*img).blue_mask);
        let channel =
            |p: std::os::raw::c_ulong, mask: std::os::raw::c_ulong| ((p & mask) >> mask.trailing_zeros()) as u8;
        let mut pixels = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let p = get(img, x, y);
                pixels.push([channel(p, rm), channel(p, gm), channel(p, bm)]);
            }
        }
        (*img).funcs.destroy_image.expect("destroy_image")(img);
        (xl.XCloseDisplay)(d);
        (w as usize, h as usize, pixels)
    }
}

/// Sends key `keysym` down (or up) to the top-level windows of `display`, as a keyboard would
/// (XSendEvent: Xvfb has no keyboard of its own to press).
fn key(display: &str, keysym: u32, down: bool) {
    use x11_dl::xlib;
    let xl = xlib::Xlib::open().expect("libX11 loads");
    let name = std::ffi::CString::new(display).unwrap();
    // SAFETY: Xlib calls on a display this function opens and closes; the children list is
    // freed with XFree as XQueryTree requires.
    unsafe {
        let d = (xl.XOpenDisplay)(name.as_ptr());
        assert!(!d.is_null(), "cannot open {display}");
        let root = (xl.XDefaultRootWindow)(d);
        let (mut r, mut parent, mut children, mut n) = (0, 0, std::ptr::null_mut(), 0);
        (xl.XQueryTree)(d, root, &mut r, &mut parent, &mut children, &mut n);
        // (A key that closes the window finds none to send its release to.)
        assert!(n > 0 || !down, "no window on {display}");
        for i in 0..n as usize {
            let window = *children.add(i);
            let mut ev: xlib::XEvent = std::mem::zeroed();
            ev.key = xlib::XKeyEvent {
                type_: if down { xlib::KeyPress } else { xlib::KeyRelease },
                serial: 0,
                send_event: 1,
                display: d,
                window,
                root,
                subwindow: 0,
                time: 0,
                x: 1,
                y: 1,
                x_root: 1,
                y_root: 1,
                state: 0,
                keycode: (xl.XKeysymToKeycode)(d, keysym as std::os::raw::c_ulong) as u32,
                same_screen: 1,
            };
            let mask = if down { xlib::KeyPressMask } else { xlib::KeyReleaseMask };
            (xl.XSendEvent)(d, window, 0, mask, &mut ev);
        }
        if !children.is_null() {
            (xl.XFree)(children.cast());
        }
        (xl.XFlush)(d);
        (xl.XCloseDisplay)(d);
    }
}

/// Presses and releases `keysym` (apart, so the window's loop sees it down in one frame).
fn tap(display: &str, keysym: u32) {
    key(display, keysym, true);
    std::thread::sleep(Duration::from_millis(200));
    key(display, keysym, false);
}

/// The first screenshot of `display` for which `ok` holds, polled for up to 10 s (a frame
/// reaches the screen at the window's next update, 1/30 s after it came), else the last one.
fn shot_until(display: &str, ok: impl Fn(&[[u8; 3]]) -> bool) -> Vec<[u8; 3]> {
    let start = Instant::now();
    loop {
        let shot = screenshot(display).2;
        if ok(&shot) || start.elapsed() > Duration::from_secs(10) {
            return shot;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Pixels brighter than black (any channel above 8).
fn lit(pixels: &[[u8; 3]]) -> usize {
    pixels.iter().filter(|p| p.iter().any(|&c| c > 8)).count()
}

/// The sums of red and of green over `pixels`.
fn red_green(pixels: &[[u8; 3]]) -> (u64, u64) {
    pixels
        .iter()
        .fold((0, 0), |(r, g), p| (r + p[0] as u64, g + p[1] as u64))
}

/// Waits until the preview's standard error holds `text` `times` times; panics with what it
/// printed after `limit` (a generous limit on a loaded machine, not a timing).
fn wait_for(log: &Mutex<String>, text: &str, times: usize, limit: Duration) {
    let start = Instant::now();
    while log.lock().unwrap().matches(text).count() < times {
        assert!(
            start.elapsed() < limit,
            "no {text:?} (x{times}) from the preview after {limit:?}; it printed:\n{}",
            log.lock().unwrap()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

const SCENE: &str = "[camera]\nposition = [0, 0, 5]\nresolution = [160, 120]\n[render]\nspp = 16\n\
                     [[lights]]\ntype = \"point\"\nposition = [0, 3, 3]\nintensity = [20, 20, 20]\n\
                     [materials.m]\ntype = \"diffuse\"\nalbedo = [0.6, 0.6, 0.6]\n\
                     [[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1.5\nmaterial = \"m\"\n";

/// The window under Xvfb: a non-black image after the first pass, the same after the last;
/// then the light turns red in the file and the window's image turns red.
#[test]
fn the_window_shows_the_scene_and_follows_an_edit() {
    let Some(bin) = xvfb() else {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "Xvfb is missing under CI (.ci/run installs Debian's xvfb)"
        );
        println!("skipped: no Xvfb on the PATH (apt-get install xvfb)");
        return;
    };
    let (_server, display) = start_xvfb(&bin);
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let mut child = command(dir.path())
        .args(["preview", "scene.toml", "-j", "2"])
        .env("DISPLAY", &display)
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let stderr = child.stderr.take().unwrap();
    let mut preview = Killed(child);
    let log = Arc::new(Mutex::new(String::new()));
    let sink = log.clone();
    std::thread::spawn(move || {
        let mut r = BufReader::new(stderr);
        let mut buf = [0u8; 4096];
        while let Ok(n) = r.read(&mut buf) {
            if n == 0 {
                break;
            }
            sink.lock().unwrap().push_str(&String::from_utf8_lossy(&buf[..n]));
        }
    });
    let limit = Duration::from_secs(120);
    wait_for(&log, "preview: first image after", 1, limit);
    let first = shot_until(&display, |p| lit(p) * 50 > 160 * 120);
    assert!(
        lit(&first) * 50 > 160 * 120,
        "the first image is black: {} lit pixels",
        lit(&first)
    );
    wait_for(&log, "preview: done", 1, limit);
    std::thread::sleep(Duration::from_millis(300));
    let before = shot_until(&display, |p| lit(p) * 50 > 160 * 120);
    let (r0, g0) = red_green(&before);
    assert!(lit(&before) * 50 > 160 * 120 && r0.abs_diff(g0) * 10 < r0, "{r0} {g0}");

    let text = std::fs::read_to_string(&scene).unwrap();
    assert!(
        text.contains("intensity = [20, 20, 20]"),
        "the light's line is not in the scene"
    );
    std::fs::write(
        &scene,
        text.replace("intensity = [20, 20, 20]", "intensity = [40, 4, 4]"),
    )
    .unwrap();
    wait_for(&log, "preview: updated image", 1, limit);
    wait_for(&log, "preview: done", 2, limit);
    let after = shot_until(&display, |p| {
        let (r, g) = red_green(p);
        r > 3 * g
    });
    let (r1, g1) = red_green(&after);
    let changed = before.iter().zip(&after).filter(|(a, b)| a != b).count();
    assert!(changed * 50 > 160 * 120, "the screen did not change: {changed} pixels");
    assert!(
        r1 > 3 * g1,
        "the edited light is red, the screen is not: red {r1}, green {g1}"
    );

    // A save that breaks the file: the error, and the image stays.
    let red = std::fs::read_to_string(&scene).unwrap();
    std::fs::write(&scene, red.replace("radius = 1.5", "radius = -1.5")).unwrap();
    wait_for(&log, "preview: keeping the last image", 1, limit);
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(screenshot(&display).2, after, "an invalid save changed the image");
    assert!(
        log.lock().unwrap().contains("objects[0].radius"),
        "{}",
        log.lock().unwrap()
    );

    // S writes the image shown as an EXR; Q quits, with success.
    tap(&display, x11_dl::keysym::XK_s);
    wait_for(&log, "preview: wrote preview.exr", 1, limit);
    let exr = translucent::image::exr_io::read_exr(&dir.path().join("preview.exr")).unwrap();
    assert_eq!((exr.width, exr.height), (160, 120));
    let (r, g) = exr
        .combined()
        .iter()
        .fold((0.0, 0.0), |(r, g), p| (r + p.x as f64, g + p.y as f64));
    assert!(
        r > 3.0 * g && r > 0.0,
        "the snapshot is not the red image: red {r}, green {g}"
    );
    // It carries the header `render` writes (scene hash, settings, camera) and its stage.
    let meta = translucent::image::exr_io::read_exr_meta(&dir.path().join("preview.exr")).unwrap();
    use translucent::image::exr_header::MetaValue;
    assert!(
        matches!(meta.get("sceneHash"), Some(MetaValue::Text(h)) if h.len() == 32),
        "{meta:?}"
    );
    assert!(
        meta.get("viewSteps").is_some() && meta.world_to_ndc.is_some(),
        "{meta:?}"
    );
    assert!(
        matches!(meta.get("previewStage"), Some(MetaValue::Text(s)) if s.contains("spp")),
        "{meta:?}"
    );
    tap(&display, x11_dl::keysym::XK_q);
    let start = Instant::now();
    let status = loop {
        if let Some(s) = preview.0.try_wait().unwrap() {
            break s;
        }
        assert!(start.elapsed() < limit, "Q did not quit");
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "{status}");
    let log = log.lock().unwrap();
    assert!(log.contains("scene.toml changed: reloading"), "{log}");
    assert!(!log.contains("panicked"), "{log}");
}

/// Without a display: one line naming DISPLAY, an error exit, no panic, no window; the same
/// for a display no server answers.
#[test]
fn without_a_display_it_says_so_and_exits() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    let out = command(dir.path())
        .args(["preview", "scene.toml"])
        .env_remove("DISPLAY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && !err.contains("panicked"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("no X display: DISPLAY is not set"), "{err}");
    let out = command(dir.path())
        .args(["preview", "scene.toml"])
        .env("DISPLAY", ":431")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && !err.contains("panicked"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("no X display: cannot open a window on DISPLAY=:431"),
        "{err}"
    );
    // A bad snapshot path is refused first, display or not.
    let out = command(dir.path())
        .args(["preview", "scene.toml", "-o", "shot.png"])
        .env_remove("DISPLAY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("the snapshot is an EXR"), "{err}");
}

/// What a reload re-bakes: after the fill light moved, its light cache alone; the field
/// caches and the other lights' caches come from the cache folder.
#[test]
fn a_reload_after_a_light_move_bakes_that_light_alone() {
    let dir = tempfile::tempdir().unwrap();
    let small = DEFAULT_SCENE
        .replace("resolution = [256, 256]", "resolution = [16, 16]")
        .replace(
            "[render]\n",
            "[render]\ncache_resolution = 24\nlight_cache_resolution = 12\n",
        );
    assert!(small.contains("resolution = [16, 16]") && small.contains("light_cache_resolution = 12"));
    let opts = PrepareOptions {
        cache: CacheMode::Dir(dir.path().to_path_buf()),
        light_cache: CacheMode::Dir(dir.path().to_path_buf()),
        ..Default::default()
    };
    let load = |src: &str| {
        let scene = parse_scene("s.toml", src).unwrap_or_else(|e| panic!("{e}")).scene;
        prepare(scene, &opts).unwrap_or_else(|e| panic!("{e}"))
    };
    let first = load(&small);
    assert!(first.field_reports().iter().all(|r| r.baked.is_some()));
    assert_eq!(first.light_reports().iter().filter(|r| r.baked.is_some()).count(), 3);
    let fill = "position = [4.0, 0.5, 2.0]";
    assert!(
        small.contains(fill),
        "the fill light's line is not in the default scene"
    );
    let moved = load(&small.replace(fill, "position = [4.0, 1.5, 2.0]"));
    assert!(
        moved.field_reports().iter().all(|r| r.baked.is_none()),
        "a field cache re-baked"
    );
    let baked: Vec<usize> = moved
        .light_reports()
        .iter()
        .filter(|r| r.baked.is_some())
        .map(|r| r.light)
        .collect();
    assert_eq!(baked, [1], "only the moved light's cache is baked again");
    let summary = prepare_summary(&moved);
    assert!(
        summary.starts_with("baked light cache 1 over object 0") && summary.ends_with("; 4 cache(s) loaded"),
        "{summary}"
    );
    let again = load(&small);
    assert_eq!(prepare_summary(&again), "nothing baked; 5 cache(s) loaded");
}
