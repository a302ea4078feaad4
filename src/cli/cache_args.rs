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
    if let Some(h) = voxel_size {
        use translucent::field::grid::file::MIN_VOXEL_SIZE;
        use translucent::geometry::MAX_COORD;
        anyhow::ensure!(
            h.is_finite() && (MIN_VOXEL_SIZE..=MAX_COORD).contains(&h),
            "the voxel size must be in [{MIN_VOXEL_SIZE:e}, {MAX_COORD:e}] scene units, got {h}"
        );
    }
    if let Some(n) = resolution {
        anyhow::ensure!(
            (2..=4096).contains(&n),
            "the cache resolution must be in [2, 4096], got {n}"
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
