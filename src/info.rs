//! The text of `translucent info SCENE.toml` ([`scene_info`]): the validated scene with every
//! default filled in (as TOML), what the build derived (a preset's or a look's coefficients, a
//! light's area and power, the environment), and the estimated work of a render
//! ([`estimate_work`], from one primary ray per pixel) with the light caches it would use.
//!
//! The binary prints it (`src/cli/info.rs`) and the Python module returns it (`Scene.info()`),
//! so both say the same. It reads a built [`LoadedScene`] and prepares nothing: no cache is baked
//! and no dipole irradiance computed. The binary also names the cache folder
//! ([`scene_info_with_caches`]): light caches already there are read to say what share of
//! their cells is above the interpolation error bound and whether the auto rule uses them.

use std::fmt::{self, Write as _};

use glam::Vec2;

use crate::integrator::single_scatter::equiangular_samples;
use crate::light::Light;
use crate::sampling::ViewSampling;
use crate::scene::desc::{MaterialDesc, SceneDesc};
use crate::scene::{LoadedScene, Scene, StepRule};

/// The validated description could not be written as TOML.
#[derive(Debug, thiserror::Error)]
#[error("cannot write the validated scene as TOML")]
pub struct InfoError(#[source] pub toml::ser::Error);

/// Why [`scene_info`] failed: the description as TOML, or the text (which cannot fail for a
/// `String`, but `write!` says it may).
#[derive(Debug, thiserror::Error)]
enum TextError {
    #[error(transparent)]
    Toml(#[from] InfoError),
    #[error("cannot format the scene information")]
    Fmt(#[from] fmt::Error),
}

/// The text `translucent info` prints for a built scene (each line ending in a newline).
pub fn scene_info(loaded: &LoadedScene) -> Result<String, InfoError> {
    scene_info_with_caches(loaded, None)
}

/// [`scene_info`], and where `cache_dir` is given, what the light caches already there would
/// do ([`crate::prepare::light_cache_survey`]: each one's share of cells above the
/// interpolation error bound, and whether the auto rule uses it). Bakes nothing.
pub fn scene_info_with_caches(loaded: &LoadedScene, cache_dir: Option<&std::path::Path>) -> Result<String, InfoError> {
    match write_info(loaded, cache_dir) {
        Ok(text) => Ok(text),
        Err(TextError::Toml(e)) => Err(e),
        Err(TextError::Fmt(_)) => unreachable!("writing to a String does not fail"),
    }
}

fn write_info(loaded: &LoadedScene, cache_dir: Option<&std::path::Path>) -> Result<String, TextError> {
    let mut out = String::new();
    let text = toml::to_string(&with_step_defaults(&loaded.desc, &loaded.scene)).map_err(InfoError)?;
    writeln!(out, "# validated scene, every default filled in")?;
    writeln!(out, "{text}")?;
    print_derived_coefficients(&mut out, &loaded.desc, &loaded.scene)?;
    let rails = crate::scene::guard_rails::guard_rails(&loaded.desc, &loaded.scene);
    if !rails.is_empty() {
        writeln!(
            out,
            "# guard rails: values far outside the usual (render and bake print them as warnings)"
        )?;
        for r in &rails {
            writeln!(out, "#   warning: {r}")?;
        }
    }
    print_light_info(&mut out, &loaded.scene)?;
    print_multiple_info(&mut out, &loaded.desc, &loaded.scene)?;
    print_step_info(&mut out, &loaded.scene)?;
    print_environment(&mut out, &loaded.scene)?;
    let w = estimate_work(&loaded.scene);
    writeln!(out, "# estimated work (from one primary ray per pixel)")?;
    writeln!(
        out,
        "#   shaded points        {} ({} pixels x {} spp hitting a translucent object)",
        thousands(w.shaded_points),
        thousands(w.pixels_hit),
        loaded.scene.settings.spp
    )?;
    writeln!(out, "#   view steps / point   {:.1}", w.view_steps)?;
    writeln!(out, "#   shadow steps / ray   {:.1}", w.shadow_steps)?;
    writeln!(out, "#   lights               {}", loaded.scene.lights.len())?;
    writeln!(
        out,
        "#   light samples        {} stratified shadow ray(s) per view step and surface point toward each marched area light \
         (render.light_samples; delta lights take one)",
        loaded.scene.settings.light_samples
    )?;
    writeln!(
        out,
        "#   density evaluations  {} = shaded points x (1 + view steps x (1 + shadow steps x lights) + equiangular points x (1 + shadow steps)), \
         {:.0} per shaded point (the 1: the density where the view march enters; what `render --stats` counts)",
        thousands(w.total_evals as u64),
        w.evals_per_point
    )?;
    let scene = &loaded.scene;
    // Area and environment lights have no (D, B) light cache: SH-cached or marched.
    let delta = scene.lights.iter().filter(|l| l.is_delta()).count();
    // Equiangular points go toward delta lights with a position (points) and area lights.
    let aimed = |l: &&Light| l.equiangular_centre().is_some();
    let points = scene.lights.iter().filter(aimed).filter(|l| l.is_delta()).count();
    let spheres = scene.lights.iter().filter(aimed).filter(|l| !l.is_delta()).count();
    let eq_delta = if points + spheres > 0 {
        w.equiangular_points * points as f64 / (points + spheres) as f64
    } else {
        0.0
    };
    let light_lookups = w.view_steps * delta as f64 + eq_delta;
    let marches = if scene.lights.len() > delta {
        "shadow marches for the area and environment lights only (an SH-cached one adds a lookup per view step instead, below)"
    } else {
        "no shadow march"
    };
    writeln!(
        out,
        "#   with light caches    {light_lookups:.0} light-cache lookups per shaded point (view steps x lights + equiangular points, \
         {:.2} % of the {:.0} above) plus {:.0} density and colour lookups, {marches} \
         (render --light-cache auto, the default)",
        if w.evals_per_point > 0.0 {
            100.0 * light_lookups / w.evals_per_point
        } else {
            0.0
        },
        w.evals_per_point,
        2.0 * w.view_steps
    )?;
    for (i, o) in scene.objects().iter().enumerate() {
        if o.medium().is_none() || scene.lights.is_empty() {
            continue;
        }
        let Some(bounds) = o.shape().origin_bounds() else {
            continue;
        };
        let res = scene.settings.light_cache_resolution;
        let h = crate::prepare::light_cache::voxel_size(res, o.shape());
        let (index_min, dims) = crate::field::grid::bake::index_range(&bounds, h);
        let bricks = (dims + glam::UVec3::splat(7)) / 8;
        let origin = o.shape().object_origin();
        let mut needed = 0u64;
        for z in 0..bricks.z as i32 {
            for y in 0..bricks.y as i32 {
                for x in 0..bricks.x as i32 {
                    let lo = index_min + glam::IVec3::new(x, y, z) * 8;
                    let b = crate::geometry::Aabb::new(
                        (lo - glam::IVec3::ONE).as_vec3() * h,
                        (lo + glam::IVec3::splat(8)).as_vec3() * h,
                    );
                    needed += o.shape().overlaps_box(&b.translated(origin)) as u64;
                }
            }
        }
        let exact = o
            .medium()
            .is_some_and(|m| crate::integrator::light_connection::exact_for(scene, i, m));
        let rough = o
            .medium()
            .is_some_and(|m| crate::integrator::rough_connection::rough_for(scene, i, m));
        let lobe = o.medium().is_some_and(|m| {
            crate::integrator::rough_lobe_cache::integrates_the_lobe(
                crate::medium::rough_dielectric::RoughDielectric::of(m),
            )
        });
        // Under the exact connection a delta light's cache has a second grid, its directions.
        let grids = if exact { 2 } else { 1 };
        let bytes = grids * (needed * 512 * 16 + bricks.x as u64 * bricks.y as u64 * bricks.z as u64 * 4);
        let delta = scene.lights.iter().filter(|l| l.is_delta()).count();
        if delta > 0 {
            writeln!(
                out,
                "#   light caches         object {i}: one per light ({}){}, each a {} x {} x {} voxel grid \
             (light_cache_resolution {res}) of at most {} bricks, about {} bytes in memory and on disk",
                delta,
                if rough && lobe {
                    " of the exact connection with the rough boundary's transmission lobe integrated at each voxel \
                     (64 directions; two grids: (D, B) and the lobe's mean direction)"
                } else if rough {
                    " of the exact connection with the rough boundary's share of each path's transmission (two \
                     grids: (D, B) and the paths' directions)"
                } else if exact {
                    " of the exact connection (two grids: (D, B) and the paths' directions)"
                } else {
                    ""
                },
                bricks.x * 8,
                bricks.y * 8,
                bricks.z * 8,
                thousands(needed),
                thousands(bytes)
            )?;
        }
        let sh = crate::integrator::sh_light_cache::ShSettings::default();
        for (l, _) in scene.lights.iter().enumerate().filter(|(_, l)| !l.is_delta()) {
            if rough {
                writeln!(
                    out,
                    "#   light caches         object {i}, light {l}: marched ({} shadow ray(s) per view step): an area \
                     light's connection through a rough refractive boundary (roughness > 0) is not cached",
                    scene.settings.light_samples
                )?;
                continue;
            }
            if exact {
                writeln!(
                    out,
                    "#   light caches         object {i}, light {l}: marched ({} shadow ray(s) per view step): the exact \
                     connection through a refractive boundary has no SH cache",
                    scene.settings.light_samples
                )?;
                continue;
            }
            let Some(c) = crate::integrator::sh_light_cache::choose(scene, i, l, &sh) else {
                continue;
            };
            if c.cached {
                writeln!(
                    out,
                    "#   light caches         object {i}, light {l}: SH light cache (band {}, {} light samples per voxel, \
                     {} grids at resolution {}): source half-angle {:.1} deg{}, g = {}, predicted truncation error {:.1} % \
                     (bound {:.0} %), {:.2} optical depths per voxel (bound {}); looked up once per view step, no shadow rays",
                    sh.order,
                    sh.samples,
                    sh.grids(),
                    res.min(sh.max_resolution),
                    c.theta.to_degrees(),
                    compact(c.compact_fraction),
                    c.g,
                    100.0 * c.predicted_error,
                    100.0 * sh.max_error,
                    c.voxel_optical_depth,
                    sh.max_voxel_optical_depth
                )?;
            } else {
                writeln!(
                    out,
                    "#   light caches         object {i}, light {l}: marched ({} shadow ray(s) per view step): source half-angle \
                     {:.1} deg{}, g = {}: {}",
                    scene.settings.light_samples,
                    c.theta.to_degrees(),
                    compact(c.compact_fraction),
                    c.g,
                    c.why_marched(&sh)
                )?;
            }
        }
    }
    for s in cache_dir
        .map(|d| crate::prepare::light_cache_survey::survey(scene, d))
        .unwrap_or_default()
    {
        writeln!(out, "#   light caches         {}", s.describe())?;
    }
    Ok(out)
}

/// `1234567` as `1,234,567`.
pub fn thousands(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, ch) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(ch);
    }
    out
}

/// The SH rule's note on a light's compact part (a sun in a sky), empty where none was modelled.
fn compact(fraction: f32) -> String {
    if fraction > 0.0 {
        format!(
            " (a compact part holding {:.0} % of its light bounded apart)",
            100.0 * fraction
        )
    } else {
        String::new()
    }
}

/// The environment light, if any, as a comment: its map's size or its constant radiance, the
/// rotation and the mean radiance over the sphere (what lights a white furnace).
fn print_environment(out: &mut String, scene: &Scene) -> fmt::Result {
    for (i, l) in scene.lights.iter().enumerate() {
        let Some(env) = l.environment() else { continue };
        let what = match (env.map_size(), env.constant_radiance()) {
            (Some((w, h)), _) => format!("a {w} x {h} lat-long map"),
            (None, Some(c)) => format!("constant radiance {:?}", c.to_array()),
            (None, None) => unreachable!("an environment is a map or a constant"),
        };
        let rotated = match env.map_size() {
            Some(_) => match env.rotation_deg().to_array() {
                [0.0, y, 0.0] => format!(", rotated {y} degrees about +Y"),
                [x, y, z] => format!(", rotated {x}, {y}, {z} degrees about X, then Y, then Z"),
            },
            None => String::new(),
        };
        writeln!(
            out,
            "# environment light {i} ({:?}, light group light_{}; seen directly in the background group): {what}{rotated}, \
             mean radiance {:?} W/(sr unit^2), importance sampled{}",
            scene.light_name(i),
            scene.light_name(i),
            env.mean_radiance().to_array(),
            if env.map_size().is_some() {
                " by luminance x sin(theta)"
            } else {
                " uniformly over the sphere"
            }
        )?;
    }
    Ok(())
}

/// The coefficients of each translucent material given by a `preset` or by the look
/// (`diffuse_reflectance` + `mean_free_path`), as comments: what the renderer uses.
fn print_derived_coefficients(out: &mut String, desc: &SceneDesc, scene: &Scene) -> fmt::Result {
    for (name, m) in &desc.materials {
        let MaterialDesc::Translucent(t) = m else { continue };
        let how = if t.preset.is_some() {
            "preset and preset_scale give"
        } else if t.diffuse_reflectance.is_some() {
            "diffuse_reflectance and mean_free_path invert to"
        } else {
            continue;
        };
        let Some(tr) = scene
            .material_names
            .iter()
            .position(|n| n == name)
            .and_then(|i| scene.materials[i].translucent())
        else {
            continue;
        };
        let (a, s) = (tr.sigma_a(), tr.sigma_s());
        writeln!(
            out,
            "# materials.{name}: {how} sigma_a = [{:.6}, {:.6}, {:.6}], sigma_s = [{:.6}, {:.6}, {:.6}] (per scene unit), eta = {}",
            a.x,
            a.y,
            a.z,
            s.x,
            s.y,
            s.z,
            tr.eta()
        )?;
    }
    Ok(())
}

/// Which diffusion profile serves a material with `multiple_scattering = profile` and index
/// `eta`, and why: the scene asked for it by name (no model is ever put in another's place);
/// for the dipole, whether the table would hold its `eta` (issue 29).
fn profile_choice(profile: crate::medium::MultipleScattering, eta: f32) -> String {
    use crate::medium::MultipleScattering;
    let table = crate::medium::profile_table::embedded().covers(eta);
    let key = profile.key();
    match profile {
        MultipleScattering::Dipole => match table {
            Ok(_) => format!(
                "the dipole (Jensen et al. 2001), as asked (multiple_scattering = \"{key}\"); the profile table \
                 covers eta {eta}, so \"tabulated\" would give the Monte Carlo profile (docs/dipole.md)"
            ),
            Err(e) => format!(
                "the dipole (Jensen et al. 2001), as asked (multiple_scattering = \"{key}\"); \"tabulated\" is not \
                 available here: {e}"
            ),
        },
        MultipleScattering::Tabulated => format!(
            "the tabulated profile (the project's Monte Carlo, eta {eta}), as asked (multiple_scattering = \"{key}\")"
        ),
        MultipleScattering::Burley => format!(
            "Burley's normalized diffusion with the table's albedo (eta {eta}), as asked \
             (multiple_scattering = \"{key}\")"
        ),
        MultipleScattering::None | MultipleScattering::Cache => key.to_string(),
    }
}

/// Per translucent object, which multiple-scattering model serves it; for the cache, its grid,
/// paths and band, and the rule's figure (the optical depth per voxel against
/// [`crate::integrator::ms_cache::MAX_VOXEL_OPTICAL_DEPTH`]).
fn print_multiple_info(out: &mut String, desc: &SceneDesc, scene: &Scene) -> fmt::Result {
    use crate::integrator::ms_cache::{coarse_advice, grids_per_light, voxel_optical_depth, MAX_VOXEL_OPTICAL_DEPTH};
    use crate::medium::MultipleScattering;
    for (i, o) in scene.objects().iter().enumerate() {
        let Some(m) = o.medium() else { continue };
        let model = match m.multiple() {
            MultipleScattering::None => "none (single scattering only)".to_string(),
            MultipleScattering::Cache => "the multiple-scattering cache".to_string(),
            profile => format!(
                "{}, hierarchically over irradiance points",
                profile_choice(profile, m.eta())
            ),
        };
        if m.multiple() != MultipleScattering::Cache {
            let points = crate::integrator::dipole_density::point_density(scene, i)
                .map(|d| format!(": {}", dipole_points_text(&d)))
                .unwrap_or_default();
            writeln!(out, "# multiple scattering   object {i}: {model}{points}")?;
            continue;
        }
        let c = scene.settings.ms_cache;
        let h = crate::prepare::light_cache::voxel_size(c.resolution, o.shape());
        let depth = voxel_optical_depth(m, h);
        let volume = matches!(
            desc.objects.get(i),
            Some(crate::scene::object::ObjectDesc::Volume { .. })
        );
        let verdict = if depth <= MAX_VOXEL_OPTICAL_DEPTH {
            "within the bound: the cache serves it".to_string()
        } else {
            coarse_advice(depth, c.resolution, volume)
        };
        writeln!(
            out,
            "# multiple scattering   object {i}: {model}, {} voxels across (ms_cache_resolution), {} paths per voxel, \
             band {} ({} grids per light, {} light(s)); baked once, shared by every frame; {:.2} optical depths per voxel \
             (bound {MAX_VOXEL_OPTICAL_DEPTH}): {verdict}",
            c.resolution,
            c.paths,
            c.order,
            grids_per_light(c.order),
            scene.lights.len(),
            depth
        )?;
    }
    Ok(())
}

/// Per translucent object, the view and shadow steps over its largest extent: the scene's
/// rule's and the derived ones ([`crate::integrator::step_density`]), and whether given ones
/// are too sparse.
fn print_step_info(out: &mut String, scene: &Scene) -> fmt::Result {
    use crate::integrator::step_density::{step_density, SPARSE_FRACTION};
    for i in 0..scene.objects().len() {
        let Some(d) = step_density(scene, i) else { continue };
        let key = |rule: StepRule, count: &'static str, length: &'static str| match rule {
            StepRule::Length(_) => length,
            _ => count,
        };
        let text = |derived: bool, n: u32, auto: u32, sparse: bool, key: &str| {
            if derived {
                format!("{n} (derived: {key} not given)")
            } else if sparse {
                format!("{n} ({key}), below {SPARSE_FRACTION} of the {auto} derived: too sparse for the medium (noisy)")
            } else {
                format!("{n} ({key}; {auto} derived)")
            }
        };
        writeln!(
            out,
            "# march steps          object {i}, over its {:.3} units (half for a shadow ray from inside): view {}, shadow {}",
            d.chord,
            text(
                d.view_derived,
                d.view,
                d.view_auto,
                d.view_is_sparse(),
                key(scene.settings.view, "render.view_steps", "render.view_step")
            ),
            text(
                d.shadow_derived,
                d.shadow,
                d.shadow_auto,
                d.shadow_is_sparse(),
                key(scene.settings.shadow, "render.shadow_steps", "render.shadow_step")
            ),
        )?;
    }
    Ok(())
}

/// An object's irradiance points, how they were chosen and how far apart they sit in reduced
/// mean free paths ([`crate::integrator::dipole_density`]).
fn dipole_points_text(d: &crate::integrator::dipole_density::PointDensity) -> String {
    use crate::integrator::dipole_density::{AUTO_MAX_POINTS, SPARSE_FACTOR};
    let how = if d.auto && d.points == AUTO_MAX_POINTS {
        format!(
            "derived (render.dipole_points not given), capped at {}",
            thousands(AUTO_MAX_POINTS as u64)
        )
    } else if d.auto {
        format!("derived (render.dipole_points not given): {} z_r apart", d.auto_spacing)
    } else {
        "render.dipole_points".to_string()
    };
    let verdict = if d.is_sparse() {
        format!(
            "above {} z_r on this shape: the multiple layer shows the points (blotchy)",
            SPARSE_FACTOR * d.auto_spacing
        )
    } else {
        "smooth".to_string()
    };
    format!(
        "{} points ({how}), {:.3} apart, {:.2} reduced mean free paths (z_r = {:.4}): {verdict}",
        thousands(d.points as u64),
        d.spacing,
        d.spacing_in_z_r(),
        d.z_r
    )
}

/// What each light is beyond its description, as comments ([`Light::info`]: for a rectangle,
/// its normal, area, sides, radiance and power).
fn print_light_info(out: &mut String, scene: &Scene) -> fmt::Result {
    for (i, l) in scene.lights.iter().enumerate() {
        if let Some(info) = l.info() {
            writeln!(
                out,
                "# lights[{i}] ({}): {info} (light caches: see below)",
                scene.light_name(i)
            )?;
        }
    }
    Ok(())
}

/// `desc` with the rules the scene uses written out: when a file gives neither `view_steps`
/// nor `view_step` (or the shadow pair), the default count is shown; when it gives neither
/// `cache_resolution` nor `cache_voxel_size`, the default resolution.
fn with_step_defaults(desc: &SceneDesc, scene: &Scene) -> SceneDesc {
    let mut desc = desc.clone();
    let r = &mut desc.render;
    if r.cache_resolution.is_none() && r.cache_voxel_size.is_none() {
        if let crate::scene::CacheGrid::Resolution(n) = scene.settings.cache.grid {
            r.cache_resolution = Some(n);
        }
    }
    if r.view_steps.is_none() && r.view_step.is_none() {
        if let StepRule::Count(n) = scene.settings.view {
            r.view_steps = Some(n);
        }
    }
    if r.shadow_steps.is_none() && r.shadow_step.is_none() {
        if let StepRule::Count(n) = scene.settings.shadow {
            r.shadow_steps = Some(n);
        }
    }
    // Every light's name, its light-group layer (`light<i>` where the file gives none).
    for (i, l) in desc.lights.iter_mut().enumerate() {
        l.name_mut().get_or_insert_with(|| scene.light_name(i));
    }
    // Every object's name, its Cryptomatte matte (`objects[<i>]` where the file gives none).
    for (i, o) in desc.objects.iter_mut().enumerate() {
        o.name_mut().get_or_insert_with(|| scene.object_name(i));
    }
    desc
}

/// The work estimate of a scene.
#[derive(Clone, Copy, Debug)]
pub struct WorkEstimate {
    /// Pixels whose centre ray hits a translucent object.
    pub pixels_hit: u64,
    /// `pixels_hit * spp`.
    pub shaded_points: u64,
    /// Mean view steps per shaded point.
    pub view_steps: f64,
    /// Mean shadow steps per shadow ray.
    pub shadow_steps: f64,
    /// Equiangular points per shaded point, all point lights together (0 with
    /// `view_sampling = "transmittance"`).
    pub equiangular_points: f64,
    /// Density evaluations per shaded point.
    pub evals_per_point: f64,
    /// Density evaluations in all.
    pub total_evals: f64,
}

/// Estimates the work of a render from one primary ray per pixel.
pub fn estimate_work(scene: &Scene) -> WorkEstimate {
    let (mut hits, mut view_sum, mut shadow_sum, mut eq_sum) = (0u64, 0f64, 0f64, 0f64);
    for y in 0..scene.camera.height {
        for x in 0..scene.camera.width {
            let ray = scene.camera.ray(x, y, Vec2::splat(0.5));
            let Some(hit) = scene.intersect(&ray, 0.0, f32::INFINITY) else {
                continue;
            };
            if scene.material_of(hit.object).translucent().is_none() {
                continue;
            }
            let obj = &scene.objects()[hit.object];
            let p = ray.at(hit.surface.t) + ray.d * 1e-4;
            let chord = obj
                .shape()
                .intersect(&crate::geometry::Ray::new(p, ray.d), 0.0, f32::INFINITY)
                .map_or(0.0, |h| h.t);
            let radius = obj.shape().bounds().map_or(1.0, |b| b.extent().max_element() * 0.5);
            let Some(m) = obj.medium() else { continue };
            hits += 1;
            let steps = crate::integrator::step_density::view_steps(scene.settings.view, m, chord);
            view_sum += steps as f64;
            eq_sum += equiangular_samples(steps) as f64;
            shadow_sum += match scene.settings.shadow {
                StepRule::Count(n) => n as f64,
                r => crate::integrator::step_density::shadow_steps(r, m, radius) as f64,
            };
        }
    }
    let spp = scene.settings.spp as u64;
    let mean = |s: f64| if hits == 0 { 0.0 } else { s / hits as f64 };
    let (view_steps, shadow_steps) = (mean(view_sum), mean(shadow_sum));
    // The view march samples the density where it enters, then once per step
    // (`integrator::single_scatter`); each step's point marches a shadow ray per light. With
    // view_sampling = "mis", each point light adds its equiangular points, each with a density
    // lookup and a shadow march.
    let point_lights = match scene.settings.view_sampling {
        ViewSampling::Mis => scene.lights.iter().filter(|l| l.equiangular_centre().is_some()).count(),
        ViewSampling::Transmittance => 0,
    };
    let equiangular_points = mean(eq_sum) * point_lights as f64;
    let evals_per_point = if hits == 0 {
        0.0
    } else {
        1.0 + view_steps * (1.0 + shadow_steps * scene.lights.len() as f64) + equiangular_points * (1.0 + shadow_steps)
    };
    WorkEstimate {
        pixels_hit: hits,
        shaded_points: hits * spp,
        view_steps,
        shadow_steps,
        equiangular_points,
        evals_per_point,
        total_evals: evals_per_point * (hits * spp) as f64,
    }
}
