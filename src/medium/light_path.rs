//! How far light travels inside the medium from the boundary to a scattering point.
//!
//! The paper's shader marches the straight shadow ray from the scattering point to the light
//! and uses its inside length `s_i`. Light actually refracts at the boundary, so the true path
//! is shorter for oblique incidence. Jensen et al. 2001 ("A Practical Model for Subsurface
//! Light Transport", section 4, single scattering term) approximate the refracted distance by
//!
//! `s'_i = s_i |w_i . n_i| / sqrt(1 - (1/eta)^2 (1 - |w_i . n_i|^2))`
//!
//! where `w_i` is the direction to the light and `n_i` the surface normal where the shadow
//! ray leaves the object. Both are dimensionless factors on a length in scene units.

/// Which inside distance the single-scattering integrator attenuates with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightPath {
    /// The paper: the straight shadow ray's inside length `s_i`.
    Straight,
    /// Jensen et al. 2001's refracted-distance correction `s'_i`.
    Refracted,
    /// The exact refracted path: Snell's law at the exit, its generalized geometry term
    /// ([`crate::integrator::refracted_path`]); the default. Its inside distance is the
    /// refracted segment's own, so [`LightPath::distance`] leaves a length unchanged.
    Exact,
}

/// The factor `s'_i / s_i` for `cos_i = |w_i . n_i|` and the material's relative index `eta`.
#[inline]
pub fn refracted_distance_factor(cos_i: f32, eta: f32) -> f32 {
    let c = cos_i.abs().min(1.0);
    let inv = 1.0 / eta;
    let denom = (1.0 - inv * inv * (1.0 - c * c)).max(0.0).sqrt();
    if denom <= 0.0 {
        0.0
    } else {
        c / denom
    }
}

impl LightPath {
    /// The inside distance the light travels, given the straight one.
    #[inline]
    pub fn distance(self, s_i: f32, cos_i: f32, eta: f32) -> f32 {
        match self {
            LightPath::Straight | LightPath::Exact => s_i,
            LightPath::Refracted => s_i * refracted_distance_factor(cos_i, eta),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equals_straight_distance_at_normal_incidence() {
        for eta in [1.1, 1.3, 1.5] {
            assert!((LightPath::Refracted.distance(2.5, 1.0, eta) - 2.5).abs() < 1e-6);
        }
    }

    #[test]
    fn decreases_toward_grazing() {
        let mut prev = f32::INFINITY;
        for deg in [0.0f32, 20.0, 40.0, 60.0, 80.0, 89.9] {
            let s = LightPath::Refracted.distance(1.0, deg.to_radians().cos(), 1.3);
            assert!(s < prev + 1e-7 && s <= 1.0 + 1e-6, "deg={deg}: {s}");
            prev = s;
        }
        assert!(prev < 0.01);
        assert_eq!(LightPath::Straight.distance(1.0, 0.01, 1.3), 1.0);
    }

    #[test]
    fn index_matched_medium_needs_no_correction() {
        assert!((refracted_distance_factor(0.3, 1.0) - 1.0).abs() < 1e-6);
    }
}
