//! translucent: a CPU renderer for translucent materials (skin, wax, marble, milk, leaves).
//!
//! # Pipeline
//! 1. [`scene`]: a TOML file is parsed into [`scene::desc`] (serde mirror, defaults filled),
//!    validated and built into a render-ready [`scene::Scene`]; errors name file, line and key.
//!    Shapes are analytic spheres and planes or triangle meshes with a BVH ([`geometry`]).
//! 2. [`cache`]: every procedural field (fbm density, colour function) of every translucent
//!    object is baked once into a sparse brick grid ([`field::grid`]) and the renderer samples
//!    it trilinearly instead of calling noise (`--cache auto`, the default; `off` for the
//!    paper's way); `.tcache` files are keyed by everything that determines their values.
//! 3. [`render`]: pixels in parallel, each with its own seeded [`sampling::Pcg32`], so images
//!    are identical for any thread count.
//! 4. [`integrator`]: camera paths split at dielectric boundaries ([`medium::fresnel`]); inside
//!    a medium the refracted ray is marched ([`integrator::single_scatter`]) with shadow rays
//!    to every light through the density field ([`field`]), Henyey-Greenstein phase
//!    ([`medium::phase`]) and Beer-Lambert attenuation; shadows through the rest of the scene
//!    come from [`integrator::visibility`]. Materials with `multiple_scattering = "dipole"`
//!    add Jensen et al. 2001's dipole at the entry point, summed over irradiance points built
//!    once per scene ([`integrator::dipole_points`], [`integrator::octree`]). The brute-force
//!    Monte Carlo reference ([`integrator::reference`](mod@integrator::reference), `--integrator reference`) checks both.
//! 5. [`image`]: EXR with layers (combined, surface, single, multiple, other) and sRGB PNG.
//!
//! [`vdb`] reads and writes OpenVDB files with every size bounded by the file's length.
//!
//! # Conventions
//! - Linear RGB ([`spectrum::Rgb`]); coefficients in inverse scene units.
//! - `wo`, `wi` point away from the scattering point; HG `g > 0` is forward scattering (the
//!   paper uses the opposite sign; see [`medium::phase`]).
//! - Fields are evaluated in object space (world minus object origin). Grid voxel `(i, j, k)`
//!   sits at index point `(i, j, k)` (OpenVDB), with an explicit world-from-index transform.
//! - Randomness is explicit: sample values are arguments, drawn from a per-pixel generator.

pub mod camera;
pub mod error;
pub mod field;
pub mod geometry;
pub mod image;
pub mod integrator;
pub mod light;
pub mod medium;
pub mod memory;
pub mod prepare;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod spectrum;
pub mod stats;
/// The OpenVDB reader and writer (the `translucent-vdb` crate of this workspace).
pub use translucent_vdb as vdb;
