//! The live preview's logic, without a window: what `translucent preview` (src/cli/preview.rs)
//! shows, in what order, and when it starts again. The window itself (minifb over X11) is the
//! binary's; everything here is testable headless.
//!
//! - [`stages`]: the pass schedule. A first image at a sixteenth of the resolution (from 256 x
//!   256 pixels) and then a quarter, 1 sample per pixel (each block shows the sample of one
//!   pixel of it), then every pixel at 1 sample, then [`crate::progressive`]'s passes up to
//!   `render.spp`. Sample `i` of a pixel is
//!   always the render's sample `i`, so the last image is `translucent render`'s.
//! - [`watch`]: the reload decision. The scene file and every file it references as an input
//!   (meshes, grids, VDBs, textures, environment maps) are stamped (modification time and
//!   length) and polled; a changed stamp restarts the preview.
//! - [`worker`]: a thread that loads and prepares the scene (through a loader the caller
//!   gives, so the command line's flags and cache folders apply) and renders the stages,
//!   cancelled at the next pixel when a newer load is asked for.
//! - [`snapshot`]: the header of the `S` key's EXR: the render's, and the stage it shows.
//! - [`framebuffer`]: linear radiance to the window's 0RGB words, tone-mapped as the PNG is.
//!
//! Re-baking only what changed is the prepare stage's: every cache is keyed on the content it
//! is computed from ([`crate::prepare`]), so a reload after a light moved loads the field
//! caches from disk and bakes that light's cache alone ([`prepare_summary`] says which).

pub mod framebuffer;
pub mod snapshot;
pub mod stages;
pub mod watch;
pub mod worker;

use crate::prepare::Prepared;

/// One line on what a prepare baked and what it loaded from the cache folder:
/// `baked light cache 1 over object 0 (0.31 s); 2 cache(s) loaded`.
pub fn prepare_summary(prepared: &Prepared) -> String {
    let mut baked = Vec::new();
    let mut loaded = 0;
    for r in prepared.field_reports() {
        match &r.baked {
            Some(s) => baked.push(format!("{} of {} ({:.2} s)", r.role.name(), r.material, s.seconds)),
            None => loaded += 1,
        }
    }
    for r in prepared.light_reports() {
        // A marched light has no file; a flagged one was baked (or loaded) and then left
        // unused, which is work all the same.
        match &r.baked {
            Some(s) => baked.push(format!(
                "light cache {} over object {} ({:.2} s)",
                r.light, r.object, s.seconds
            )),
            None if !r.path.as_os_str().is_empty() => loaded += 1,
            None => {}
        }
    }
    for r in prepared.ms_reports() {
        match &r.baked {
            Some(s) => baked.push(format!(
                "multiple-scattering cache of object {} ({:.2} s)",
                r.object, s.seconds
            )),
            None => loaded += 1,
        }
    }
    let baked = if baked.is_empty() {
        "nothing baked".to_string()
    } else {
        format!("baked {}", baked.join(", "))
    };
    format!("{baked}; {loaded} cache(s) loaded")
}
