//! The header of a render's EXR: its windows and the attributes a pipeline reads.
//!
//! Windows: the film is the `dataWindow` (a crop or farm tile, in full-image pixel
//! coordinates, see [`super::window`]) and the full image the `displayWindow`.
//!
//! Standard attributes (OpenEXR `ImfStandardAttributes.h`):
//! - `chromaticities`: the primaries and white of linear Rec.709 / sRGB with a D65 white
//!   (red 0.64 0.33, green 0.30 0.60, blue 0.15 0.06, white 0.3127 0.3290), the space of
//!   every radiance translucent writes.
//! - `worldToCamera`: world space to camera space, where the camera looks down -Z with +Y up
//!   and +X to the right (right-handed; OpenEXR's and Nuke's convention), metres-free scene units.
//! - `worldToNDC`: world space to normalised device coordinates: after the divide by w, x runs
//!   from -1 at the left edge of the display window to +1 at its right edge, y from -1 at the
//!   bottom to +1 at the top (the camera's own NDC, `crate::camera`), and z is 1 / depth
//!   (depth along -Z in camera space).
//! - `software`: `translucent VERSION`.
//!
//! Both matrices are Imath's: row vectors (`p' = p M`), stored row by row, translation in the
//! last row.
//!
//! Cryptomatte's attributes keep their own names, `cryptomatte/KEY/NAME` ([`ExrMeta::cryptomatte`],
//! see [`super::cryptomatte`]). Every other attribute is named `translucent/NAME`
//! ([`ExrMeta::attributes`]). All are sorted by name. The `exr` crate keeps such attributes in a `HashMap`, whose order differs from run to
//! run; [`sort_header_attributes`] puts the written header in name order (as OpenEXR's own
//! library writes it), so the same render gives the same bytes.

use std::collections::BTreeMap;

use exr::meta::attribute::{AttributeValue, Chromaticities, Text};
use exr::prelude::*;

use super::window::PixelWindow;

/// The windows and attributes of a render's EXR.
#[derive(Clone, Debug, PartialEq)]
pub struct ExrMeta {
    /// The full image (`displayWindow`): width and height in pixels.
    pub display: (u32, u32),
    /// The pixels the file holds (`dataWindow`).
    pub window: PixelWindow,
    /// `worldToCamera` (see the module doc), when known.
    pub world_to_camera: Option<[f32; 16]>,
    /// `worldToNDC` (see the module doc), when known.
    pub world_to_ndc: Option<[f32; 16]>,
    /// `translucent/NAME` attributes by `NAME`.
    pub attributes: BTreeMap<String, MetaValue>,
    /// Cryptomatte's text attributes by their full names (`cryptomatte/KEY/NAME`).
    pub cryptomatte: BTreeMap<String, String>,
}

/// The value of a `translucent/NAME` attribute.
#[derive(Clone, Debug, PartialEq)]
pub enum MetaValue {
    /// A string (`string`).
    Text(String),
    /// A 32-bit integer (`int`).
    Int(i32),
    /// A double (`double`).
    Double(f64),
}

/// The prefix of translucent's own attributes.
pub const PREFIX: &str = "translucent/";

/// The prefix of Cryptomatte's attributes.
pub const CRYPTOMATTE_PREFIX: &str = "cryptomatte/";

fn text(s: &str) -> AttributeValue {
    AttributeValue::Text(Text::new_or_none(s).unwrap_or_else(|| Text::from("?")))
}

/// Linear Rec.709 / sRGB primaries, D65 white (ITU-R BT.709-6, table 1).
pub const REC709_D65: Chromaticities = Chromaticities {
    red: Vec2(0.64, 0.33),
    green: Vec2(0.30, 0.60),
    blue: Vec2(0.15, 0.06),
    white: Vec2(0.3127, 0.3290),
};

impl ExrMeta {
    /// The metadata of a full `width` x `height` image with no attributes.
    pub fn full(width: u32, height: u32) -> Self {
        ExrMeta {
            display: (width, height),
            window: PixelWindow::full(width, height),
            world_to_camera: None,
            world_to_ndc: None,
            attributes: BTreeMap::new(),
            cryptomatte: BTreeMap::new(),
        }
    }

    /// A `translucent/NAME` attribute.
    pub fn get(&self, name: &str) -> Option<&MetaValue> {
        self.attributes.get(name)
    }

    /// A `translucent/NAME` string attribute.
    pub fn text(&self, name: &str) -> Option<&str> {
        match self.attributes.get(name) {
            Some(MetaValue::Text(s)) => Some(s),
            _ => None,
        }
    }

    /// The image and layer attributes of the file.
    pub(crate) fn to_exr(&self) -> (ImageAttributes, LayerAttributes) {
        let (w, h) = self.display;
        let mut image = ImageAttributes::new(IntegerBounds::new((0, 0), (w as usize, h as usize)));
        image.chromaticities = Some(REC709_D65);
        let mut layer = LayerAttributes {
            layer_position: Vec2(self.window.x0 as i32, self.window.y0 as i32),
            world_to_camera: self.world_to_camera,
            world_to_normalized_device: self.world_to_ndc,
            software_name: Some(Text::from(
                format!("translucent {}", env!("CARGO_PKG_VERSION")).as_str(),
            )),
            ..LayerAttributes::default()
        };
        for (name, v) in &self.attributes {
            let value = match v {
                MetaValue::Text(s) => text(s),
                MetaValue::Int(i) => AttributeValue::I32(*i),
                MetaValue::Double(d) => AttributeValue::F64(*d),
            };
            layer
                .other
                .insert(Text::from(format!("{PREFIX}{name}").as_str()), value);
        }
        for (name, v) in &self.cryptomatte {
            layer.other.insert(Text::from(name.as_str()), text(v));
        }
        (image, layer)
    }

    /// The metadata of a read file; an error (for the caller to name the file) when its data
    /// window starts left of or above its display window, or lies beyond the u32 range
    /// relative to it: windows here are pixels of the display window, and moving such a
    /// window to the corner would misplace its pixels (issue 25, item 4: `merge` did).
    pub(crate) fn from_exr(
        image: &ImageAttributes,
        layer: &LayerAttributes,
        size: Vec2<usize>,
    ) -> std::result::Result<Self, String> {
        let d = image.display_window;
        let (x0, y0) = (layer.layer_position.x(), layer.layer_position.y());
        let mut attributes = BTreeMap::new();
        let mut cryptomatte = BTreeMap::new();
        for (name, v) in layer.other.iter().chain(image.other.iter()) {
            if let (true, AttributeValue::Text(t)) = (name.to_string().starts_with(CRYPTOMATTE_PREFIX), v) {
                cryptomatte.insert(name.to_string(), t.to_string());
                continue;
            }
            let Some(name) = name.to_string().strip_prefix(PREFIX).map(str::to_string) else {
                continue;
            };
            let value = match v {
                AttributeValue::Text(t) => MetaValue::Text(t.to_string()),
                AttributeValue::I32(i) => MetaValue::Int(*i),
                AttributeValue::F64(f) => MetaValue::Double(*f),
                AttributeValue::F32(f) => MetaValue::Double(*f as f64),
                _ => continue,
            };
            attributes.insert(name, value);
        }
        // Files from elsewhere may place the display window away from the origin; windows
        // here are relative to its top-left corner, in i64 so no difference overflows.
        let (ox, oy) = (d.position.x() as i64, d.position.y() as i64);
        let (dx, dy) = (x0 as i64 - ox, y0 as i64 - oy);
        if dx < 0 || dy < 0 {
            return Err(format!(
                "its data window starts at ({x0}, {y0}), left of or above its display window's corner ({ox}, {oy}); \
                 only data windows inside the display window are read (overscan is not supported)"
            ));
        }
        let (x1, y1) = (dx + size.width() as i64, dy + size.height() as i64);
        let fits = |v: i64| u32::try_from(v).is_ok();
        if !(fits(x1) && fits(y1)) {
            return Err(format!(
                "its data window ends at ({x1}, {y1}) past its display window's corner, beyond the u32 range"
            ));
        }
        Ok(ExrMeta {
            display: (d.size.width() as u32, d.size.height() as u32),
            window: PixelWindow {
                x0: dx as u32,
                y0: dy as u32,
                x1: x1 as u32,
                y1: y1 as u32,
            },
            world_to_camera: layer.world_to_camera,
            world_to_ndc: layer.world_to_normalized_device,
            attributes,
            cryptomatte,
        })
    }
}

/// Puts the attributes of the single-part EXR `bytes` in name order, in place. The header's
/// length does not change, so the chunk offsets that follow it stay valid.
pub(crate) fn sort_header_attributes(bytes: &mut [u8]) -> std::result::Result<(), String> {
    const MULTIPART: u32 = 0x1000;
    if bytes.len() < 8 || bytes[..4] != [0x76, 0x2f, 0x31, 0x01] {
        return Err("not an EXR".into());
    }
    let flags = u32::from_le_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]);
    if flags & MULTIPART != 0 {
        return Err("a multi-part EXR".into());
    }
    let cstr_end = |at: usize| -> std::result::Result<usize, String> {
        bytes[at..]
            .iter()
            .position(|&b| b == 0)
            .map(|p| at + p)
            .ok_or_else(|| "truncated header".to_string())
    };
    let mut attrs: Vec<(Vec<u8>, Vec<u8>)> = Vec::new();
    let mut at = 8;
    while bytes.get(at).is_some_and(|&b| b != 0) {
        let name_end = cstr_end(at)?;
        let type_end = cstr_end(name_end + 1)?;
        let size_at = type_end + 1;
        let size = bytes
            .get(size_at..size_at + 4)
            .map(|s| i32::from_le_bytes([s[0], s[1], s[2], s[3]]))
            .ok_or("truncated header")?;
        let end = size_at + 4 + usize::try_from(size).map_err(|_| "negative attribute size")?;
        if end > bytes.len() {
            return Err("truncated header".into());
        }
        attrs.push((bytes[at..name_end].to_vec(), bytes[at..end].to_vec()));
        at = end;
    }
    attrs.sort();
    let mut w = 8;
    for (_, attr) in attrs {
        bytes[w..w + attr.len()].copy_from_slice(&attr);
        w += attr.len();
    }
    debug_assert_eq!(w, at);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attributes_and_windows_survive_the_conversion() {
        let mut m = ExrMeta::full(8, 6);
        m.window = PixelWindow::crop(2, 1, 7, 4, 8, 6).unwrap();
        m.world_to_camera = Some(std::array::from_fn(|i| i as f32));
        m.attributes.insert("spp".into(), MetaValue::Int(4));
        m.attributes.insert("sceneHash".into(), MetaValue::Text("abc".into()));
        m.attributes.insert("renderTime".into(), MetaValue::Double(1.5));
        m.cryptomatte
            .insert("cryptomatte/0123456/name".into(), "CryptoObject".into());
        let (image, layer) = m.to_exr();
        assert_eq!(image.chromaticities, Some(REC709_D65));
        assert_eq!(ExrMeta::from_exr(&image, &layer, Vec2(5, 3)).unwrap(), m);
    }
}
