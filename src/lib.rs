//! translucent: a CPU renderer for translucent materials (skin, wax, marble, milk, leaves).
//!
//! # Pipeline
//! The stages and the layering between them are described in `ARCHITECTURE.md`.
//! 1. [`scene`]: a TOML file is parsed into [`scene::desc`] (serde mirror, defaults filled),
//!    validated and built into a [`scene::Scene`]; errors name file, line and key. Each
//!    object owns its [`medium::Medium`]. Shapes are analytic spheres and planes or triangle
//!    meshes with a BVH ([`geometry`]). Building computes nothing a pixel needs.
//! 2. [`prepare`]: procedural fields (fbm density, colour function) are replaced by baked
//!    sparse brick grids ([`field::grid`], `--cache auto`), then the fast integrator's state is
//!    built from them: per light and translucent object a light cache
//!    ([`integrator::light_cache`], `--light-cache auto`) and the dipole irradiance clouds.
//! 3. [`render`]: pixels in parallel, each with its own seeded [`sampling::Pcg32`] and, under
//!    the default Sobol sampler, Owen-scrambled Sobol streams per camera sample
//!    ([`sampling`]), so images are identical for any thread count; it reads a
//!    [`prepare::Prepared`] and nothing else.
//! 4. [`integrator`]: camera paths split at dielectric boundaries ([`medium::fresnel`]); inside
//!    a medium the refracted ray is marched ([`integrator::single_scatter`]) and each light's
//!    contribution comes from its light cache or from the shared light connection
//!    ([`integrator::light_connection`]: a shadow march through the density, Fresnel at the
//!    exit, the rest of the scene through [`integrator::visibility`]), with Henyey-Greenstein
//!    phase ([`medium::phase`]). Materials with `multiple_scattering = "dipole"` add Jensen et
//!    al. 2001's dipole ([`integrator::dipole_points`], [`integrator::octree`]). The Monte
//!    Carlo reference ([`integrator::reference`](mod@integrator::reference), `--integrator
//!    reference`) checks both.
//! 5. [`image`]: EXR with layers (combined, surface, single, multiple, other) and sRGB PNG.
//!
//! [`preview`] is the logic of `translucent preview`'s live window without the window: the
//! pass schedule, the watched input files and the render thread that restarts on a save.
//!
//! [`vdb`] (the `translucent-vdb` crate) reads and writes OpenVDB files with every size
//! bounded by the file's length.
//!
//! # Conventions
//! - Linear RGB ([`spectrum::Rgb`]); coefficients in inverse scene units.
//! - `wo`, `wi` point away from the scattering point; HG `g > 0` is forward scattering (the
//!   paper uses the opposite sign; see [`medium::phase`]).
//! - Fields are evaluated in object space (world minus object origin). Grid voxel `(i, j, k)`
//!   sits at index point `(i, j, k)` (OpenVDB), with an explicit world-from-index transform.
//! - Randomness is explicit: sample values are arguments, drawn from a per-pixel generator.

#![deny(missing_docs)]

pub mod camera;
pub(crate) mod error;
pub mod field;
pub mod geometry;
pub mod image;
pub mod info;
pub mod integrator;
pub mod light;
pub mod medium;
pub mod memory;
pub mod prepare;
pub mod preview;
pub mod progressive;
pub mod quadrature;
pub mod render;
pub mod render_header;
pub mod sampling;
pub mod scene;
pub mod spectrum;
pub mod stats;
pub mod texture;
/// An error and its chain of sources as one line, `outer: inner: innermost` (what the CLI
/// prints after `error: `, anyhow's `{:#}`): the Python module's exception messages.
pub use error::chain as error_chain;
/// The OpenVDB reader and writer (the `translucent-vdb` crate of this workspace).
pub use translucent_vdb as vdb;
