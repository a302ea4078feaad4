//! The AOVs of one pixel: alpha, depth, position, normal, albedo and object id from each camera
//! sample's first hit, and the light groups ([`super::light_groups`]), box-filtered like the
//! beauty over the pixel's samples. World space, scene units; radiance linear RGB.
//!
//! What each value means (the EXR channels, see `docs/layers.md`):
//! - `A`: coverage, the fraction of the pixel's camera samples whose ray hits an object. A ray
//!   that passes through a translucent object, even a non-absorbing one, counts as covered:
//!   coverage, not transmittance, is what Nuke expects of alpha (the light behind the object
//!   is in the beauty and in the `background` group, not in `A`).
//! - `Z`: camera-space depth along the view axis (`dot(hit - eye, forward)`, not the ray
//!   length), the planar depth of OpenEXR's and Nuke's `Z`; `P.X/Y/Z`: world position;
//!   `N.X/Y/Z`: world-space shading normal facing the camera; `albedo.R/G/B`: an opaque
//!   surface's albedo, or for a translucent object its visible diffuse colour at the hit
//!   ([`crate::medium::visible_albedo`]; the medium's colour tints it), what a denoiser such
//!   as OIDN takes. These are averaged over the samples that hit (box filter, not
//!   premultiplied by `A`): across an edge a pixel holds the mean of what it covers, and `N`
//!   is the mean of unit normals (shorter than 1 where they differ). A pixel no sample
//!   covers has `Z = +inf` (nothing in front of infinity) and zero `P`, `N`, `albedo`.
//! - `id.object`: the object (its index in the scene's `[[objects]]` plus 1; 0 is the
//!   background) that most of the pixel's samples hit first (ties: the lowest id): a value,
//!   not an average, so a matte can select it exactly, but aliased at edges.
//! - `CryptoObject.R/G/B` (the preview), `CryptoObject00.R/G/B/A`, ... and the same for
//!   `CryptoMaterial`: Cryptomatte
//!   ([`crate::image::cryptomatte`]) of the names [`Scene::object_name`] and the material
//!   names: each object's coverage is the fraction of the pixel's samples (the box filter's
//!   weights, those of the beauty) whose first hit is it, so a pixel's coverages sum to `A`
//!   and an edge pixel carries every object it covers.
//!
//! Geometry comes from one extra intersection of the camera ray (no random numbers, so the
//! beauty is unchanged); samples whose radiance is not finite are dropped from the light
//! groups as the renderer drops them from the beauty.

use glam::Vec3;

use super::light_groups::LightGroups;
use crate::geometry::Ray;
use crate::image::cryptomatte;
use crate::medium::visible_albedo::visible_albedo;
use crate::medium::Material;
use crate::scene::aov::AovSet;
use crate::scene::Scene;
use crate::spectrum::Rgb;

/// The running sums of one pixel's AOVs over its samples.
#[derive(Clone, Debug, Default)]
pub struct AovPixel {
    set: AovSet,
    samples: u32,
    hits: u32,
    depth: f32,
    position: Vec3,
    normal: Vec3,
    albedo: Rgb,
    /// `(id, samples)` of the ids hit so far (0: the background).
    ids: Vec<(u32, u32)>,
    /// The sample being traced (`None` without light groups).
    sample: Option<LightGroups>,
    groups: LightGroups,
}

/// One pixel's finished AOVs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AovValues {
    /// Coverage in [0, 1].
    pub alpha: f32,
    /// Camera-space depth (`+inf` where nothing is covered).
    pub depth: f32,
    /// World position.
    pub position: Vec3,
    /// World-space shading normal, facing the camera.
    pub normal: Vec3,
    /// Denoiser albedo.
    pub albedo: Rgb,
    /// Object index + 1 of the most-hit object; 0: background.
    pub id: f32,
    /// `(object index, coverage)` of each object the pixel's samples hit first, coverage
    /// being its fraction of the samples (empty without Cryptomatte).
    pub coverage: Box<[(u32, f32)]>,
    /// Radiance per light and unlit, averaged like the beauty (`None` without light groups).
    pub groups: Option<LightGroups>,
}

impl AovPixel {
    /// Empty sums for the AOVs `set` of `scene`.
    pub fn new(scene: &Scene, set: AovSet) -> Self {
        let n = scene.lights.len();
        AovPixel {
            set,
            sample: set.lights.then(|| LightGroups::new(n)),
            groups: LightGroups::new(if set.lights { n } else { 0 }),
            ..Default::default()
        }
    }

    /// Adds the first hit of camera ray `ray` (one per camera sample).
    pub fn add_first_hit(&mut self, scene: &Scene, ray: &Ray) {
        self.samples += 1;
        let Some(hit) = scene.intersect(ray, 0.0, f32::INFINITY) else {
            self.count_id(0);
            return;
        };
        self.hits += 1;
        let p = ray.at(hit.surface.t);
        self.count_id(hit.object as u32 + 1);
        let set = self.set;
        if set.depth {
            self.depth += (p - scene.camera.origin()).dot(scene.camera.forward());
        }
        if set.position {
            self.position += p;
        }
        if set.normal {
            let ns = hit.surface.ns;
            self.normal += if ns.dot(ray.d) > 0.0 { -ns } else { ns };
        }
        if set.albedo {
            self.albedo += albedo_at(scene, hit.object, p);
        }
    }

    fn count_id(&mut self, id: u32) {
        if !(self.set.id || self.set.cryptomatte) {
            return;
        }
        match self.ids.iter_mut().find(|(i, _)| *i == id) {
            Some((_, n)) => *n += 1,
            None => self.ids.push((id, 1)),
        }
    }

    /// The light groups the next camera sample adds to (cleared), for its
    /// [`super::Context::groups`]; `None` without light groups.
    pub fn sample_groups(&mut self) -> Option<&mut LightGroups> {
        let g = self.sample.as_mut()?;
        g.clear();
        Some(g)
    }

    /// Keeps the sample just traced (its radiance was finite).
    pub fn keep_sample(&mut self) {
        if let Some(g) = &self.sample {
            self.groups.accumulate(g);
        }
    }

    /// The pixel's values: sums over its samples, box-filtered (see the module doc).
    pub fn finish(mut self) -> AovValues {
        let spp = self.samples.max(1) as f32;
        let hits = self.hits.max(1) as f32;
        let id = self
            .ids
            .iter()
            .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
            .map_or(0, |&(id, _)| id);
        let groups = self.sample.is_some().then(|| {
            self.groups.scale(1.0 / spp);
            std::mem::take(&mut self.groups)
        });
        let coverage = if self.set.cryptomatte {
            self.ids
                .iter()
                .filter(|(id, _)| *id > 0)
                .map(|&(id, n)| (id - 1, n as f32 / spp))
                .collect()
        } else {
            Box::default()
        };
        AovValues {
            alpha: self.hits as f32 / spp,
            depth: if self.hits == 0 {
                f32::INFINITY
            } else {
                self.depth / hits
            },
            position: self.position / hits,
            normal: self.normal / hits,
            albedo: self.albedo / hits,
            id: id as f32,
            coverage,
            groups,
        }
    }
}

/// The denoiser albedo at `p` on object `object`: an opaque surface's albedo, or the visible
/// diffuse colour of a translucent object's medium with its colour at `p`
/// ([`visible_albedo`]: the dipole's total diffuse reflectance, the table's, or for single
/// scattering only its first-order half-space reflectance).
pub fn albedo_at(scene: &Scene, object: usize, p: Vec3) -> Rgb {
    let obj = &scene.objects()[object];
    match obj.medium() {
        Some(m) => {
            let c = m.colour().eval(obj.shape().field_frame().point(p));
            let sigma_s = m.sigma_s() * c;
            let sigma_a = (m.sigma_t() - sigma_s).max(Rgb::ZERO);
            visible_albedo(sigma_a, sigma_s, m.g(), m.eta(), m.multiple())
        }
        None => match scene.material_of(object) {
            Material::Diffuse { albedo } => *albedo,
            _ => Rgb::ZERO,
        },
    }
}

/// The EXR name of the `id` AOV's channel: layer `id`, channel `object`. A bare `id` would
/// land in Nuke's catch-all layer `other` (translucent 0.1 wrote it so; see docs/layers.md).
pub const ID_CHANNEL: &str = "id.object";

/// The EXR channels of the AOVs `set` of `scene` for per-pixel `values`: single channels
/// (`A`, `Z`, `P.X`..., `N.X`..., [`ID_CHANNEL`], Cryptomatte's) and RGB layers (`albedo`,
/// `light_<name>` per light in the scene's order, `background`).
#[allow(clippy::type_complexity)]
pub fn aov_channels(
    scene: &Scene,
    set: AovSet,
    values: &[AovValues],
) -> (Vec<(String, Vec<f32>)>, Vec<(String, Vec<Rgb>)>) {
    let light_names: Vec<String> = (0..scene.lights.len()).map(|i| scene.light_name(i)).collect();
    let mut channels = vec![("A".to_string(), values.iter().map(|v| v.alpha).collect())];
    let mut layers = Vec::new();
    if set.depth {
        channels.push(("Z".into(), values.iter().map(|v| v.depth).collect()));
    }
    for (on, name, get) in [
        (
            set.position,
            "P",
            (|v: &AovValues| v.position) as fn(&AovValues) -> Vec3,
        ),
        (set.normal, "N", |v: &AovValues| v.normal),
    ] {
        if on {
            for (c, axis) in ["X", "Y", "Z"].iter().enumerate() {
                channels.push((format!("{name}.{axis}"), values.iter().map(|v| get(v)[c]).collect()));
            }
        }
    }
    if set.id {
        channels.push((ID_CHANNEL.into(), values.iter().map(|v| v.id).collect()));
    }
    if set.cryptomatte {
        channels.extend(cryptomatte_channels(scene, values));
    }
    if set.albedo {
        layers.push(("albedo".into(), values.iter().map(|v| v.albedo).collect()));
    }
    if set.lights {
        fn group(v: &AovValues) -> &LightGroups {
            v.groups.as_ref().expect("light groups were traced")
        }
        for (i, name) in light_names.iter().enumerate() {
            layers.push((
                format!("light_{name}"),
                values.iter().map(|v| group(v).lights[i]).collect(),
            ));
        }
        layers.push(("background".into(), values.iter().map(|v| group(v).unlit).collect()));
    }
    (channels, layers)
}

/// Cryptomatte's channels for objects and materials (see the module doc): each object's
/// coverage goes to its name's id and to its material's (objects sharing a material add up).
fn cryptomatte_channels(scene: &Scene, values: &[AovValues]) -> Vec<(String, Vec<f32>)> {
    let objects = scene.objects();
    let hash = |name: &str| cryptomatte::murmur3_x86_32(name.as_bytes(), 0);
    let object_hashes: Vec<u32> = (0..objects.len()).map(|i| hash(&scene.object_name(i))).collect();
    let material_hashes: Vec<u32> = objects
        .iter()
        .map(|o| hash(&scene.material_names[o.material()]))
        .collect();
    let mut out = Vec::new();
    for (type_name, hashes) in [
        (cryptomatte::OBJECT_TYPE, &object_hashes),
        (cryptomatte::MATERIAL_TYPE, &material_hashes),
    ] {
        let ids: Vec<f32> = hashes.iter().map(|&h| cryptomatte::id_of_hash(h)).collect();
        let colours: Vec<[f32; 3]> = hashes.iter().map(|&h| cryptomatte::preview_rgb(h)).collect();
        // The preview sums every name a pixel holds (not only the ranked ones), as a filter would.
        let preview: Vec<[f32; 3]> = values
            .iter()
            .map(|v| {
                v.coverage.iter().fold([0.0; 3], |acc, &(o, c)| {
                    let p = colours[o as usize];
                    [acc[0] + c * p[0], acc[1] + c * p[1], acc[2] + c * p[2]]
                })
            })
            .collect();
        out.extend(cryptomatte::preview_channels(type_name, &preview));
        let ranked: Vec<_> = values
            .iter()
            .map(|v| cryptomatte::ranked(v.coverage.iter().map(|&(o, c)| (ids[o as usize], c))))
            .collect();
        out.extend(cryptomatte::channels(type_name, &ranked));
    }
    out
}
