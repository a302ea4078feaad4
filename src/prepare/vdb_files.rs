//! Baked field caches written as OpenVDB files for other tools (`translucent bake --format
//! vdb`): one file per object, its grids named `density` and `color`, through
//! [`crate::field::vdb_export`].

use super::field_cache::{FieldReport, FieldRole};
use crate::field::vdb_export::{colour_grid, density_grid};
use crate::field::{ColourField, DensityField};
use crate::scene::Scene;

/// Writes one `.vdb` file per object that has baked fields (`reports`, from
/// [`super::prepare`] on `scene`) into `dir`: `<material>-object<i>.vdb` with grids
/// `density` and `color`. Returns the paths written.
pub fn write_object_files(
    scene: &Scene,
    reports: &[FieldReport],
    dir: &std::path::Path,
) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let mut written = Vec::new();
    let mut objects: Vec<usize> = reports.iter().map(|r| r.object).collect();
    objects.dedup();
    std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))?;
    for i in objects {
        let Some(m) = scene.objects()[i].medium() else {
            continue;
        };
        let mut grids = Vec::new();
        for r in reports.iter().filter(|r| r.object == i) {
            match (r.role, m.density(), m.colour()) {
                (FieldRole::Density, DensityField::Grid(g), _) => grids.push(density_grid("density", g.as_ref())),
                (FieldRole::Density, DensityField::GridHalf(g), _) => grids.push(density_grid("density", g.as_ref())),
                (FieldRole::Colour, _, ColourField::Grid(g)) => grids.push(colour_grid("color", g.as_ref())),
                (FieldRole::Colour, _, ColourField::GridHalf(g)) => grids.push(colour_grid("color", g.as_ref())),
                _ => {}
            }
        }
        if grids.is_empty() {
            continue;
        }
        let name = &scene.material_names[scene.objects()[i].material()];
        let path = dir.join(format!("{name}-object{i}.vdb"));
        crate::vdb::VdbFile::new(grids).write(&path)?;
        written.push(path);
    }
    Ok(written)
}
