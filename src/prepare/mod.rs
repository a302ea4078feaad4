//! The prepare stage: from a validated [`Scene`] to everything the renderer reads, computed
//! once, before any pixel (pbrt-v4's `cpu/render.cpp`: create the scene, then the
//! integrator's preprocess, then render; Tungsten's `TraceableScene::prepareForRender`).
//!
//! In order, on the caller's rayon pool:
//! 1. **Field caches** ([`field_cache`]): every procedural density and colour field of every
//!    object's medium is replaced by its baked grid, loaded from the cache folder or baked
//!    (`--cache auto|off|DIR`).
//! 2. **The integrator's state**, for the fast integrator: the light caches ([`light_cache`]:
//!    per light and translucent object, what the light delivers to every point of the medium,
//!    `--light-cache auto|off|DIR`), and the dipole irradiance clouds
//!    ([`crate::integrator::dipole_points`]; their points' powers kept in the light-cache
//!    folder by [`dipole_cache`]), and the multiple-scattering caches
//!    ([`ms_cache`], `multiple_scattering = "cache"`, in the light-cache folder); all computed
//!    from the fields of step 1, so they see the same density the render does.
//!
//! The result, [`Prepared`], is read-only: [`crate::render`] renders it. Building a scene
//! ([`crate::scene::build`]) does none of this, so `translucent info` never prepares.

pub mod cache_folder;
pub mod dipole_cache;
pub mod error;
pub mod field_cache;
pub mod light_cache;
pub mod light_cache_survey;
pub mod ms_cache;
pub mod vdb_files;

use std::sync::atomic::{AtomicU64, Ordering};

use crate::geometry::Ray;
use crate::integrator::{Context, FastIntegrator, Integrator, Layers};
use crate::sampling::Pcg32;
use crate::scene::Scene;
use crate::spectrum::Rgb;
use crate::stats::Stats;

pub use error::{PrepareError, PrepareResult};
pub use field_cache::{default_dir, BakeProgress, CacheMode, FieldReport, FieldRole};

/// Which integrator to prepare.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum IntegratorKind {
    /// Single scattering by marching, plus the dipole where materials ask for it.
    #[default]
    Fast,
    /// The brute-force volumetric path tracer, with at most `max_scatter` scattering events.
    Reference {
        /// Scattering events per path (`u32::MAX`: unlimited; 1: single scattering only).
        max_scatter: u32,
    },
}

/// Options of [`prepare`].
pub struct PrepareOptions<'a> {
    /// Where field caches come from.
    pub cache: CacheMode,
    /// Re-bake every cache even when a matching one exists (`translucent bake`).
    pub force_bake: bool,
    /// Bake progress.
    pub progress: BakeProgress<'a>,
    /// The integrator whose state to build.
    pub integrator: IntegratorKind,
    /// Where light caches come from (fast integrator only).
    pub light_cache: CacheMode,
}

impl Default for PrepareOptions<'_> {
    /// Procedural fields and no light caches (no cache files read or written), the fast
    /// integrator.
    fn default() -> Self {
        PrepareOptions {
            cache: CacheMode::Off,
            force_bake: false,
            progress: None,
            integrator: IntegratorKind::Fast,
            light_cache: CacheMode::Off,
        }
    }
}

/// A scene with its caches in place and its integrator's state built: what the renderer reads.
#[derive(Clone, Debug)]
pub struct Prepared {
    scene: Scene,
    integrator: Integrator,
    fields: Vec<FieldReport>,
    lights: Vec<light_cache::LightReport>,
    multiple: Vec<ms_cache::MsReport>,
    dipoles: Vec<dipole_cache::DipoleReport>,
}

/// How many times the prepare stage (or its field step) has run in this process: a timing-free check that a
/// command (`translucent info`) does no preparation work.
static RUNS: AtomicU64 = AtomicU64::new(0);

/// The number of [`prepare`] and [`prepare_fields`] calls in this process so far.
pub fn runs() -> u64 {
    RUNS.load(Ordering::Relaxed)
}

/// Prepares `scene` per `opts` on the current rayon pool (see the module docs).
pub fn prepare(mut scene: Scene, opts: &PrepareOptions) -> PrepareResult<Prepared> {
    let fields = prepare_fields(&mut scene, opts)?;
    let (mut lights, mut multiple, mut dipoles) = (Vec::new(), Vec::new(), Vec::new());
    let integrator = match opts.integrator {
        IntegratorKind::Fast => {
            let (caches, reports) = light_cache::apply(&scene, &opts.light_cache, opts.force_bake, opts.progress)?;
            lights = reports;
            let (ms, ms_reports) = ms_cache::apply(&scene, &caches, &opts.light_cache, opts.force_bake, opts.progress)?;
            multiple = ms_reports;
            let (clouds, dipole_reports) = dipole_cache::apply(&scene, &opts.light_cache, opts.force_bake)?;
            dipoles = dipole_reports;
            let mut fast = FastIntegrator::default();
            fast.set_dipoles(clouds);
            fast.set_light_caches(caches);
            fast.set_ms_caches(ms);
            Integrator::Fast(fast)
        }
        IntegratorKind::Reference { max_scatter } => Integrator::Reference { max_scatter },
    };
    Ok(Prepared {
        scene,
        integrator,
        fields,
        lights,
        multiple,
        dipoles,
    })
}

/// Step 1 alone: puts baked caches in place of `scene`'s procedural fields per `opts` (what
/// `translucent bake` does); returns what happened to each field.
pub fn prepare_fields(scene: &mut Scene, opts: &PrepareOptions) -> PrepareResult<Vec<FieldReport>> {
    RUNS.fetch_add(1, Ordering::Relaxed);
    field_cache::apply(
        scene,
        &field_cache::ApplyOptions {
            mode: opts.cache.clone(),
            force: opts.force_bake,
            progress: opts.progress,
            read_only: false,
        },
    )
}

impl Prepared {
    /// `scene` prepared for the fast integrator with its fields as they are (procedural, no
    /// cache files): what tests and benchmarks of the integrators use.
    pub fn procedural(scene: Scene) -> Prepared {
        prepare(scene, &PrepareOptions::default()).expect("preparing without caches does no I/O")
    }

    /// `scene` prepared for `integrator` with its fields as they are.
    pub fn procedural_with(scene: Scene, integrator: IntegratorKind) -> Prepared {
        let opts = PrepareOptions {
            integrator,
            ..Default::default()
        };
        prepare(scene, &opts).expect("preparing without caches does no I/O")
    }

    /// The scene, with baked grids in place of its procedural fields.
    #[inline]
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The integrator with its state.
    #[inline]
    pub fn integrator(&self) -> &Integrator {
        &self.integrator
    }

    /// The integrator, to replace parts of its state (tests and measurements).
    pub fn integrator_mut(&mut self) -> &mut Integrator {
        &mut self.integrator
    }

    /// What happened to each cached field: loaded, baked or re-baked, and why.
    pub fn field_reports(&self) -> &[FieldReport] {
        &self.fields
    }

    /// What happened to each light cache: loaded, baked or re-baked, and why.
    pub fn light_reports(&self) -> &[light_cache::LightReport] {
        &self.lights
    }

    /// What happened to each multiple-scattering cache: loaded, baked or re-baked, and why.
    pub fn ms_reports(&self) -> &[ms_cache::MsReport] {
        &self.multiple
    }

    /// What happened to each dipole cloud: loaded, computed or re-computed, and why.
    pub fn dipole_reports(&self) -> &[dipole_cache::DipoleReport] {
        &self.dipoles
    }

    /// Radiance along the camera ray `ray`, by layer.
    pub fn trace(&self, ray: &Ray, rng: &mut Pcg32, stats: &mut Stats) -> Layers {
        let mut ctx = Context::new(&self.scene, rng, stats);
        self.integrator.trace(&mut ctx, ray)
    }

    /// The single-scattering radiance of the first translucent hit along `ray`, for tests and
    /// benchmarks that need one shaded point.
    pub fn shade_point(&self, ray: &Ray, rng: &mut Pcg32, stats: &mut Stats) -> Rgb {
        self.trace(ray, rng, stats).single
    }
}
