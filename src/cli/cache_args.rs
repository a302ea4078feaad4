//! Cache flags shared by `render` and `bake`: edits of the scene's `render.cache_*` keys,
//! checked by the scene's build with the file's ranges (an error names the flag).

use clap::Args;

use translucent::scene::SceneSource;

/// Overrides of the scene's `render.cache_*` keys.
#[derive(Debug, Args, Clone, Default)]
pub struct CacheOverrides {
    /// Cache voxel edge length, scene units (overrides render.cache_voxel_size).
    #[arg(long = "cache-voxel-size", conflicts_with = "cache_resolution")]
    pub cache_voxel_size: Option<f32>,
    /// Cache voxels across each object's largest extent (overrides render.cache_resolution).
    #[arg(long = "cache-resolution")]
    pub cache_resolution: Option<u32>,
    /// Store caches as f16.
    #[arg(long = "cache-half")]
    pub cache_half: bool,
}

/// The flags' names: `render`'s (`--cache-voxel-size`, ...) or `bake`'s (`--voxel-size`, ...).
pub struct CacheFlagNames {
    /// Of the voxel size.
    pub voxel_size: &'static str,
    /// Of the resolution.
    pub resolution: &'static str,
    /// Of f16 storage.
    pub half: &'static str,
}

/// `render`'s names.
pub const RENDER_FLAGS: CacheFlagNames = CacheFlagNames {
    voxel_size: "--cache-voxel-size",
    resolution: "--cache-resolution",
    half: "--cache-half",
};

/// Edits `source`'s cache keys: a voxel size or a resolution replaces whichever of the two the
/// file gives (they are exclusive), `half` sets `render.cache_half`.
pub fn apply_overrides(
    source: &mut SceneSource,
    names: &CacheFlagNames,
    voxel_size: Option<f32>,
    resolution: Option<u32>,
    half: bool,
) {
    if let Some(h) = voxel_size {
        source.edit(&format!("{} {h}", names.voxel_size), "render.cache_voxel_size", |d| {
            d.render.cache_voxel_size = Some(h);
            d.render.cache_resolution = None;
        });
    }
    if let Some(n) = resolution {
        source.edit(&format!("{} {n}", names.resolution), "render.cache_resolution", |d| {
            d.render.cache_resolution = Some(n);
            d.render.cache_voxel_size = None;
        });
    }
    if half {
        source.edit(names.half, "render.cache_half", |d| d.render.cache_half = true);
    }
}
