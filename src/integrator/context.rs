//! The trace context: what every integrator function reads and updates while it follows one
//! camera sample (the scene, the sample's values, the render statistics, and the sample's
//! light groups when they are asked for), passed as one `&mut Context` instead of five
//! arguments.

use glam::Vec2;

use super::light_groups::LightGroups;
use crate::sampling::{CameraSample, Dim, Pcg32, Stream};
use crate::scene::Scene;
use crate::spectrum::Rgb;
use crate::stats::Stats;

/// The scene, the camera sample's sampler state, the per-pixel generator and the statistics.
pub struct Context<'a> {
    /// The scene (read only).
    pub scene: &'a Scene,
    /// The pixel's random numbers (see [`crate::sampling`]): every value outside the dimension
    /// table, and all of them under the independent sampler.
    pub rng: &'a mut Pcg32,
    /// The camera sample's Sobol streams, if any ([`crate::sampling::dimensions`]).
    pub sample: CameraSample,
    /// Counters of this pixel row.
    pub stats: &'a mut Stats,
    /// The sample's radiance per light, where light groups are written (else `None`, and
    /// the hooks below do nothing).
    pub groups: Option<&'a mut LightGroups>,
}

impl<'a> Context<'a> {
    /// A context over `scene` drawing from `rng` only (no Sobol streams) and counting into
    /// `stats`: what traces outside a render use (bakes, tests).
    pub fn new(scene: &'a Scene, rng: &'a mut Pcg32, stats: &'a mut Stats) -> Self {
        Context::for_sample(scene, rng, stats, CameraSample::independent())
    }

    /// A context for camera sample `sample`, falling back to `rng` past its table.
    pub fn for_sample(scene: &'a Scene, rng: &'a mut Pcg32, stats: &'a mut Stats, sample: CameraSample) -> Self {
        Context {
            scene,
            rng,
            sample,
            stats,
            groups: None,
        }
    }

    /// One value of table row `dim` (the generator's next under the independent sampler).
    #[inline]
    pub fn get1d(&mut self, dim: Dim) -> f32 {
        self.sample.get1d(self.rng, dim)
    }

    /// One 2D value of table row `dim`.
    #[inline]
    pub fn get2d(&mut self, dim: Dim) -> Vec2 {
        self.sample.get2d(self.rng, dim)
    }

    /// The next stream of row `dim`, `None` under the independent sampler.
    #[inline]
    pub fn stream(&mut self, dim: Dim) -> Option<Stream> {
        self.sample.stream(dim)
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

/// The 2D sample for a light sample of `light`: a fresh [`Dim::LightPosition`] value for an
/// area light, nothing drawn (zero) for a delta light, so scenes without area lights draw
/// exactly the values they drew before.
#[inline]
pub fn light_u(ctx: &mut Context, light: &crate::light::Light) -> glam::Vec2 {
    if light.is_delta() {
        glam::Vec2::ZERO
    } else {
        ctx.get2d(Dim::LightPosition)
    }
}

/// The light samples of one shading point toward one light: `[render] light_samples`
/// stratified 2D values ([`crate::sampling::light_net`]) of one [`Dim::LightPosition`] stream
/// for an area light, one zero value (nothing drawn) for a delta light. With one light sample
/// the values are [`light_u`]'s.
pub struct LightDraws {
    stream: Option<crate::sampling::Stream>,
    count: u32,
    delta: bool,
}

impl LightDraws {
    /// The draws toward `light` from one point (takes the row's next stream for an area light).
    #[inline]
    pub fn new(ctx: &mut Context, light: &crate::light::Light) -> Self {
        if light.is_delta() {
            LightDraws {
                stream: None,
                count: 1,
                delta: true,
            }
        } else {
            LightDraws {
                stream: ctx.stream(Dim::LightPosition),
                count: ctx.scene.settings.light_samples,
                delta: false,
            }
        }
    }

    /// How many samples: `light_samples` for an area light, 1 for a delta light.
    #[inline]
    pub fn count(&self) -> u32 {
        self.count
    }

    /// Sample `j` of [`Self::count`].
    #[inline]
    pub fn get(&self, ctx: &mut Context, j: u32) -> glam::Vec2 {
        if self.delta {
            glam::Vec2::ZERO
        } else {
            crate::sampling::light_net::light_value(self.stream.as_ref(), 0, j, self.count, ctx.rng)
        }
    }
}

/// The light samples of `light` that reach a surface point `p` from above: its
/// [`LightDraws`] (`light_samples` stratified ones for an area light), each passed to `visit`
/// with `cos = wi . ns > 0` and the weight `1 / N`, where `wi` is also above the geometric
/// normal `n` (so smooth normals never let light in from behind a facet). Shadowing is the
/// visitor's: surfaces and the dipole's irradiance points weigh the sample before tracing it.
#[inline]
pub fn facing_light_samples(
    ctx: &mut Context,
    light: &crate::light::Light,
    p: glam::Vec3,
    n: glam::Vec3,
    ns: glam::Vec3,
    mut visit: impl FnMut(&mut Context, &crate::light::LightSample, f32, f32),
) {
    let draws = LightDraws::new(ctx, light);
    let inv_n = 1.0 / draws.count() as f32;
    for j in 0..draws.count() {
        let u = draws.get(ctx, j);
        let Some(ls) = light.sample(p, u) else { continue };
        let cos = ls.wi.dot(ns);
        if cos <= 0.0 || ls.wi.dot(n) <= 0.0 {
            continue;
        }
        visit(ctx, &ls, cos, inv_n);
    }
}
