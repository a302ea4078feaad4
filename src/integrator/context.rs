//! The trace context: what every integrator function reads and updates while it follows one
//! camera sample (the scene, the sample's random numbers, the render statistics, and the
//! sample's light groups when they are asked for), passed as one `&mut Context` instead of
//! four arguments.

use super::light_groups::LightGroups;
use crate::sampling::Pcg32;
use crate::scene::Scene;
use crate::spectrum::Rgb;
use crate::stats::Stats;

/// The scene, the per-pixel generator and the statistics of the sample being traced.
pub struct Context<'a> {
    /// The scene (read only).
    pub scene: &'a Scene,
    /// The pixel's random numbers (see [`crate::sampling`]).
    pub rng: &'a mut Pcg32,
    /// Counters of this pixel row.
    pub stats: &'a mut Stats,
    /// The sample's radiance per light, where light groups are written (else `None`, and
    /// the hooks below do nothing).
    pub groups: Option<&'a mut LightGroups>,
}

impl<'a> Context<'a> {
    /// A context over `scene` drawing from `rng` and counting into `stats`.
    pub fn new(scene: &'a Scene, rng: &'a mut Pcg32, stats: &'a mut Stats) -> Self {
        Context {
            scene,
            rng,
            stats,
            groups: None,
        }
    }

    /// Adds `l` from light `light` to the light groups, times the path weight.
    #[inline]
    pub fn add_light(&mut self, light: usize, l: Rgb) {
        if let Some(g) = self.groups.as_deref_mut() {
            g.add_light(light, l);
        }
    }

    /// Adds background radiance `l` to the light groups, times the path weight.
    #[inline]
    pub fn add_unlit(&mut self, l: Rgb) {
        if let Some(g) = self.groups.as_deref_mut() {
            g.add_unlit(l);
        }
    }

    /// Multiplies the light groups' path weight by `w`; returns the weight before, for
    /// [`Self::set_weight`] after the call that `w` applies to.
    #[inline]
    pub fn scale_weight(&mut self, w: Rgb) -> Rgb {
        match self.groups.as_deref_mut() {
            Some(g) => {
                let before = g.weight();
                g.set_weight(before * w);
                before
            }
            None => Rgb::ONE,
        }
    }

    /// Sets the light groups' path weight.
    #[inline]
    pub fn set_weight(&mut self, w: Rgb) {
        if let Some(g) = self.groups.as_deref_mut() {
            g.set_weight(w);
        }
    }
}
