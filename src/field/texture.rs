//! Image textures as fields of a medium (issue 27): a point inside an object takes the
//! texture at the texture coordinates of its nearest surface point, optionally fading with
//! its depth below the surface. Object space (the shape's field space: a mesh's model-file
//! coordinates, a sphere's centre at the origin), scene units.
//!
//! For a point `p` with nearest surface point `q` at depth `d = |p - q|` (a sphere's:
//! `radius - |p|`), the texture value `t(q)` (see [`crate::texture::mapping`]) gives
//!
//! `f(p) = interior + (t(q) - interior) w(d)`, `w(d) = exp(-d / fade_depth)`,
//!
//! or `w = 1` everywhere when `fade_depth` is 0 (the texture carried straight through the
//! object, constant along each surface normal). A colour is `t` itself; a density is `scale`
//! times `t`'s red channel (a grey image's value). The nearest point comes from
//! [`crate::geometry::closest_point::Surface`] (a distance BVH over the triangles).
//!
//! Filtering: a lookup stands for a region of `footprint` scene units on the surface
//! ([`TextureLookup::with_footprint`]; the prepare stage sets it to the cache's voxel size
//! before baking, 0 means bilinear), turned into UV units by the nearest triangle's UV scale
//! (`sqrt(uv area / area)`), `tiling` for triplanar, or `1 / (pi radius)` for lat-long, and
//! read by [`crate::texture::Pyramid::lookup`].
//!
//! Where the nearest surface point jumps (the medial axis of a mesh: on a faceted mesh also
//! the planes bisecting neighbouring facets, by about depth times their angle; a sphere's
//! centre) or
//! the mapping is singular (a lat-long map's pole axis, where every `u` meets), the field is
//! discontinuous and a cache interpolates across the jump within a voxel of it; elsewhere a
//! cache agrees with direct evaluation within the colour cache's bound
//! (`scene::texture_tests`).
//!
//! **A painted reflectance** (`diffuse_reflectance = { type = "texture", ... }`): a colour
//! texture whose faded value `f(p)` is a diffuse reflectance, turned per channel into the
//! single-scattering albedo that reflects it by a [`ReflectanceInversion`] (built by the scene
//! from the material's model, `g` and `eta`: the physics is in
//! [`crate::medium::visible_albedo::albedo_for_reflectance`], a layer above), so the field's
//! value, and what the colour cache bakes, is that albedo. These fields are procedural (counted as
//! noise evaluations) and are baked into the colour and density caches like fbm, so a
//! render's lookups stay trilinear; their cache keys hold the image's content hash.

use std::sync::Arc;

use glam::{Vec2, Vec3};

use super::grid::CacheKey;
use super::{EvalKind, ScalarField, VectorField};
use crate::geometry::closest_point::Surface;
use crate::spectrum::Rgb;
use crate::texture::mapping::{latlong_uv, triplanar};
use crate::texture::{Mapping, Texture, Wrap};

/// The surface a texture field reads its coordinates on.
#[derive(Clone, Debug)]
pub enum Support {
    /// A mesh's triangles in field space, with their UVs when they have them.
    Mesh(Arc<Surface>),
    /// A sphere of this radius centred at the field space's origin.
    Sphere {
        /// Radius, scene units.
        radius: f32,
    },
}

/// The texture, how it is read, and the surface it is read on.
#[derive(Clone, Debug)]
pub struct TextureLookup {
    texture: Arc<Texture>,
    wrap: Wrap,
    mapping: Mapping,
    tiling: f32,
    fade_depth: f32,
    footprint: f32,
    support: Option<Support>,
}

/// Where a point reads the texture: the texture's value there and the depth of the point.
struct Reading {
    value: Vec3,
    depth: f32,
}

impl TextureLookup {
    /// A lookup of `texture` not yet placed on a surface ([`TextureLookup::on`]); `tiling`
    /// is the triplanar scale (UV units per scene unit), `fade_depth` as in the module doc.
    pub fn new(texture: Arc<Texture>, wrap: Wrap, mapping: Mapping, tiling: f32, fade_depth: f32) -> Self {
        TextureLookup {
            texture,
            wrap,
            mapping,
            tiling,
            fade_depth,
            footprint: 0.0,
            support: None,
        }
    }

    /// The same lookup on `support`.
    pub fn on(&self, support: Support) -> Self {
        TextureLookup {
            support: Some(support),
            ..self.clone()
        }
    }

    /// The same lookup with a filter footprint of `footprint` scene units (>= 0).
    pub fn with_footprint(&self, footprint: f32) -> Self {
        TextureLookup {
            footprint,
            ..self.clone()
        }
    }

    /// The mapping.
    pub fn mapping(&self) -> Mapping {
        self.mapping
    }

    /// True once placed on a surface.
    pub fn is_placed(&self) -> bool {
        self.support.is_some()
    }

    /// The texture.
    pub fn texture(&self) -> &Texture {
        &self.texture
    }

    /// The fade weight `w(d)`.
    #[inline]
    fn weight(&self, depth: f32) -> f32 {
        if self.fade_depth > 0.0 {
            (-depth / self.fade_depth).exp()
        } else {
            1.0
        }
    }

    /// The texture at the nearest surface point of `p`, and `p`'s depth; `None` before the
    /// lookup is placed (the scene builder places every one).
    #[inline]
    fn read(&self, p: Vec3) -> Option<Reading> {
        let wrap = [self.wrap; 2];
        // A lat-long map's poles are its top and bottom edges, not a seam: v is clamped.
        let latlong = [self.wrap, Wrap::Clamp];
        match self.support.as_ref()? {
            Support::Sphere { radius } => {
                let r = p.length();
                let d = if r > 0.0 { p / r } else { Vec3::Y };
                let value = match self.mapping {
                    Mapping::Uv | Mapping::Latlong => {
                        let f = self.footprint / (std::f32::consts::PI * radius);
                        self.texture.lookup(latlong_uv(d), f, latlong)
                    }
                    Mapping::Triplanar => self.planar(d * *radius, d),
                };
                Some(Reading {
                    value,
                    depth: (radius - r).max(0.0),
                })
            }
            Support::Mesh(s) => {
                let n = s.closest(p);
                let value = match self.mapping {
                    Mapping::Uv => {
                        let uv = s.uv(n.triangle, n.bary).unwrap_or(Vec2::ZERO);
                        let f = self.footprint * s.uv_per_area(n.triangle).sqrt();
                        self.texture.lookup(uv, f, wrap)
                    }
                    Mapping::Triplanar => self.planar(n.point, s.normal(n.triangle)),
                    Mapping::Latlong => {
                        let d = n.point.normalize_or(Vec3::Y);
                        let r = n.point.length().max(f32::MIN_POSITIVE);
                        let f = self.footprint / (std::f32::consts::PI * r);
                        self.texture.lookup(latlong_uv(d), f, latlong)
                    }
                };
                Some(Reading {
                    value,
                    depth: n.distance,
                })
            }
        }
    }

    /// The triplanar value at surface point `q` with normal `n`.
    #[inline]
    fn planar(&self, q: Vec3, n: Vec3) -> Vec3 {
        let f = self.footprint * self.tiling;
        triplanar(q, n, self.tiling)
            .iter()
            .filter(|(_, w)| *w > 0.0)
            .map(|&(uv, w)| self.texture.lookup(uv, f, [self.wrap; 2]) * w)
            .sum()
    }

    /// Adds what the lookup's values depend on to a cache key under `prefix` (the surface's
    /// shape is in the key already: the common key's shape parameters; its UVs are not, so
    /// their hash is added here).
    pub fn add_to_key(&self, k: &mut CacheKey, prefix: &str) {
        k.set(&format!("{prefix}.type"), "texture")
            .set(
                &format!("{prefix}.texture"),
                format!("{:016x}", self.texture.content_hash()),
            )
            .set(&format!("{prefix}.encoding"), self.texture.encoding().name())
            .set(&format!("{prefix}.wrap"), self.wrap.name())
            .set(&format!("{prefix}.mapping"), self.mapping.name());
        k.set(&format!("{prefix}.tiling"), self.tiling)
            .set(&format!("{prefix}.fade_depth"), self.fade_depth)
            .set(&format!("{prefix}.footprint"), self.footprint);
        if let Some(Support::Mesh(s)) = &self.support {
            k.set(&format!("{prefix}.uvs"), format!("{:016x}", s.uv_hash()));
        }
    }
}

/// The albedo of each reflectance in [0, 1]: [`Self::SAMPLES`] values at evenly spaced
/// reflectances, read by linear interpolation (the inversions are smooth: the dipole's
/// reduced albedo goes as `1 - k (1 - R)^2` near `R = 1` and linearly near 0, so the
/// interpolation error is below 1e-7 there and everywhere far below the caches' bounds).
#[derive(Clone, Debug, PartialEq)]
pub struct ReflectanceInversion {
    albedo: Vec<f32>,
    hash: u64,
}

impl ReflectanceInversion {
    /// Samples of the table.
    pub const SAMPLES: usize = 1025;

    /// The table of `albedo_of(R)` at `R = k / (SAMPLES - 1)`; each value in [0, 1].
    pub fn new(albedo_of: impl Fn(f64) -> f32) -> Self {
        let n = Self::SAMPLES - 1;
        let albedo: Vec<f32> = (0..=n)
            .map(|k| albedo_of(k as f64 / n as f64).clamp(0.0, 1.0))
            .collect();
        let bytes: Vec<u8> = albedo.iter().flat_map(|a| a.to_le_bytes()).collect();
        ReflectanceInversion {
            hash: xxhash_rust::xxh3::xxh3_64(&bytes),
            albedo,
        }
    }

    /// The albedo that reflects `r` (clamped to [0, 1]).
    #[inline]
    pub fn albedo(&self, r: f32) -> f32 {
        let x = r.clamp(0.0, 1.0) * (Self::SAMPLES - 1) as f32;
        let i = (x as usize).min(Self::SAMPLES - 2);
        let t = x - i as f32;
        self.albedo[i] + (self.albedo[i + 1] - self.albedo[i]) * t
    }

    /// The hash of the table's values (what a cache key holds).
    pub fn content_hash(&self) -> u64 {
        self.hash
    }
}

/// A colour field from a texture.
#[derive(Clone, Debug)]
pub struct TextureColour {
    /// The lookup.
    pub lookup: TextureLookup,
    /// Multiplies the texture's colour, [0, 1].
    pub scale: f32,
    /// The colour deep inside, where the fade has gone (unused when `fade_depth` is 0).
    pub interior: Rgb,
    /// For a painted reflectance: the inversion of the faded value to the albedo (`None`: the
    /// value is the albedo tint itself).
    pub inversion: Option<Arc<ReflectanceInversion>>,
}

impl TextureColour {
    /// Adds everything this field's values depend on to a cache key (`colour.*`).
    pub fn add_to_key(&self, k: &mut CacheKey) {
        self.lookup.add_to_key(k, "colour");
        k.set("colour.scale", self.scale)
            .set("colour.interior", self.interior.to_array());
        if let Some(inv) = &self.inversion {
            k.set("colour.means", "diffuse_reflectance")
                .set("colour.inversion", format!("{:016x}", inv.content_hash()));
        }
    }

    /// The scene key the texture was given at: `diffuse_reflectance` or `colour`.
    pub fn key(&self) -> &'static str {
        if self.inversion.is_some() {
            "diffuse_reflectance"
        } else {
            "colour"
        }
    }
}

impl VectorField for TextureColour {
    const KIND: EvalKind = EvalKind::Noise;
    #[inline]
    fn eval(&self, p: Vec3) -> Rgb {
        let value = match self.lookup.read(p) {
            Some(r) => self.interior.lerp(r.value * self.scale, self.lookup.weight(r.depth)),
            None => self.interior,
        };
        match &self.inversion {
            Some(inv) => Rgb::from_array(value.to_array().map(|r| inv.albedo(r))),
            None => value,
        }
    }
}

/// A density field from a texture's red channel.
#[derive(Clone, Debug)]
pub struct TextureDensity {
    /// The lookup.
    pub lookup: TextureLookup,
    /// Multiplies the texture's value.
    pub scale: f32,
    /// The density deep inside, where the fade has gone (unused when `fade_depth` is 0).
    pub interior: f32,
}

impl TextureDensity {
    /// Adds everything this field's values depend on to a cache key (`density.*`).
    pub fn add_to_key(&self, k: &mut CacheKey) {
        self.lookup.add_to_key(k, "density");
        k.set("density.scale", self.scale)
            .set("density.interior", self.interior);
    }

    /// An upper bound of the density: filtering only averages texels.
    pub fn max_value(&self) -> f32 {
        (self.scale * self.lookup.texture.max_value()).max(self.interior)
    }
}

impl ScalarField for TextureDensity {
    const KIND: EvalKind = EvalKind::Noise;
    #[inline]
    fn eval(&self, p: Vec3) -> f32 {
        match self.lookup.read(p) {
            Some(r) => {
                let t = self.scale * r.value.x;
                self.interior + (t - self.interior) * self.lookup.weight(r.depth)
            }
            None => self.interior,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::{Encoding, Level};

    fn checker(n: usize) -> Arc<Texture> {
        let texels = (0..n * n).map(|k| Vec3::splat(((k % n + k / n) % 2) as f32)).collect();
        Arc::new(Texture::from_level(Level { w: n, h: n, texels }, 1, Encoding::Linear))
    }

    /// On a sphere, the lat-long texel under a point is the value at every depth, and with
    /// a fade the value goes from the texel at the surface to the interior colour.
    #[test]
    fn sphere_reads_lat_long_and_fades_with_depth() {
        let look =
            TextureLookup::new(checker(8), Wrap::Repeat, Mapping::Uv, 1.0, 0.0).on(Support::Sphere { radius: 2.0 });
        let c = TextureColour {
            lookup: look.clone(),
            scale: 1.0,
            interior: Rgb::splat(0.5),
            inversion: None,
        };
        // Texel (4, 4) of the 8 x 8 checker (even sum: 0) at its centre, u = v = 9/16.
        let uv = Vec2::splat(9.0 / 16.0);
        let phi = (uv.x - 0.5) * 2.0 * std::f32::consts::PI;
        let theta = (1.0 - uv.y) * std::f32::consts::PI;
        let d = Vec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos());
        for r in [2.0, 1.0, 0.3] {
            assert!(c.eval(d * r).abs().max_element() < 1e-4, "{r}");
        }
        let faded = TextureColour {
            lookup: TextureLookup::new(checker(8), Wrap::Repeat, Mapping::Uv, 1.0, 0.5)
                .on(Support::Sphere { radius: 2.0 }),
            scale: 1.0,
            interior: Rgb::splat(0.5),
            inversion: None,
        };
        let at = |depth: f32| faded.eval(d * (2.0 - depth)).x;
        assert!(at(0.0).abs() < 1e-4);
        assert!((at(0.5) - 0.5 * (1.0 - (-1.0f32).exp())).abs() < 1e-4);
        assert!((at(1.9) - 0.5).abs() < 0.02);
    }

    /// The inversion table reads its function at the samples and interpolates linearly
    /// between them (exact for a linear function, within the curvature bound for `R^2`).
    #[test]
    fn reflectance_inversion_interpolates_its_samples() {
        let line = ReflectanceInversion::new(|r| 0.25 + 0.5 * r as f32);
        let square = ReflectanceInversion::new(|r| (r * r) as f32);
        let h = 1.0 / (ReflectanceInversion::SAMPLES - 1) as f32;
        for k in 0..=200 {
            let r = k as f32 / 200.0;
            assert!((line.albedo(r) - (0.25 + 0.5 * r)).abs() < 1e-6, "{r}");
            assert!((square.albedo(r) - r * r).abs() <= h * h / 4.0 + 1e-6, "{r}");
        }
        assert_eq!((line.albedo(-1.0), line.albedo(2.0)), (0.25, 0.75));
        assert_ne!(line.content_hash(), square.content_hash());
    }

    /// Triplanar on a box: below its top face (normal +y) a point reads the texture at its
    /// nearest point's (x, z) times `tiling`, below a side face (normal +x) at (z, y); a
    /// ramp texture shows which.
    #[test]
    fn triplanar_projects_along_the_nearest_face_normal() {
        let ramp = Level {
            w: 16,
            h: 16,
            texels: (0..256)
                .map(|k| Vec3::new((k % 16) as f32, (k / 16) as f32, 0.0) / 16.0)
                .collect(),
        };
        let texture = Arc::new(Texture::from_level(ramp, 2, Encoding::Linear));
        let data = crate::geometry::tessellate::cuboid(Vec3::ZERO, Vec3::ONE);
        let surface = Arc::new(Surface::new(data.positions, data.triangles, None));
        let d = TextureDensity {
            lookup: TextureLookup::new(texture, Wrap::Clamp, Mapping::Triplanar, 0.5, 0.0).on(Support::Mesh(surface)),
            scale: 1.0,
            interior: 0.0,
        };
        let colour = |p: Vec3| d.lookup.read(p).unwrap().value;
        // Bilinear on a ramp is exact: the red channel is u - 0.5 / 16, the green v - 0.5 / 16.
        let top = colour(Vec3::new(0.6, 0.98, 0.3));
        assert!(
            (top - Vec3::new(0.3 - 1.0 / 32.0, 0.15 - 1.0 / 32.0, 0.0)).length() < 1e-5,
            "{top}"
        );
        let side = colour(Vec3::new(0.97, 0.5, 0.8));
        assert!(
            (side - Vec3::new(0.4 - 1.0 / 32.0, 0.25 - 1.0 / 32.0, 0.0)).length() < 1e-5,
            "{side}"
        );
        assert!((d.eval(Vec3::new(0.6, 0.98, 0.3)) - top.x).abs() < 1e-6);
    }
}
