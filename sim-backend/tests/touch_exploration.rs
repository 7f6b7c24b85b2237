//! Exploring the simulated objects by touch with the planner of paper A, in one process:
//! the model gets closer to the true shape and less uncertain with every touch.

use glam::DVec3;
use glance::touch::exploration::{Exploration, ExplorationParams};
use glance::touch::hand::HandModel;
use glance::touch::metrics::{chamfer_distance, sample_surface_above_table};
use glance::touch::planner::Strategy;
use glance_sim::touch::objects::paper_object;
use glance_sim::touch::world::{SceneLayout, TouchWorld};
use rand::SeedableRng;

fn truth_points(world: &TouchWorld) -> Vec<DVec3> {
    let m = world.object.world_mesh();
    let v: Vec<DVec3> = m.positions.iter().map(|p| p.as_dvec3()).collect();
    sample_surface_above_table(&v, &m.triangles, 0.003)
}

fn explore(name: &str, touches: usize, strategy: Strategy) -> Vec<(f64, f64, usize)> {
    explore_with(name, touches, strategy, ExplorationParams::default())
}

fn explore_with(
    name: &str,
    touches: usize,
    strategy: Strategy,
    params: ExplorationParams,
) -> Vec<(f64, f64, usize)> {
    let shape = paper_object(name).unwrap();
    let mut world = TouchWorld::new(shape, SceneLayout::default(), 5);
    let cloud = world.view();
    let mut ex = Exploration::start(&cloud, world.eye(), HandModel::sdh(), params).unwrap();
    let mut rng = rand::rngs::SmallRng::seed_from_u64(9);
    let mut out = Vec::new();
    let start = std::time::Instant::now();
    for t in 0..=touches {
        ex.update().unwrap();
        let state = ex.state().unwrap();
        let mesh = &state.descriptor.mesh;
        // Above the table only: the object cannot be below it (the paper's model ignores it).
        let model_pts: Vec<DVec3> =
            sample_surface_above_table(&mesh.vertices, &mesh.triangles, 0.003)
                .into_iter()
                .map(|v| ex.to_world_frame(v))
                .collect();
        let chamfer = chamfer_distance(&model_pts, &truth_points(&world));
        out.push((state.max_variance, chamfer, 0));
        eprintln!(
            "{name} t{t}: max var {:.1} chamfer {:.1} mm, {} pts, {:?} {:?}",
            state.max_variance,
            chamfer * 1e3,
            ex.model().training_points(),
            start.elapsed(),
            state.timing
        );
        if t == touches {
            break;
        }
        let Some(next) = ex.next_touch(strategy, &mut rng) else {
            break;
        };
        let outcome = world.touch(next.action, next.axis);
        let view = world.view();
        ex.register_view(&view, t as u32 + 1).unwrap();
        let contacts: Vec<DVec3> = outcome
            .cells
            .iter()
            .map(|c| c.position.as_dvec3())
            .collect();
        let added = ex.add_touch(Some(next.index), &contacts).unwrap();
        out.last_mut().unwrap().2 = added;
        eprintln!(
            "   action {} ({:.0}°, {:.3} m): {} cells, {added} added",
            next.index,
            next.action.angle.to_degrees(),
            next.action.height,
            contacts.len()
        );
    }
    out
}

#[test]
fn ordered_touches_shrink_the_uncertainty_and_the_error_of_a_box() {
    let run = explore("box-3", 5, Strategy::Ordered);
    let (v0, c0, _) = run[0];
    let (v5, c5, _) = run[5];
    assert!(v5 < v0, "max variance {v0} -> {v5}");
    assert!(c5 < c0, "chamfer {c0} -> {c5}");
    assert!(
        run.iter().take(5).map(|r| r.2).sum::<usize>() > 10,
        "touches added nothing"
    );
}

#[test]
#[ignore]
fn unit_survey() {
    let units: Vec<f64> = std::env::var("UNITS")
        .map(|s| s.split(',').map(|u| u.parse().unwrap()).collect())
        .unwrap_or(vec![0.01, 0.03, 0.1]);
    for unit in units {
        for name in ["box-3", "cyl-1", "spray-1"] {
            let mut p = ExplorationParams::default();
            p.surface.length_unit_m = unit;
            let r = explore_with(name, 8, Strategy::Ordered, p);
            eprintln!(
                "SURVEY unit {unit} {name}: chamfer t0 {:.1} t4 {:.1} t8 {:.1} mm",
                r[0].1 * 1e3,
                r[4].1 * 1e3,
                r[8].1 * 1e3
            );
        }
    }
}

#[test]
fn a_mesh_the_project_did_not_generate_can_be_explored() {
    // The watertight pybullet mug of ../shared/objects, when it is there.
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/objects/mug_col.obj");
    if !path.is_file() {
        eprintln!("skipped: {} not present", path.display());
        return;
    }
    let mesh = glance::model::load_mesh(&path, glam::Vec3::ONE, "mug").unwrap();
    let shape = glance_sim::touch::objects::TouchObjectShape::from_mesh("mug", mesh).unwrap();
    let mut world = TouchWorld::new(shape, SceneLayout::default(), 2);
    let cloud = world.view();
    assert!(
        cloud.len() > 200,
        "the camera sees the mug: {} points",
        cloud.len()
    );
    let mut ex = Exploration::start(
        &cloud,
        world.eye(),
        HandModel::sdh(),
        ExplorationParams::default(),
    )
    .unwrap();
    let mut rng = rand::rngs::SmallRng::seed_from_u64(4);
    let mut cells = 0;
    for t in 1..=3 {
        ex.update().unwrap();
        let next = ex.next_touch(Strategy::Ordered, &mut rng).unwrap();
        let outcome = world.touch(next.action, next.axis);
        cells += outcome.cells.len();
        ex.register_view(&world.view(), t).unwrap();
        let contacts: Vec<DVec3> = outcome
            .cells
            .iter()
            .map(|c| c.position.as_dvec3())
            .collect();
        ex.add_touch(Some(next.index), &contacts).unwrap();
    }
    assert!(cells > 0, "three touches of the mug found nothing");
    let state = ex.update().unwrap();
    assert!(state.descriptor.volume > 0.0);
}
