//! Writes one object's density grid (a VDB import or a baked cache, as the scene builds it) as
//! a Mitsuba 3 `gridvolume` file, for `tools/compare/mitsuba_full_transport.sh`'s cloud.
//!
//!   cargo run --release --example export_mitsuba_vol -- SCENE.toml OUT.vol [OBJECT]
//!
//! OBJECT is the object's index (default 0). The grid goes out in its own (object) space, the
//! box chosen so that Mitsuba's voxel centres fall on translucent's index points
//! (`examples/support/mitsuba_vol.rs`); the object's world bounds are printed, so the caller
//! can check that object and world space agree (no `translate`). Procedural densities are
//! refused: bake them first (`[render] cache_resolution` with `prepare`, as
//! `examples/sampling_convergence.rs` does).

#[path = "support/mitsuba_vol.rs"]
mod mitsuba_vol;

use std::path::Path;

use translucent::field::DensityField;
use translucent::scene::load_scene;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    anyhow::ensure!(args.len() >= 2, "usage: export_mitsuba_vol SCENE.toml OUT.vol [OBJECT]");
    let index: usize = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(0);
    let loaded = load_scene(Path::new(&args[0]))?;
    let object = loaded
        .scene
        .objects()
        .get(index)
        .ok_or_else(|| anyhow::anyhow!("no object {index}"))?;
    let medium = object
        .medium()
        .ok_or_else(|| anyhow::anyhow!("object {index} holds no medium"))?;
    let out = Path::new(&args[1]);
    match medium.density() {
        DensityField::Grid(g) => mitsuba_vol::write_mitsuba_vol(out, g)?,
        DensityField::GridHalf(g) => mitsuba_vol::write_mitsuba_vol(out, g)?,
        _ => anyhow::bail!("object {index}'s density is not a grid"),
    }
    if let Some(b) = object.shape().bounds() {
        println!("object {index}: world bounds {} to {}", b.min, b.max);
    }
    Ok(())
}
