//! Light groups: one camera sample's radiance split by the light it came from, so a key and a
//! rim can be rebalanced in comp. Linear RGB radiance, like [`super::Layers`].
//!
//! Every contribution an integrator makes to the beauty is light from one light (direct light
//! on surfaces, single scattering, the dipole's multiple scattering) or the background; none
//! is emitted. So the beauty is `sum_i light_i + unlit` per sample, and per pixel after the
//! box filter. The integrators keep computing the beauty as they always have (its bytes do
//! not change); where a sample carries a [`LightGroups`] (in its [`super::Context`]), each
//! leaf contribution is also added here, to its light, times the path weight `weight` that the
//! caller keeps up to date: the fast path scales it around each recursive call (Fresnel,
//! the exit factor, the view transmittance, `eta^2`), the reference sets it to its throughput.
//! The two sums differ only by float rounding (their additions come in another order).

use crate::spectrum::Rgb;

/// Per-light radiance of one camera sample (or a pixel's sum of them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LightGroups {
    /// The path weight applied to what is added now.
    weight: Rgb,
    /// Radiance per light, in the scene's light order.
    pub lights: Vec<Rgb>,
    /// Radiance from the background (rays that leave the scene): the unlit part.
    pub unlit: Rgb,
}

impl LightGroups {
    /// Empty groups for `n` lights, with unit weight.
    pub fn new(n: usize) -> Self {
        LightGroups {
            weight: Rgb::ONE,
            lights: vec![Rgb::ZERO; n],
            unlit: Rgb::ZERO,
        }
    }

    /// Back to zero radiance and unit weight (the next sample).
    pub fn clear(&mut self) {
        self.weight = Rgb::ONE;
        self.lights.iter_mut().for_each(|l| *l = Rgb::ZERO);
        self.unlit = Rgb::ZERO;
    }

    /// Adds `l` from light `light`, times the path weight.
    #[inline]
    pub fn add_light(&mut self, light: usize, l: Rgb) {
        self.lights[light] += self.weight * l;
    }

    /// Adds background radiance `l`, times the path weight.
    #[inline]
    pub fn add_unlit(&mut self, l: Rgb) {
        self.unlit += self.weight * l;
    }

    /// The path weight now.
    #[inline]
    pub fn weight(&self) -> Rgb {
        self.weight
    }

    /// Sets the path weight (restore a saved one, or the reference's throughput).
    #[inline]
    pub fn set_weight(&mut self, w: Rgb) {
        self.weight = w;
    }

    /// Adds another sample's or pixel's groups (weights are not summed).
    pub fn accumulate(&mut self, o: &LightGroups) {
        for (a, b) in self.lights.iter_mut().zip(&o.lights) {
            *a += *b;
        }
        self.unlit += o.unlit;
    }

    /// Every group times `s` (the box filter's `1 / spp`).
    pub fn scale(&mut self, s: f32) {
        self.lights.iter_mut().for_each(|l| *l *= s);
        self.unlit *= s;
    }

    /// The sum of every group and the unlit part: the beauty, up to float rounding.
    pub fn total(&self) -> Rgb {
        self.lights.iter().fold(self.unlit, |a, &b| a + b)
    }

    /// True when every group is finite.
    pub fn is_finite(&self) -> bool {
        self.unlit.is_finite() && self.lights.iter().all(|l| l.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contributions_take_the_weight_and_sum_to_the_total() {
        let mut g = LightGroups::new(2);
        g.add_light(0, Rgb::splat(1.0));
        let saved = g.weight();
        g.set_weight(saved * Rgb::new(0.5, 0.25, 1.0));
        g.add_light(1, Rgb::splat(2.0));
        g.add_unlit(Rgb::splat(4.0));
        g.set_weight(saved);
        g.add_unlit(Rgb::splat(1.0));
        assert_eq!(g.lights, vec![Rgb::ONE, Rgb::new(1.0, 0.5, 2.0)]);
        assert_eq!(g.unlit, Rgb::new(3.0, 2.0, 5.0));
        assert_eq!(g.total(), Rgb::new(5.0, 3.5, 8.0));
        let mut sum = LightGroups::new(2);
        sum.accumulate(&g);
        sum.accumulate(&g);
        sum.scale(0.5);
        assert_eq!(sum.total(), g.total());
        g.clear();
        assert_eq!(g.total(), Rgb::ZERO);
        assert_eq!(g.weight(), Rgb::ONE);
    }
}
