//! The header of the preview's `S` snapshot: the header `translucent render` writes for the
//! scene ([`crate::render_header::exr_meta`]: camera matrices, settings, scene hash), made by
//! the loader once per load, with what the snapshot is beside it: `translucent/previewStage`,
//! the stage shown (`1/4 resolution, 1 spp`, `pass 3, 32 spp`), since only the last stage's
//! image is the render's. A film of another size than the header's image (none today: the
//! coarse stages fill every pixel of their blocks) takes its own windows.

use crate::image::exr_header::{ExrMeta, MetaValue};
use crate::image::film::Film;

/// The name of the attribute that says which preview stage a snapshot holds.
pub const STAGE_ATTRIBUTE: &str = "previewStage";

/// The header of a snapshot of `film`, shown as stage `label`, from the load's `header` (the
/// render's header of the full image; `None`: windows and the stage alone).
pub fn snapshot_meta(header: Option<&ExrMeta>, film: &Film, label: &str) -> ExrMeta {
    let mut m = header
        .cloned()
        .unwrap_or_else(|| ExrMeta::full(film.width, film.height));
    if m.window.width() != film.width || m.window.height() != film.height {
        let full = ExrMeta::full(film.width, film.height);
        m.display = full.display;
        m.window = full.window;
    }
    m.attributes
        .insert(STAGE_ATTRIBUTE.into(), MetaValue::Text(label.into()));
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prepare::IntegratorKind;
    use crate::render_header::{exr_meta, scene_hash, RenderSetup};

    /// A snapshot carries the render's header (hash, settings, camera) and its stage, and a
    /// film of another size its own windows.
    #[test]
    fn a_snapshot_carries_the_render_header_and_its_stage() {
        let src = "[camera]\nposition = [0, 0, 5]\nresolution = [8, 6]\n[[lights]]\ntype = \"point\"\n\
                   position = [0, 3, 3]\nintensity = [5, 5, 5]\n[materials.m]\ntype = \"diffuse\"\n\
                   albedo = [0.5, 0.5, 0.5]\n[[objects]]\ntype = \"sphere\"\nradius = 1.0\nmaterial = \"m\"\n";
        let loaded = crate::scene::parse_scene("s.toml", src).unwrap();
        let setup = RenderSetup {
            integrator: IntegratorKind::Fast,
            field_caches: true,
            light_caches: true,
            frame: None,
        };
        let hash = scene_hash(&loaded.fingerprint, &setup);
        let header = exr_meta(
            &loaded.scene,
            &setup,
            &hash,
            crate::image::window::PixelWindow::full(8, 6),
            None,
        );
        let film_of = |w: u32, h: u32| Film {
            width: w,
            height: h,
            layers: vec![(String::new(), vec![crate::spectrum::Rgb::ZERO; (w * h) as usize])],
            channels: Vec::new(),
        };
        let film = film_of(8, 6);
        let m = snapshot_meta(Some(&header), &film, "pass 2, 4 spp");
        assert_eq!(m.get("sceneHash"), Some(&MetaValue::Text(hash)));
        assert_eq!(m.get(STAGE_ATTRIBUTE), Some(&MetaValue::Text("pass 2, 4 spp".into())));
        assert_eq!(m.world_to_ndc, header.world_to_ndc);
        assert_eq!(m.window, header.window);
        let small = snapshot_meta(Some(&header), &film_of(2, 2), "1/4 resolution, 1 spp");
        assert_eq!(
            (small.window.width(), small.window.height(), small.display),
            (2, 2, (2, 2))
        );
        assert!(snapshot_meta(None, &film, "x").get("sceneHash").is_none());
    }
}
