//! Dielectric boundary: Fresnel reflectance, Snell refraction and mirror reflection.
//!
//! `eta` is always the relative index `eta_transmitted / eta_incident` seen from the side the
//! light or ray comes from; a material's `eta` is the inside index over the outside (vacuum, 1),
//! so entering uses `eta` and leaving uses `1 / eta`. Unpolarised light: the mean of the s and p
//! reflectances (pbrt-v4 `FrDielectric`, eq. 9.5/9.6 of pbrt 4th ed.).

use glam::Vec3;

/// Unpolarised Fresnel reflectance for incidence cosine `cos_i` (w.r.t. the normal on the
/// incident side, in [0, 1]) and relative index `eta`. Returns 1 under total internal reflection.
#[inline]
pub fn fr_dielectric(cos_i: f32, eta: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_i = 1.0 - cos_i * cos_i;
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (r_parl * r_parl + r_perp * r_perp)
}

/// Refracts the propagation direction `d` (unit, pointing toward the surface) through a
/// boundary with unit normal `n` on the incident side (`dot(d, n) < 0`) and relative index
/// `eta`. Returns `None` under total internal reflection.
#[inline]
pub fn refract(d: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = -d.dot(n);
    let sin2_t = (1.0 - cos_i * cos_i).max(0.0) / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some((d / eta + n * (cos_i / eta - cos_t)).normalize())
}

/// Mirror reflection of the propagation direction `d` about the unit normal `n`.
#[inline]
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - n * (2.0 * d.dot(n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_incidence_matches_closed_form() {
        for eta in [1.0f32, 1.3, 1.5, 2.4, 1.0 / 1.5] {
            let expected = ((eta - 1.0) / (eta + 1.0)).powi(2);
            assert!((fr_dielectric(1.0, eta) - expected).abs() < 1e-6, "eta={eta}");
        }
    }

    #[test]
    fn total_internal_reflection_returns_one() {
        // Inside glass (1/1.5), past the critical angle asin(1/1.5) = 41.8 degrees.
        let cos_i = 50f32.to_radians().cos();
        assert_eq!(fr_dielectric(cos_i, 1.0 / 1.5), 1.0);
        let d = Vec3::new(50f32.to_radians().sin(), -cos_i, 0.0);
        assert!(refract(d, Vec3::Y, 1.0 / 1.5).is_none());
        // Just below the critical angle: finite, below one.
        let f = fr_dielectric(41.0f32.to_radians().cos(), 1.0 / 1.5);
        assert!(f.is_finite() && f < 1.0);
    }

    #[test]
    fn refraction_obeys_snell() {
        let eta = 1.33;
        for deg in [0.0f32, 10.0, 30.0, 60.0, 89.0] {
            let th = deg.to_radians();
            let d = Vec3::new(th.sin(), -th.cos(), 0.0);
            let t = refract(d, Vec3::Y, eta).unwrap();
            let sin_t = t.x;
            assert!((th.sin() - eta * sin_t).abs() < 1e-5, "deg={deg}");
            assert!(t.y < 0.0 && (t.length() - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn grazing_incidence_reflects_everything() {
        assert!(fr_dielectric(0.0, 1.5) > 0.999);
        assert_eq!(fr_dielectric(1.0, 1.0), 0.0);
    }
}
