//! Touch planning (paper A), one core, on a simulated spray bottle seen by the simulated
//! Kinect: the GP implicit surface fit with 2000 visual points, the incremental update with
//! one touch, the mean on the 0.75 cm voxel grid, marching cubes, curvatures, Zernike
//! moments (order 10), next-action selection (54 actions), and a whole touch cycle (touch
//! integrated, model updated, next action chosen).
//!
//! `cargo bench -p glance-benches --bench touch`

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use glam::DVec3;
use glance::touch::curvature::principal_curvatures;
use glance::touch::exploration::{Exploration, ExplorationParams};
use glance::touch::hand::HandModel;
use glance::touch::marching::marching_cubes;
use glance::touch::planner::{Planner, PlannerParams, Strategy};
use glance::touch::surface::{ImplicitSurface, SurfaceParams};
use glance::touch::zernike::{VoxelGrid, Zernike3d};
use glance_sim::touch::objects::paper_object;
use glance_sim::touch::world::{SceneLayout, TouchWorld};
use rand::SeedableRng;

fn bench(c: &mut Criterion) {
    let mut world = TouchWorld::new(paper_object("spray-1").unwrap(), SceneLayout::default(), 3);
    let cloud = world.view();
    let eye = world.eye();
    let centroid = cloud.iter().sum::<DVec3>() / cloud.len() as f64;
    let params = SurfaceParams::default();
    let mut g = c.benchmark_group("touch");
    g.sample_size(10);
    g.bench_function("gp_fit_2000", |b| {
        b.iter(|| ImplicitSurface::from_visual(&cloud, centroid - eye, params.clone()).unwrap())
    });
    let model = ImplicitSurface::from_visual(&cloud, centroid - eye, params.clone()).unwrap();
    // One real touch's contacts.
    let mut ex =
        Exploration::start(&cloud, eye, HandModel::sdh(), ExplorationParams::default()).unwrap();
    ex.update().unwrap();
    let mut rng = rand::rngs::SmallRng::seed_from_u64(1);
    let first = ex.next_touch(Strategy::Ordered, &mut rng).unwrap();
    let outcome = world.touch(first.action, first.axis);
    let contacts: Vec<DVec3> = outcome
        .cells
        .iter()
        .map(|c| c.position.as_dvec3())
        .collect();
    g.bench_function("gp_append_touch", |b| {
        b.iter_batched(
            || model.clone(),
            |mut m| {
                m.add_touch(&contacts).unwrap();
                m
            },
            BatchSize::LargeInput,
        )
    });
    g.bench_function("mean_grid_0.75cm", |b| b.iter(|| model.mean_grid()));
    let grid = model.mean_grid();
    g.bench_function("marching_cubes", |b| b.iter(|| marching_cubes(&grid, 0.0)));
    let mesh = marching_cubes(&grid, 0.0);
    g.bench_function("curvatures", |b| b.iter(|| principal_curvatures(&mesh)));
    let zernike = Zernike3d::new(10);
    let voxels = VoxelGrid {
        origin: grid.origin,
        spacing: grid.spacing,
        dims: grid.dims,
        occupied: grid.values.iter().map(|&v| v <= 0.0).collect(),
    };
    g.bench_function("zernike_order_10", |b| {
        b.iter(|| zernike.descriptor(&voxels).unwrap())
    });
    let planner = Planner::new(HandModel::sdh(), PlannerParams::default());
    g.bench_function("next_action_54", |b| {
        b.iter(|| {
            let preds = planner.predict(&model, &grid, &mesh);
            planner.choose(&preds, Strategy::Ordered, &mut rng)
        })
    });
    g.bench_function("touch_cycle", |b| {
        b.iter_batched(
            || {
                let mut e =
                    Exploration::start(&cloud, eye, HandModel::sdh(), ExplorationParams::default())
                        .unwrap();
                e.update().unwrap();
                e
            },
            |mut e| {
                e.add_touch(Some(first.index), &contacts).unwrap();
                e.update().unwrap();
                e.next_touch(
                    Strategy::Ordered,
                    &mut rand::rngs::SmallRng::seed_from_u64(2),
                )
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
