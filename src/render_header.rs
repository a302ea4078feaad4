//! What a render's EXR header says about it: the scene hash and the render settings
//! ([`crate::image::exr_header`] writes them).
//!
//! The scene hash (`translucent/sceneHash`, 128-bit XXH3, hex; `translucent/sceneHashVersion`
//! [`SCENE_HASH_VERSION`]) identifies everything that decides a pixel's value: the scene's
//! [`Fingerprint`] (its description with every default filled in and every command-line
//! override applied, such as `--spp` and `--size`, plus the content of every file it names:
//! meshes, VDB files, named caches, environment maps; and the translucent version), the
//! integrator (and its `--max-scatter`), and whether field caches and light caches are used
//! (`--cache off` and `--light-cache off` change pixels; the cache folder does not). It leaves
//! out what does not change a pixel or differs between the parts of one job: the crop or tile
//! window, the frame (`translucent merge` compares the header's `frame` and camera matrices
//! besides), the output paths, the thread count, the scene file's own path and the wall time.
//! Tiles with equal hashes and headers are tiles of one image; `translucent merge` refuses any
//! other.

use std::time::Duration;

use xxhash_rust::xxh3::Xxh3;

use crate::image::exr_header::{ExrMeta, MetaValue};
use crate::image::window::PixelWindow;
use crate::prepare::IntegratorKind;
use crate::sampling::{SamplerKind, ViewSampling};
use crate::scene::{Fingerprint, Scene, StepRule};

/// Version of the scene hash (the header's `translucent/sceneHashVersion`): 1 hashed the
/// built scene's `Debug` text, 2 the [`Fingerprint`].
pub const SCENE_HASH_VERSION: i32 = 2;

/// The settings of a render beside its scene: what the header records and the hash covers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSetup {
    /// The integrator.
    pub integrator: IntegratorKind,
    /// Field caches in use (not `--cache off`).
    pub field_caches: bool,
    /// Light caches in use (not `--light-cache off`).
    pub light_caches: bool,
    /// The frame (`render --frame K`), when one was given: in the header, not in the hash.
    pub frame: Option<i64>,
}

/// The scene hash of the scene of `fingerprint` rendered with `setup` (see the module doc),
/// 32 hex digits.
pub fn scene_hash(fingerprint: &Fingerprint, setup: &RenderSetup) -> String {
    let mut h = Xxh3::new();
    h.update(
        format!(
            "translucent scene hash v{SCENE_HASH_VERSION}\n{:?}\nfield caches {}\nlight caches {}\n{:032x}",
            setup.integrator,
            setup.field_caches,
            setup.light_caches,
            fingerprint.hash(),
        )
        .as_bytes(),
    );
    format!("{:032x}", h.digest128())
}

fn steps(rule: StepRule) -> String {
    match rule {
        StepRule::Count(n) => format!("{n}"),
        StepRule::Length(l) => format!("length {l}"),
        StepRule::Auto => "auto (from the optical depth)".into(),
    }
}

/// The header of the EXR of `window` of `scene` rendered with `setup`: windows, camera
/// matrices and the `translucent/` attributes (`version`, `sceneHash`, `sceneHashVersion`,
/// `spp`, `seed`, `integrator`, `maxScatter` and `referenceLights` (reference only), `viewSteps`, `shadowSteps` (a count, or
/// `length L`), `lightSamples` (shadow rays per view step toward a marched area light),
/// `sampler`, `viewSampling`, `objectIds` (with the `id` AOV: what each id
/// names, see [`object_ids`]), Cryptomatte's attributes (with the `cryptomatte` AOV, see
/// [`cryptomatte_metadata`]), `fieldCaches`, `lightCaches` (`on`/`off`), `exposure` (stops, for PNGs made
/// from the file), `frame` (with `--frame`) and `renderTime` (wall seconds of the render
/// stage; left out when `elapsed` is `None`, for files whose bytes must not depend on the
/// run). `hash` is [`scene_hash`]'s.
pub fn exr_meta(
    scene: &Scene,
    setup: &RenderSetup,
    hash: &str,
    window: PixelWindow,
    elapsed: Option<Duration>,
) -> ExrMeta {
    let c = &scene.camera;
    let s = &scene.settings;
    let mut m = ExrMeta::full(c.width, c.height);
    m.window = window;
    m.world_to_camera = Some(c.world_to_camera());
    m.world_to_ndc = Some(c.world_to_ndc());
    let on = |b: bool| MetaValue::Text(if b { "on" } else { "off" }.into());
    let a = &mut m.attributes;
    a.insert("version".into(), MetaValue::Text(env!("CARGO_PKG_VERSION").into()));
    a.insert("sceneHash".into(), MetaValue::Text(hash.into()));
    a.insert("sceneHashVersion".into(), MetaValue::Int(SCENE_HASH_VERSION));
    a.insert("spp".into(), MetaValue::Int(s.spp.min(i32::MAX as u32) as i32));
    a.insert("seed".into(), MetaValue::Text(s.seed.to_string()));
    let integrator = match setup.integrator {
        IntegratorKind::Fast => "fast",
        IntegratorKind::Reference { max_scatter } => {
            a.insert(
                "referenceLights".into(),
                MetaValue::Text(s.reference_lights.name().into()),
            );
            if max_scatter != u32::MAX {
                a.insert(
                    "maxScatter".into(),
                    MetaValue::Int(max_scatter.min(i32::MAX as u32) as i32),
                );
            }
            "reference"
        }
    };
    a.insert("integrator".into(), MetaValue::Text(integrator.into()));
    a.insert("viewSteps".into(), MetaValue::Text(steps(s.view)));
    a.insert("shadowSteps".into(), MetaValue::Text(steps(s.shadow)));
    a.insert(
        "lightSamples".into(),
        MetaValue::Int(s.light_samples.min(i32::MAX as u32) as i32),
    );
    let sampler = match s.sampler {
        SamplerKind::Sobol => "sobol",
        SamplerKind::Independent => "independent",
    };
    a.insert("sampler".into(), MetaValue::Text(sampler.into()));
    let view_sampling = match s.view_sampling {
        ViewSampling::Mis => "mis",
        ViewSampling::Transmittance => "transmittance",
    };
    a.insert("viewSampling".into(), MetaValue::Text(view_sampling.into()));
    a.insert("fieldCaches".into(), on(setup.field_caches));
    a.insert("lightCaches".into(), on(setup.light_caches));
    a.insert("exposure".into(), MetaValue::Double(s.exposure as f64));
    if let Some(f) = setup.frame {
        a.insert(
            "frame".into(),
            MetaValue::Int(f.clamp(i32::MIN as i64, i32::MAX as i64) as i32),
        );
    }
    if s.aovs.id {
        a.insert("objectIds".into(), MetaValue::Text(object_ids(scene)));
    }
    if s.aovs.cryptomatte {
        m.cryptomatte = cryptomatte_metadata(scene).into_iter().collect();
    }
    if let Some(e) = elapsed {
        a.insert("renderTime".into(), MetaValue::Double(e.as_secs_f64()));
    }
    m
}

/// Cryptomatte's header attributes (`cryptomatte/KEY/name`, `hash`, `conversion`,
/// `manifest`) for the object and material mattes of `scene`: every object's name
/// ([`Scene::object_name`]) and every material's, seen or not, so every tile of a render has
/// the same header.
pub fn cryptomatte_metadata(scene: &Scene) -> Vec<(String, String)> {
    use crate::image::cryptomatte::{metadata, MATERIAL_TYPE, OBJECT_TYPE};
    let objects: Vec<String> = (0..scene.objects().len()).map(|i| scene.object_name(i)).collect();
    let mut out = metadata(OBJECT_TYPE, &objects);
    out.extend(metadata(MATERIAL_TYPE, &scene.material_names));
    out
}

/// What each value of the `id` AOV names, one entry per object: `ID=objects[I] SHAPE MATERIAL`
/// separated by `; ` (`1=objects[0] sphere wax; 2=objects[1] plane floor`), 0 being the
/// background. The `translucent/objectIds` attribute of a render with the `id` AOV.
pub fn object_ids(scene: &Scene) -> String {
    use crate::geometry::shape::Shape;
    let entries: Vec<String> = scene
        .objects()
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let shape = match o.shape() {
                Shape::Sphere(_) => "sphere",
                Shape::Plane(_) => "plane",
                Shape::Mesh(_) => "mesh",
                Shape::Cuboid(_) => "volume",
            };
            let material = scene.material_names.get(o.material()).map_or("?", String::as_str);
            format!("{}={} {shape} {material}", i + 1, scene.object_name(i))
        })
        .collect();
    entries.join("; ")
}
