//! The radiance of one camera sample split into the layers written to EXR. Both integrators
//! fill them with the same meaning (docs/layers.md): `surface` for highlights and reflections
//! off translucent boundaries, `single` and `multiple` for light scattered once or more in a
//! medium, `other` for unscattered light (opaque surfaces, the background), written as the EXR
//! layer `unscattered` (a layer named `other` would merge, in Nuke, with its catch-all layer
//! of unprefixed channels; docs/layers.md keeps the compatibility note).

use std::ops::{Add, AddAssign, Mul};

use crate::spectrum::Rgb;

/// Radiance by light-transport component. `combined()` is their sum.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Layers {
    /// Reflection at translucent boundaries: highlights and mirrored scene.
    pub surface: Rgb,
    /// Single scattering inside media.
    pub single: Rgb,
    /// Diffuse multiple scattering (the dipole) leaving translucent boundaries.
    pub multiple: Rgb,
    /// Everything else: opaque surfaces' direct light, background.
    pub other: Rgb,
}

impl Layers {
    /// Names of the layers, in EXR order after the combined image.
    pub const NAMES: [&'static str; 4] = ["surface", "single", "multiple", "unscattered"];

    /// The layer name translucent 0.1 wrote for [`Layers::other`], still accepted by
    /// `render --layers` for [`Self::NAMES`]' `unscattered`.
    pub const OLD_OTHER: &'static str = "other";

    /// The full image value.
    #[inline]
    pub fn combined(&self) -> Rgb {
        self.surface + self.single + self.multiple + self.other
    }

    /// The layers as an array, in [`Self::NAMES`] order.
    #[inline]
    pub fn to_array(&self) -> [Rgb; 4] {
        [self.surface, self.single, self.multiple, self.other]
    }

    /// True when every layer is finite.
    pub fn is_finite(&self) -> bool {
        self.surface.is_finite() && self.single.is_finite() && self.multiple.is_finite() && self.other.is_finite()
    }
}

impl Add for Layers {
    type Output = Layers;
    fn add(self, o: Layers) -> Layers {
        Layers {
            surface: self.surface + o.surface,
            single: self.single + o.single,
            multiple: self.multiple + o.multiple,
            other: self.other + o.other,
        }
    }
}

impl AddAssign for Layers {
    fn add_assign(&mut self, o: Layers) {
        *self = *self + o;
    }
}

impl Mul<Rgb> for Layers {
    type Output = Layers;
    fn mul(self, w: Rgb) -> Layers {
        Layers {
            surface: self.surface * w,
            single: self.single * w,
            multiple: self.multiple * w,
            other: self.other * w,
        }
    }
}
