//! The trace context: what every integrator function reads and updates while it follows one
//! camera sample (the scene, the sample's random numbers, the render statistics), passed as
//! one `&mut Context` instead of three arguments.

use crate::sampling::Pcg32;
use crate::scene::Scene;
use crate::stats::Stats;

/// The scene, the per-pixel generator and the statistics of the sample being traced.
pub struct Context<'a> {
    /// The scene (read only).
    pub scene: &'a Scene,
    /// The pixel's random numbers (see [`crate::sampling`]).
    pub rng: &'a mut Pcg32,
    /// Counters of this pixel row.
    pub stats: &'a mut Stats,
}

impl<'a> Context<'a> {
    /// A context over `scene` drawing from `rng` and counting into `stats`.
    pub fn new(scene: &'a Scene, rng: &'a mut Pcg32, stats: &'a mut Stats) -> Self {
        Context { scene, rng, stats }
    }
}
