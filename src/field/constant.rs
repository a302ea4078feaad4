//! Constant fields: a homogeneous medium's density and a uniform colour.

use glam::Vec3;

use super::{EvalKind, ScalarField, VectorField};
use crate::spectrum::Rgb;

/// The same density everywhere (dimensionless multiplier of sigma_a and sigma_s).
#[derive(Clone, Copy, Debug)]
pub struct ConstantDensity {
    /// The density, >= 0.
    pub value: f32,
}

impl ScalarField for ConstantDensity {
    const KIND: EvalKind = EvalKind::Constant;
    #[inline]
    fn eval(&self, _p: Vec3) -> f32 {
        self.value
    }
}

/// The same colour everywhere (per-channel multiplier of the scattering albedo, in [0, 1]).
#[derive(Clone, Copy, Debug)]
pub struct ConstantColour {
    /// The colour.
    pub value: Rgb,
}

impl VectorField for ConstantColour {
    const KIND: EvalKind = EvalKind::Constant;
    #[inline]
    fn eval(&self, _p: Vec3) -> Rgb {
        self.value
    }
}
