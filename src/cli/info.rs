//! `translucent info SCENE.toml`: the validated scene with every default, and the estimated work
//! (the text of [`translucent::info::scene_info`], which the Python module returns too).
//! `translucent info FILE.vdb`: the grids of an OpenVDB file ([`translucent::vdb`]).

use std::path::{Path, PathBuf};

use clap::Args;

use super::{load, thousands};

/// Arguments of `translucent info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// Scene file (TOML), or an OpenVDB file (.vdb). Without one, the built-in default scene.
    pub scene: Option<PathBuf>,
}

/// Runs `translucent info`.
pub fn run(args: InfoArgs) -> anyhow::Result<()> {
    if let Some(p) = args
        .scene
        .as_deref()
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("vdb")))
    {
        return run_vdb(p);
    }
    let loaded = load(args.scene.as_deref())?;
    use std::io::Write as _;
    let dir = translucent::prepare::field_cache::default_dir();
    write!(
        std::io::stdout(),
        "{}",
        translucent::info::scene_info_with_caches(&loaded, Some(&dir))?
    )?;
    Ok(())
}

/// Lists the grids of a `.vdb` file: name, type, class, precision, compression, transform,
/// voxel size, background, active voxel count, index and world bounds. Reads the topology
/// only (node masks, tiles, metadata) from the mapped file, never a leaf value, as OpenVDB's
/// delayed loading does: a gigabyte file is listed in the memory of its topology.
fn run_vdb(path: &Path) -> anyhow::Result<()> {
    use translucent::vdb::{Value, ValueType, VdbTopology};
    let (_mapped, file) = VdbTopology::open(path)?;
    let h = &file.header;
    outln!(
        "{}: OpenVDB format {}, written by library {}.{}",
        path.display(),
        h.version,
        h.library.0,
        h.library.1
    );
    for (i, g) in file.grids.iter().enumerate() {
        let ty = match g.value_type() {
            ValueType::Float => "float",
            ValueType::Vec3 => "vec3s",
        };
        let bg = match g.background() {
            Value::Float(v) => format!("{v}"),
            Value::Vec3(v) => format!("{v}"),
        };
        let (leaves, tiles) = g.node_counts();
        outln!("grid {i}: {:?}", g.name);
        outln!(
            "  type         {ty}, {} precision",
            if g.half { "half" } else { "full" }
        );
        outln!("  class        {}", g.grid_class.as_str());
        outln!("  compression  {}", g.compression.describe());
        outln!("  transform    {}", g.transform.describe());
        outln!("  voxel size   {}", g.transform.voxel_size());
        outln!("  background   {bg}");
        outln!(
            "  active       {} voxels ({leaves} leaves, {tiles} tiles)",
            thousands(g.active_voxel_count())
        );
        match (g.index_bounds(), g.world_bounds()) {
            (Some((lo, hi)), Some((wlo, whi))) => {
                outln!("  index bounds {lo} to {hi} (inclusive)");
                outln!("  world bounds {wlo} to {whi}");
            }
            _ => outln!("  bounds       none (no active voxels)"),
        }
        if let Some(p) = &g.instance_parent {
            outln!("  instance of  {p:?}");
        }
    }
    for s in &file.skipped {
        outln!("skipped grid {:?}: type {} is not supported", s.name, s.grid_type);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `info` validates and describes; it never prepares: no cache is baked (light caches already
    /// in the cache folder are read for their flagged share, `light_cache_survey`) and no
    /// dipole irradiance is computed, even for a scene with two million dipole points.
    #[test]
    fn info_does_no_preparation_work() {
        let dir = tempfile::tempdir().unwrap();
        let src = include_str!("../../volumes/skin.toml").replace("dipole_points = 50000", "dipole_points = 2000000");
        assert!(src.contains("dipole_points = 2000000"));
        let scene = dir.path().join("skin.toml");
        std::fs::write(&scene, src).unwrap();
        let (runs, points) = (
            translucent::prepare::runs(),
            translucent::integrator::dipole_points::points_computed(),
        );
        run(InfoArgs { scene: Some(scene) }).unwrap();
        assert_eq!(translucent::prepare::runs(), runs);
        assert_eq!(translucent::integrator::dipole_points::points_computed(), points);
        // The same counters do count a preparation.
        let loaded = translucent::scene::load_scene(&dir.path().join("skin.toml")).unwrap();
        let mut small = loaded.scene;
        small.settings.dipole_points = Some(1000);
        translucent::prepare::Prepared::procedural(small);
        assert_eq!(translucent::prepare::runs(), runs + 1);
        assert!(translucent::integrator::dipole_points::points_computed() >= points + 1000);
    }
}
