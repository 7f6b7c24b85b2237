//! The demo's reference library for touch categories: each of paper A's ten objects modelled
//! by the same GP implicit surface and descriptors as an explored object, from points on its
//! whole true surface (as if seen and touched everywhere). `glance experiment touch` writes
//! a library from explored models instead; the demo cannot spend its twelve minutes.

use std::path::Path;

use glam::DVec3;
use glance::touch::descriptor::{Describer, DescriptorParams};
use glance::touch::metrics::sample_surface;
use glance::touch::references::ReferenceLibrary;
use glance::touch::surface::{ImplicitSurface, SurfaceParams};
use glance_sim::touch::objects::{Category, PAPER_OBJECTS, paper_object};
use glance_sim::touch::world::{SceneLayout, TouchWorld};

/// Category names, as `glance experiment touch` writes them.
pub fn category_name(c: Option<Category>) -> &'static str {
    match c {
        Some(Category::Cylinder) => "cylinder",
        Some(Category::Box) => "box",
        _ => "spray",
    }
}

/// Builds the library and writes it to `path`.
pub fn build(path: &Path) -> anyhow::Result<ReferenceLibrary> {
    let describer = Describer::new(DescriptorParams::default());
    let mut described = Vec::new();
    for name in PAPER_OBJECTS {
        let shape = paper_object(name).ok_or_else(|| anyhow::anyhow!("no object {name}"))?;
        let category = category_name(shape.category());
        let world = TouchWorld::new(shape, SceneLayout::default(), 1);
        let mesh = world.object.world_mesh();
        let vertices: Vec<DVec3> = mesh.positions.iter().map(|p| p.as_dvec3()).collect();
        // Above the table only: the table hides the bottom from camera and hand alike.
        let points: Vec<DVec3> = sample_surface(&vertices, &mesh.triangles, 0.004)
            .into_iter()
            .filter(|p| p.z > 0.003)
            .collect();
        let centroid = points.iter().copied().sum::<DVec3>() / points.len().max(1) as f64;
        let view = (centroid - world.eye()).normalize();
        let surface = ImplicitSurface::from_visual(&points, view, SurfaceParams::default())
            .map_err(|e| anyhow::anyhow!("reference {name}: {e}"))?;
        let d = describer
            .describe(&surface.mean_grid())
            .map_err(|e| anyhow::anyhow!("reference {name}: {e}"))?;
        described.push((name.to_string(), category.to_string(), d));
    }
    let entries: Vec<_> = described
        .iter()
        .map(|(n, c, d)| (n.clone(), c.clone(), d))
        .collect();
    let lib = ReferenceLibrary::new(&entries, &describer);
    lib.save(path)?;
    Ok(lib)
}
