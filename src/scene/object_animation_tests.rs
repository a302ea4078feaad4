//! Tests of object and light animation and of object names: poses against the rigid motion
//! they stand for, keyframes at and between keys, and every bad animation or name refused
//! naming its key.

use glam::Vec3;

use super::*;
use crate::geometry::obj::Transform;
use crate::scene::{parse_scene, SceneSource};

/// A scene in `volumes/` (so `block.obj` resolves) with `extra` appended.
fn source(extra: &str) -> String {
    format!(
        "[camera]\nposition = [0, 1, 10]\nlook_at = [0, 0, 0]\nresolution = [8, 8]\n\
         [materials.white]\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n{extra}"
    )
}

fn desc(extra: &str) -> SceneDesc {
    parse_scene(&file(), &source(extra)).unwrap().desc
}

fn file() -> String {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("volumes/anim.toml")
        .display()
        .to_string()
}

fn refused(extra: &str) -> String {
    match parse_scene(&file(), &source(extra)) {
        Ok(_) => panic!("accepted: {extra}"),
        Err(e) => e.to_string(),
    }
}

fn mesh_transform(o: &ObjectDesc) -> Transform {
    let ObjectDesc::Mesh {
        translate,
        rotate,
        scale,
        ..
    } = o
    else {
        panic!("not a mesh")
    };
    Transform {
        translate: Vec3::from(*translate),
        rotate_deg: Vec3::from(*rotate),
        scale: Vec3::from(scale.per_axis()),
    }
}

const MESH: &str = "[[objects]]\ntype = \"mesh\"\npath = \"block.obj\"\nmaterial = \"white\"\n\
                    translate = [1, 0.5, -2]\nrotate = [10, 20, 30]\nscale = [1, 2, 0.5]\n";

/// Frame first + k of a mesh turntable places every model point where turning the written
/// placement by k steps about the axis through `centre` puts it; whole turns are the written
/// object bit for bit.
#[test]
fn a_mesh_turntable_is_the_written_mesh_turned_by_k_steps() {
    let d = desc(&format!(
        "{MESH}[objects.animation]\ntype = \"turntable\"\nframes = 8\naxis = [0, 1, 0.5]\ncentre = [0, 0, -1]\n"
    ));
    let base = mesh_transform(&d.objects[0]).world_from_object();
    let axis = Vec3::new(0.0, 1.0, 0.5).normalize();
    let centre = Vec3::new(0.0, 0.0, -1.0);
    for k in [1i64, 2, 3, 5, 7, -1, 13] {
        let posed = posed(&d, 1 + k);
        let m = mesh_transform(&posed.objects[0]).world_from_object();
        let q = Quat::from_axis_angle(axis, k.rem_euclid(8) as f32 * std::f32::consts::TAU / 8.0);
        for p in [
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(0.3, -0.5, 0.5),
            Vec3::new(-0.5, 0.5, 0.5),
        ] {
            let want = centre + q * (base.transform_point3(p) - centre);
            let got = m.transform_point3(p);
            assert!((got - want).length() < 1e-4, "frame {}: {got} != {want}", 1 + k);
        }
    }
    for k in [1, 9, -7] {
        let p = posed(&d, k);
        assert_eq!(
            mesh_transform(&p.objects[0]),
            mesh_transform(&d.objects[0]),
            "frame {k}"
        );
    }
    // The default centre is the mesh's own origin: it turns in place.
    let d = desc(&format!(
        "{MESH}[objects.animation]\ntype = \"turntable\"\nframes = 4\n"
    ));
    let t = mesh_transform(&posed(&d, 2).objects[0]);
    assert!((t.translate - Vec3::new(1.0, 0.5, -2.0)).length() < 1e-6, "{t:?}");
}

/// Keys are the object at their frames, linear between, held outside; a key that leaves a
/// value out takes the object's.
#[test]
fn object_keyframes_interpolate_linearly_and_hold_outside() {
    let d = desc(&format!(
        "{MESH}[objects.animation]\ntype = \"keyframes\"\n\
         [[objects.animation.keys]]\nframe = 0\nrotate = [0, 0, 0]\n\
         [[objects.animation.keys]]\nframe = 10\ntranslate = [3, 0.5, 0]\nrotate = [0, 360, 0]\nscale = 2\n"
    ));
    let at = |k| mesh_transform(&posed(&d, k).objects[0]);
    assert_eq!(at(0).translate, Vec3::new(1.0, 0.5, -2.0));
    assert_eq!(at(0).rotate_deg, Vec3::ZERO);
    assert_eq!(at(0).scale, Vec3::new(1.0, 2.0, 0.5));
    assert_eq!(at(10).translate, Vec3::new(3.0, 0.5, 0.0));
    assert_eq!(at(10).scale, Vec3::splat(2.0));
    let mid = at(5);
    assert!((mid.translate - Vec3::new(2.0, 0.5, -1.0)).length() < 1e-6, "{mid:?}");
    assert!((mid.rotate_deg - Vec3::new(0.0, 180.0, 0.0)).length() < 1e-4, "{mid:?}");
    assert!((mid.scale - Vec3::new(1.5, 2.0, 1.25)).length() < 1e-6, "{mid:?}");
    assert_eq!(at(-4), at(0));
    assert_eq!(at(99), at(10));
    // A sphere's keys move its centre.
    let d = desc(
        "[[objects]]\ntype = \"sphere\"\ncentre = [0, 0, 0]\nmaterial = \"white\"\n\
         [objects.animation]\ntype = \"keyframes\"\n\
         [[objects.animation.keys]]\nframe = 1\n\
         [[objects.animation.keys]]\nframe = 3\ncentre = [2, 0, 0]\n",
    );
    let ObjectDesc::Sphere { centre, .. } = posed(&d, 2).objects[0] else {
        panic!()
    };
    assert_eq!(centre, [1.0, 0.0, 0.0]);
}

/// A light turntable turns its position (about the world origin by default), a rectangle's
/// edges with it, a directional light's direction, and the environment's map.
#[test]
fn light_turntables_turn_the_light() {
    let d = desc(
        "[[lights]]\ntype = \"point\"\nposition = [4, 2, 0]\nintensity = [1, 1, 1]\n\
         [lights.animation]\ntype = \"turntable\"\nframes = 4\n\
         [[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\nirradiance = [1, 1, 1]\n\
         [lights.animation]\ntype = \"turntable\"\nframes = 4\nfirst_frame = 0\n\
         [[lights]]\ntype = \"rectangle\"\nposition = [0, 3, 3]\nedge_u = [1, 0, 0]\nedge_v = [0, 1, 0]\nradiance = [1, 1, 1]\n\
         [lights.animation]\ntype = \"turntable\"\nframes = 4\n\
         [[lights]]\ntype = \"environment\"\nradiance = [0.1, 0.1, 0.1]\nrotation = 30\n\
         [lights.animation]\ntype = \"turntable\"\nframes = 12\n",
    );
    let p = posed(&d, 2);
    // A quarter turn about +Y, counter-clockwise from above: +X goes to -Z, +Z to +X.
    let LightDesc::Point { position, .. } = p.lights[0] else {
        panic!()
    };
    assert!(
        (Vec3::from(position) - Vec3::new(0.0, 2.0, -4.0)).length() < 1e-5,
        "{position:?}"
    );
    // first_frame = 0: frame 2 is half a turn.
    let LightDesc::Directional { direction, .. } = p.lights[1] else {
        panic!()
    };
    assert!((Vec3::from(direction) - Vec3::Z).length() < 1e-5, "{direction:?}");
    let LightDesc::Rect {
        position,
        edge_u,
        edge_v,
        ..
    } = p.lights[2]
    else {
        panic!()
    };
    assert!((Vec3::from(position) - Vec3::new(3.0, 3.0, 0.0)).length() < 1e-5);
    assert!((Vec3::from(edge_u) - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-5);
    assert!((Vec3::from(edge_v) - Vec3::Y).length() < 1e-5);
    let LightDesc::Environment { rotation, .. } = p.lights[3] else {
        panic!()
    };
    assert!(
        matches!(rotation, RotationDesc::AboutUp(y) if (y - 60.0).abs() < 1e-4),
        "{rotation:?}"
    );
    // Keyframed: a point light's position.
    let d = desc(
        "[[lights]]\ntype = \"point\"\nposition = [4, 2, 0]\nintensity = [1, 1, 1]\n\
         [lights.animation]\ntype = \"keyframes\"\n\
         [[lights.animation.keys]]\nframe = 1\n\
         [[lights.animation.keys]]\nframe = 5\nposition = [0, 2, 0]\n",
    );
    let LightDesc::Point { position, .. } = posed(&d, 2).lights[0] else {
        panic!()
    };
    assert_eq!(position, [3.0, 2.0, 0.0]);
}

/// The built scene of frame K has its objects and lights where the animation places them,
/// its fingerprint is every frame's, and a pose that breaks a rule says the frame.
#[test]
fn the_scene_of_a_frame_is_posed_and_keeps_one_fingerprint() {
    let src = source(&format!(
        "{MESH}[objects.animation]\ntype = \"keyframes\"\n\
         [[objects.animation.keys]]\nframe = 1\n\
         [[objects.animation.keys]]\nframe = 3\ntranslate = [0, 1, 10]\n"
    ));
    let build = |k| SceneSource::parse(&file(), &src).unwrap().build(k);
    let (a, b) = (build(Some(1)).unwrap(), build(Some(2)).unwrap());
    assert_eq!(a.fingerprint.hash(), b.fingerprint.hash());
    let origin = |l: &crate::scene::LoadedScene| l.scene.objects()[0].shape().object_origin();
    assert_eq!(origin(&a), Vec3::new(1.0, 0.5, -2.0));
    assert!((origin(&b) - Vec3::new(0.5, 0.75, 4.0)).length() < 1e-5);
    assert_eq!(origin(&build(None).unwrap()), origin(&a));
    // Frame 3 puts the block around the camera, refused naming the frame (the block is opaque,
    // so it is the light placement rule that needs a translucent one; use one).
    let src = src.replace(
        "type = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]",
        "type = \"translucent\"\npreset = \"marble\"\npreset_scale = 10",
    );
    let e = SceneSource::parse(&file(), &src)
        .unwrap()
        .build(Some(3))
        .unwrap_err()
        .to_string();
    assert!(e.contains("frame 3") && e.contains("camera is inside"), "{e}");
}

#[test]
fn bad_animations_name_their_key() {
    let sphere = "[[objects]]\ntype = \"sphere\"\nmaterial = \"white\"\n";
    for (extra, key) in [
        (
            format!("{sphere}[objects.animation]\ntype = \"turntable\"\nframes = 4\n"),
            "objects[0].animation.type",
        ),
        (
            format!("{sphere}[objects.animation]\ntype = \"keyframes\"\n[[objects.animation.keys]]\nframe = 1\nrotate = [0, 1, 0]\n"),
            "objects[0].animation.keys[0].rotate",
        ),
        (
            format!("{MESH}[objects.animation]\ntype = \"keyframes\"\n[[objects.animation.keys]]\nframe = 2\n[[objects.animation.keys]]\nframe = 2\n"),
            "objects[0].animation.keys[1].frame",
        ),
        (
            format!("{MESH}[objects.animation]\ntype = \"keyframes\"\nkeys = []\n"),
            "objects[0].animation.keys",
        ),
        (format!("{MESH}[objects.animation]\ntype = \"turntable\"\nframes = 0\n"), "objects[0].animation.frames"),
        (
            format!("{MESH}[objects.animation]\ntype = \"turntable\"\nframes = 4\naxis = [0, 0, 0]\n"),
            "objects[0].animation.axis",
        ),
        (
            "[[lights]]\ntype = \"point\"\nposition = [4, 2, 0]\nintensity = [1, 1, 1]\n[lights.animation]\ntype = \"keyframes\"\n\
             [[lights.animation.keys]]\nframe = 1\ndirection = [0, -1, 0]\n"
                .to_string(),
            "lights[0].animation.keys[0].direction",
        ),
        (
            "[[lights]]\ntype = \"point\"\nposition = [4, 2, 0]\nintensity = [1, 1, 1]\ncache = \"l.tcache\"\n\
             [lights.animation]\ntype = \"turntable\"\nframes = 4\n"
                .to_string(),
            "lights[0].cache",
        ),
    ] {
        let e = refused(&extra);
        assert!(e.contains(key) && e.contains("anim.toml"), "{extra}: {e}");
    }
}

/// Names: the given one or `objects[i]`, in Cryptomatte's manifest; unique, of the allowed
/// characters, each refusal naming the key.
#[test]
fn object_names_default_to_their_key_path_and_must_be_unique() {
    let two = "[[objects]]\ntype = \"sphere\"\nmaterial = \"white\"\nname = \"ball\"\n\
               [[objects]]\ntype = \"plane\"\npoint = [0, -1, 0]\nnormal = [0, 1, 0]\nmaterial = \"white\"\n";
    let l = parse_scene(&file(), &source(two)).unwrap();
    assert_eq!(l.scene.object_name(0), "ball");
    assert_eq!(l.scene.object_name(1), "objects[1]");
    assert_eq!(l.scene.object_label(0), "\"ball\" (objects[0])");
    let crypto = crate::render_header::cryptomatte_metadata(&l.scene);
    let manifest = crypto
        .iter()
        .find(|(k, v)| k.ends_with("/manifest") && v.contains("ball"))
        .unwrap();
    assert!(manifest.1.contains("\"objects[1]\""), "{manifest:?}");
    // `info` writes every object's name, given or default.
    let info = crate::info::scene_info(&l).unwrap();
    assert!(
        info.contains("name = \"ball\"") && info.contains("name = \"objects[1]\""),
        "{info}"
    );
    let e = refused(&format!(
        "{two}[[objects]]\ntype = \"sphere\"\nmaterial = \"white\"\nname = \"ball\"\n"
    ));
    assert!(e.contains("objects[2].name") && e.contains("unique"), "{e}");
    for bad in ["", "two words", "a;b", "objects[0]"] {
        let e = refused(&format!(
            "[[objects]]\ntype = \"sphere\"\nmaterial = \"white\"\nname = {bad:?}\n"
        ));
        assert!(e.contains("objects[0].name"), "{bad:?}: {e}");
    }
}
