//! The dimension table: which use of a camera sample draws from which Sobol stream.
//!
//! Each row is one use of random numbers. Under the Sobol sampler a use gets a stream of its
//! own ([`super::Stream`]): a scrambled Sobol sequence over the pixel's sample indices,
//! seeded by (pixel, row, how many times this camera sample has used the row before), and
//! within a stream the values of one use are *padded* by an index (a stratum, a light and a
//! point), each pad its own scramble (Burley 2020, section 4; pbrt-v4's
//! `PaddedSobolSampler`). So every value is stratified over the pixel's samples, values of
//! different rows and pads are independent, and a use that happens a variable number of times
//! (a second view segment after an internal reflection, the reference's later bounces) simply
//! takes the row's next stream.
//!
//! | row | values | pad | where |
//! |---|---|---|---|
//! | [`Dim::Pixel`] | 2D: position in the pixel | none | `render::render_pixel` |
//! | [`Dim::ViewJitter`] | 1D: jitter of each view stratum | stratum `k` | `integrator::single_scatter` |
//! | [`Dim::Equiangular`] | 1D: jitter of each equiangular stratum | light `i`, stratum `m` | `integrator::single_scatter` |
//! | [`Dim::ShadowOffset`] | 1D: offset of each shadow march | light `i`, point | `integrator::single_scatter` |
//! | [`Dim::ExitChoice`] | 1D: reflect or refract at an exit | none | `integrator::path` |
//! | [`Dim::Boundary`] | 1D: reflect or refract at a boundary | none | `integrator::reference` |
//! | [`Dim::Hero`] | 1D: the hero channel of a chromatic medium | none | `integrator::reference` |
//! | [`Dim::Direction`] | 2D: HG scattering direction | none | `integrator::reference` |
//! | [`Dim::Roulette`] | 1D: Russian roulette | none | `integrator::reference` |
//! | [`Dim::LightPosition`] | 2D: the point sampled on an area (sphere, rectangle) light, or the environment's direction, `N` per pad | light `i`, point (`single_scatter`); none elsewhere | `integrator::single_scatter`, `surface`, `dipole_points`, `reference` |
//! | [`Dim::Highlight`] | 2D: the GGX lobe sample of a rough boundary's highlight, where the scene has an area light | none | `integrator::surface` |
//! | [`Dim::Microfacet`] | 2D: the visible microfacet normal of a crossing of a rough refractive boundary (`roughness > 0`, `eta != 1`) | none | `integrator::path`, `reference`, `reference_hit` |
//!
//! [`Dim::LightPosition`] is drawn only for area lights, so scenes with point and
//! directional lights alone draw exactly the values they drew before it existed. Where the fast
//! path takes `N = render.light_samples` shadow rays per point, the `N` values of one pad are a
//! block of `N` consecutive points of the pad's Sobol sequence, `s N .. s N + N - 1` for sample
//! `s` ([`super::light_net`]: a (0, m, 2)-net per sample for `N = 2^m`), and the `N` shadow
//! offsets of [`Dim::ShadowOffset`] are the same block's first dimension; `N = 1` is the
//! stream's own value, as before.
//!
//! Past the table's end, values come from the pixel's PCG32 stream under either sampler:
//! the reference's delta and ratio tracking (a variable number of values per flight), the
//! shadow marches through other objects (`integrator::visibility`), the light-cache bake, and
//! the Sobol sequence's own end: sample indices from 2^16 on (the `sobol_burley` crate's
//! limit) draw every value from the PCG32 stream, as the independent sampler does.

/// One row of the dimension table (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dim {
    /// 2D position of the camera sample in its pixel.
    Pixel,
    /// Jitter of each stratum of a view segment, padded by the stratum.
    ViewJitter,
    /// Jitter of each equiangular stratum, padded by light and stratum.
    Equiangular,
    /// Offset of each shadow march from a view segment, padded by light and point.
    ShadowOffset,
    /// Reflect-or-refract choice where the fast path's view segment leaves the medium.
    ExitChoice,
    /// Reflect-or-refract choice of the reference at a boundary.
    Boundary,
    /// The reference's hero channel in a chromatic medium.
    Hero,
    /// The reference's 2D HG direction sample.
    Direction,
    /// The reference's Russian roulette.
    Roulette,
    /// The 2D sample of a point on an area light (or a direction of the environment), padded
    /// by light and point.
    LightPosition,
    /// The 2D visible-normal sample of a rough boundary's highlight (drawn only in scenes
    /// with a sphere or rectangle light).
    Highlight,
    /// The 2D visible-normal sample of a crossing of a rough refractive boundary
    /// ([`crate::medium::rough_dielectric`]; drawn only where `roughness > 0` and `eta != 1`,
    /// so smooth and index-matched scenes draw what they drew before).
    Microfacet,
}

impl Dim {
    /// Rows in the table.
    pub const COUNT: usize = 12;

    /// The row's index, 0 to [`Dim::COUNT`] - 1.
    #[inline]
    pub fn index(self) -> usize {
        self as usize
    }
}
