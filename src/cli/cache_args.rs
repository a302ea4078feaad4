//! Cache flags shared by `render` and `bake`, applied over the scene's own cache settings.

use clap::Args;

use translucent::scene::{CacheGrid, Scene};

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

/// Checks overrides like the scene keys, without a scene: `render` calls it before loading
/// one, so that a bad flag is reported before any work.
pub fn check_overrides(voxel_size: Option<f32>, resolution: Option<u32>) -> anyhow::Result<()> {
    // The scene format's ranges (render.cache_voxel_size, render.cache_resolution).
    if let Some(h) = voxel_size {
        let r = translucent::scene::CACHE_VOXEL_SIZES;
        anyhow::ensure!(
            h.is_finite() && r.contains(&h),
            "the voxel size must be in [{:e}, {:e}] scene units, got {h}",
            r.start(),
            r.end()
        );
    }
    if let Some(n) = resolution {
        let r = translucent::scene::CACHE_RESOLUTIONS;
        anyhow::ensure!(
            r.contains(&n),
            "the cache resolution must be in [{}, {}], got {n}",
            r.start(),
            r.end()
        );
    }
    Ok(())
}

/// Applies overrides, checking them like the scene keys.
pub fn apply_overrides(
    scene: &mut Scene,
    voxel_size: Option<f32>,
    resolution: Option<u32>,
    half: bool,
) -> anyhow::Result<()> {
    check_overrides(voxel_size, resolution)?;
    if let Some(h) = voxel_size {
        scene.settings.cache.grid = CacheGrid::VoxelSize(h);
    }
    if let Some(n) = resolution {
        scene.settings.cache.grid = CacheGrid::Resolution(n);
    }
    if half {
        scene.settings.cache.half = true;
    }
    Ok(())
}
