//! Shading normals at boundaries: which normal one reflection or refraction event uses, and
//! the cosine of a straight shadow ray crossing a smooth-shaded surface. World space.
//!
//! A shading normal `ns` (interpolated vertex normals, [`crate::geometry::shading_normals`])
//! bends the surface the lighting sees, but not the surface rays cross, whose geometric
//! normal `n` decides inside and outside. Near silhouettes the two disagree, and the classic
//! shading-normal failures follow (Veach 1996, section 5.3; pbrt-v4 section 10.1.1): a
//! direction reflected about `ns` can point into the geometric surface, or one refracted
//! about `ns` out of it, and the path would leak through the boundary (light inside objects,
//! dark rims). The policy here: an event whose reflected or transmitted direction would land
//! on the wrong geometric side, or whose incident direction is behind `ns`, is computed with
//! the geometric normal instead, for Fresnel, reflection and refraction together, so the
//! split `F` / `1 - F` stays consistent and energy is conserved. No path is terminated.

use glam::Vec3;

use crate::medium::fresnel::{reflect, refract};

/// The normal for one dielectric event of the propagation direction `d` (unit, toward the
/// surface) at a boundary with geometric unit normal `n` on the incident side
/// (`dot(d, n) < 0`), shading normal `ns` on the same side, relative index `eta`: `ns` when
/// the incident direction is in front of it, its mirror direction stays on the incident side
/// of the geometric surface and its refracted direction (if any) crosses it; otherwise `n`.
#[inline]
pub fn boundary_normal(d: Vec3, n: Vec3, ns: Vec3, eta: f32) -> Vec3 {
    if ns == n || d.dot(ns) >= 0.0 {
        return n;
    }
    if reflect(d, ns).dot(n) <= 0.0 {
        return n;
    }
    match refract(d, ns, eta) {
        Some(w) if w.dot(n) >= 0.0 => n,
        _ => ns,
    }
}

/// `|cos|` of a straight ray `w` crossing a surface with geometric normal `n` and shading
/// normal `ns` (the Fresnel cosine of shadow rays, which do not refract): taken from `ns`
/// when `w` crosses it the same way it crosses `n`, else from `n`.
#[inline]
pub fn crossing_cos(w: Vec3, n: Vec3, ns: Vec3) -> f32 {
    let (cg, cs) = (w.dot(n), w.dot(ns));
    if cg * cs > 0.0 {
        cs.abs()
    } else {
        cg.abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::fresnel::fr_dielectric;
    use crate::sampling::Pcg32;

    fn unit(rng: &mut Pcg32) -> Vec3 {
        loop {
            let v = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
            if v.length_squared() > 1e-3 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }

    /// A direction reflected about a tilted shading normal that would dive below the
    /// geometric surface makes the event fall back to the geometric normal.
    #[test]
    fn a_leaking_reflection_falls_back_to_the_geometric_normal() {
        let n = Vec3::Z;
        let ns = Vec3::new(0.5, 0.0, 0.75f32.sqrt());
        let d = Vec3::new(1.0, 0.0, -1.0).normalize();
        // About ns, the mirror direction goes below the plane z = 0: a leak.
        assert!(reflect(d, ns).dot(n) < 0.0);
        assert_eq!(boundary_normal(d, n, ns, 1.3), n);
        // Tilted the other way the event is fine and uses ns.
        let ns2 = Vec3::new(-0.5, 0.0, 0.75f32.sqrt());
        assert_eq!(boundary_normal(d, n, ns2, 1.3), ns2);
        // Behind the shading normal: geometric.
        let grazing = Vec3::new(1.0, 0.0, -0.05).normalize();
        assert_eq!(boundary_normal(grazing, n, ns, 1.3), n);
    }

    /// Leaving a denser medium (eta < 1), refraction about a tilted shading normal can send
    /// the ray back through the face it is leaving by: `w . n = (d . n) / eta + (ns . n)
    /// (cos_i / eta - cos_t)`, and the second term is positive below the critical angle. Here
    /// the mirror direction is fine, so it is the refraction alone that makes the event fall
    /// back to the geometric normal, about which the ray does leave.
    #[test]
    fn a_leaking_refraction_falls_back_to_the_geometric_normal() {
        let n = Vec3::Z;
        let ns = Vec3::new(0.75f32.sqrt(), 0.0, 0.5);
        let d = Vec3::new(-0.985, 0.0, -0.174).normalize();
        let eta = 1.0 / 1.5;
        assert!(d.dot(ns) < 0.0 && reflect(d, ns).dot(n) > 0.0);
        let w = refract(d, ns, eta).unwrap();
        assert!(w.dot(n) > 0.0, "about ns the refracted ray turns back: {w}");
        assert_eq!(boundary_normal(d, n, ns, eta), n);
        // About n it may be totally reflected (grazing); if it refracts, it crosses.
        assert!(refract(d, n, eta).is_none_or(|w| w.dot(n) < 0.0));
    }

    /// Over random geometry, entering (eta > 1) and leaving (eta < 1): the chosen normal
    /// always reflects to the incident side and refracts (when it does) to the other side of
    /// the geometric surface, the Fresnel split lies in [0, 1], and `ns` is kept whenever it
    /// is safe.
    #[test]
    fn chosen_events_never_cross_the_geometric_surface() {
        let mut rng = Pcg32::new(12, 3);
        let mut kept = 0;
        for k in 0..20_000 {
            let n = unit(&mut rng);
            // Shading normals up to about 50 degrees off, on n's side.
            let ns = (n + unit(&mut rng) * 0.8).normalize();
            if ns.dot(n) <= 0.0 {
                continue;
            }
            let mut d = unit(&mut rng);
            if d.dot(n) > 0.0 {
                d = -d;
            }
            if d.dot(n) > -1e-4 {
                continue;
            }
            let eta = if k % 2 == 0 { 1.5 } else { 1.0 / 1.5 };
            let e = boundary_normal(d, n, ns, eta);
            assert!(e == n || e == ns);
            assert!(reflect(d, e).dot(n) > 0.0, "{d} {n} {ns}");
            if let Some(w) = refract(d, e, eta) {
                assert!(w.dot(n) < 0.0 && w.is_finite(), "{d} {n} {ns}");
            }
            let f = fr_dielectric(-d.dot(e), eta);
            assert!((0.0..=1.0).contains(&f));
            let safe =
                d.dot(ns) < 0.0 && reflect(d, ns).dot(n) > 0.0 && refract(d, ns, eta).is_none_or(|w| w.dot(n) < 0.0);
            assert_eq!(e == ns, safe);
            kept += safe as u32;
        }
        assert!(kept > 5_000, "{kept}");
    }

    #[test]
    fn crossing_cosine_uses_the_shading_normal_only_when_it_agrees() {
        let n = Vec3::Z;
        let ns = Vec3::new(0.6, 0.0, 0.8);
        let w = Vec3::new(0.0, 0.0, 1.0);
        assert!((crossing_cos(w, n, ns) - 0.8).abs() < 1e-6);
        // Crosses n upward but ns downward: geometric.
        let w2 = Vec3::new(-0.9, 0.0, 0.1).normalize();
        assert!((crossing_cos(w2, n, ns) - w2.z).abs() < 1e-6);
        assert_eq!(crossing_cos(w, n, n), 1.0);
    }
}
