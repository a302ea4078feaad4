//! `density = { type = "texture", ... }`, `colour = { type = "texture", ... }` and
//! `diffuse_reflectance = { type = "texture", ... }` (issue 27): the keys of an image texture
//! as a field, written once for both roles ([`TextureRole`]; a reflectance map has the colour's
//! keys and is inverted to albedos by the material: [`build_reflectance_map`]),
//! their build into an unplaced [`crate::field::texture::TextureLookup`], and its placement
//! on the surface of each object that uses the material ([`place_textures`]). Object space
//! (the shape's field space), scene units.
//!
//! Defaults: `encoding` is `srgb` for a colour read from a PNG and `linear` otherwise (an EXR
//! colour, every density: data maps are read raw); `wrap = "repeat"`, `mapping = "uv"`,
//! `tiling = 1`, `fade_depth = 0` (no fade), `scale = 1`, `interior` white (colour) or 1
//! (density). A mesh with `mapping = "uv"` must have texture coordinates: one without is
//! refused at the object's `path`, naming the material's key.

use std::marker::PhantomData;
use std::path::Path;
use std::sync::Arc;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::check::{fail, finite, BuildResult};
use super::desc::one;
use super::error::KeyPath;
use super::field_file::{Colour, Density};
use crate::field::texture::{ReflectanceInversion, Support, TextureLookup};
use crate::field::{ColourField, DensityField, TextureColour, TextureDensity};
use crate::geometry::closest_point::Surface;
use crate::geometry::{Mesh, Shape};
use crate::medium::Medium;
use crate::spectrum::Rgb;
use crate::texture::{Encoding, Format, Mapping, Texture, Wrap};

/// What differs between a density and a colour texture: the interior value's type and
/// range, the default encoding, and the built field.
pub trait TextureRole: Clone + std::fmt::Debug {
    /// The value deep inside (`interior`): a density or a colour.
    type Interior: Clone + Copy + std::fmt::Debug + Serialize + DeserializeOwned;
    /// The built field.
    type Field;
    /// The default `interior`.
    fn default_interior() -> Self::Interior;
    /// The default encoding of a file of `format`.
    fn default_encoding(format: Format) -> Encoding;
    /// Checks the texture's values times `scale` and `interior`, and builds the field.
    fn build(
        p: &KeyPath,
        texture: Arc<Texture>,
        lookup: TextureLookup,
        scale: f32,
        interior: Self::Interior,
    ) -> BuildResult<Self::Field>;
}

/// An image texture as a field (`type = "texture"`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
pub struct TextureDesc<R: TextureRole> {
    /// PNG (8 or 16 bit) or EXR (`.exr`) file, relative to the scene file's folder.
    pub path: String,
    /// `srgb` or `linear`; default `srgb` for a colour PNG, else `linear`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub encoding: Option<Encoding>,
    /// `repeat`, `clamp` or `mirror`.
    #[serde(default)]
    pub wrap: Wrap,
    /// `uv`, `triplanar` or `latlong`.
    #[serde(default)]
    pub mapping: Mapping,
    /// Triplanar scale: texture repeats per object-space unit, > 0.
    #[serde(default = "one")]
    pub tiling: f32,
    /// Depth below the surface over which the texture fades to `interior` (`exp(-d /
    /// fade_depth)`), scene units; 0: no fade.
    #[serde(default)]
    pub fade_depth: f32,
    /// Multiplies the texture's value (a density: its red channel).
    #[serde(default = "one")]
    pub scale: f32,
    /// The value deep inside, where the fade has gone.
    #[serde(default = "R::default_interior")]
    pub interior: R::Interior,
    #[serde(skip)]
    role: PhantomData<R>,
}

impl TextureRole for Density {
    type Interior = f32;
    type Field = DensityField;
    fn default_interior() -> f32 {
        1.0
    }
    fn default_encoding(_: Format) -> Encoding {
        Encoding::Linear
    }
    fn build(
        p: &KeyPath,
        texture: Arc<Texture>,
        lookup: TextureLookup,
        scale: f32,
        interior: f32,
    ) -> BuildResult<DensityField> {
        if scale < 0.0 {
            return fail(p.key("scale"), format!("must be >= 0, got {scale}"));
        }
        if finite(&p.key("interior"), interior)? < 0.0 {
            return fail(p.key("interior"), format!("must be >= 0, got {interior}"));
        }
        if let Some((i, j, v)) = texture.first_outside(0.0, f32::MAX) {
            return fail(
                p.key("path"),
                format!("texel (column {i}, row {j}) is {v}; a density map must be finite and >= 0"),
            );
        }
        Ok(DensityField::Texture(TextureDensity {
            lookup,
            scale,
            interior,
        }))
    }
}

impl TextureRole for Colour {
    type Interior = [f32; 3];
    type Field = ColourField;
    fn default_interior() -> [f32; 3] {
        [1.0; 3]
    }
    fn default_encoding(format: Format) -> Encoding {
        match format {
            Format::Png => Encoding::Srgb,
            Format::Exr => Encoding::Linear,
        }
    }
    fn build(
        p: &KeyPath,
        texture: Arc<Texture>,
        lookup: TextureLookup,
        scale: f32,
        interior: [f32; 3],
    ) -> BuildResult<ColourField> {
        let interior = super::check::unit3(&p.key("interior"), interior)?;
        if !(0.0..=1.0).contains(&scale) {
            return fail(p.key("scale"), format!("must be in [0, 1] for a colour, got {scale}"));
        }
        if let Some((i, j, v)) = texture.first_outside(0.0, 1.0) {
            return fail(
                p.key("path"),
                format!("texel (column {i}, row {j}) is {v}; a colour map must be in [0, 1]"),
            );
        }
        Ok(ColourField::Texture(TextureColour {
            lookup,
            scale,
            interior,
            inversion: None,
        }))
    }
}

/// The texture field of key path `p` (unplaced), its file resolved against `base`.
pub(super) fn build_texture<R: TextureRole>(p: &KeyPath, t: &TextureDesc<R>, base: &Path) -> BuildResult<R::Field> {
    if t.path.is_empty() {
        return fail(p.key("path"), "must name a PNG or EXR file");
    }
    let file = base.join(&t.path);
    let encoding = t.encoding.unwrap_or_else(|| R::default_encoding(Format::of(&file)));
    let tiling = finite(&p.key("tiling"), t.tiling)?;
    if tiling <= 0.0 {
        return fail(p.key("tiling"), format!("must be > 0, got {tiling}"));
    }
    let fade = finite(&p.key("fade_depth"), t.fade_depth)?;
    if fade < 0.0 {
        return fail(
            p.key("fade_depth"),
            format!("must be >= 0 scene units (0: no fade), got {fade}"),
        );
    }
    let scale = finite(&p.key("scale"), t.scale)?;
    let texture = Texture::load(&file, encoding).map_err(|e| {
        (
            p.key("path"),
            format!("texture {}: {}", file.display(), crate::error::chain(&e)),
        )
    })?;
    let texture = Arc::new(texture);
    let lookup = TextureLookup::new(texture.clone(), t.wrap, t.mapping, tiling, fade);
    R::build(p, texture, lookup, scale, t.interior)
}

/// `diffuse_reflectance = { type = "texture", ... }` (key path `p`): the colour texture of the
/// same keys, not yet inverted (the material attaches its [`ReflectanceInversion`] once its
/// index and model are known), and the mean reflectance of its texels times `scale` (where
/// the material's `mean_free_path` holds).
pub(super) fn build_reflectance_map(
    p: &KeyPath,
    t: &TextureDesc<Colour>,
    base: &Path,
) -> BuildResult<(TextureColour, Rgb)> {
    let ColourField::Texture(map) = build_texture(p, t, base)? else {
        unreachable!("a colour texture builds a texture field")
    };
    let texels = &map.lookup.texture().base().texels;
    let sum = texels.iter().fold([0.0f64; 3], |mut s, t| {
        (0..3).for_each(|c| s[c] += t[c] as f64);
        s
    });
    let mean = Rgb::from_array(sum.map(|s| (s / texels.len().max(1) as f64) as f32)) * map.scale;
    Ok((map, mean))
}

/// The inverted map: `map` reading albedos, inverted per channel by `albedo_of(R)`.
pub(super) fn invert_reflectance(map: TextureColour, albedo_of: impl Fn(f64) -> f32) -> ColourField {
    ColourField::Texture(TextureColour {
        inversion: Some(Arc::new(ReflectanceInversion::new(albedo_of))),
        ..map
    })
}

/// The triangles of `mesh` in its field space with their corner UVs: the world triangles
/// mapped back by the field frame (for a placed mesh they differ from the model file's by
/// rounding, ~1e-7 relative; the cache key is the file's, so a cache baked for one placement
/// serves another with texture values equal to that rounding).
pub(crate) fn mesh_surface(mesh: &Mesh) -> Surface {
    let frame = mesh.field_frame();
    let n = mesh.triangle_count();
    let positions = (0..n).flat_map(|i| mesh.triangle(i)).map(|v| frame.point(v)).collect();
    let triangles = (0..n as u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    Surface::new(positions, triangles, mesh.corner_uvs().map(<[_]>::to_vec))
}

/// The surface a texture reads on `shape`, or why it cannot: a mesh's triangles in its field
/// space with their UVs; a sphere's radius.
fn support(shape: &Shape) -> Option<Support> {
    match shape {
        Shape::Sphere(s) => Some(Support::Sphere { radius: s.radius }),
        Shape::Mesh(m) => Some(Support::Mesh(Arc::new(mesh_surface(m)))),
        _ => None,
    }
}

/// Places the texture fields of `medium` (of material `material`) on `shape`, the object at
/// key path `p`: a mesh without UVs under `mapping = "uv"`, or a shape with no surface to read
/// on, is refused.
pub(super) fn place_textures(p: &KeyPath, medium: &mut Medium, shape: &Shape, material: &str) -> BuildResult<()> {
    let density = match medium.density() {
        DensityField::Texture(t) => Some(t.lookup.clone()),
        _ => None,
    };
    let (colour, colour_key) = match medium.colour() {
        ColourField::Texture(t) => (Some(t.lookup.clone()), t.key()),
        _ => (None, "colour"),
    };
    if density.is_none() && colour.is_none() {
        return Ok(());
    }
    let Some(surface) = support(shape) else {
        return fail(
            p.key("material"),
            format!("material \"{material}\" has a texture field, which needs a sphere or mesh surface"),
        );
    };
    for (role, lookup) in [("density", &density), (colour_key, &colour)] {
        let Some(lookup) = lookup else { continue };
        if let (Shape::Mesh(m), Mapping::Uv) = (shape, lookup.mapping()) {
            if !m.has_uvs() {
                return fail(
                    p.key("path"),
                    format!(
                        "the mesh has no texture coordinates (OBJ `vt`, PLY `u v`), which the texture of \
                         materials.{material}.{role} needs (mapping = \"uv\"); give the model UVs or set \
                         materials.{material}.{role}.mapping = \"triplanar\""
                    ),
                );
            }
        }
    }
    if let DensityField::Texture(t) = medium.density() {
        let placed = TextureDensity {
            lookup: t.lookup.on(surface.clone()),
            ..t.clone()
        };
        medium.set_density(DensityField::Texture(placed));
    }
    if let ColourField::Texture(t) = medium.colour() {
        let placed = TextureColour {
            lookup: t.lookup.on(surface),
            ..t.clone()
        };
        medium.set_colour(ColourField::Texture(placed));
    }
    Ok(())
}
