//! Touch planning (paper A), one core: the GP implicit surface fit with 2000 visual points,
//! the incremental update with one touch, and the mean on the 0.75 cm voxel grid.
//!
//! `cargo bench -p glance-benches --bench touch`

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec3;
use glance::touch::{ImplicitSurface, SurfaceParams};

/// The camera-facing half of a cylinder (radius 4 cm, height 15 cm) standing at x = 0.8 m.
fn cylinder_cloud() -> Vec<DVec3> {
    let mut cloud = Vec::new();
    for i in 0..60 {
        for j in 0..60 {
            let a = std::f64::consts::PI * (i as f64 / 59.0 - 0.5);
            let z = 0.15 * j as f64 / 59.0;
            cloud.push(DVec3::new(0.8 - 0.04 * a.cos(), 0.04 * a.sin(), z));
        }
    }
    cloud
}

/// A touch on the back: 6 pads' worth of contact points.
fn back_touch() -> Vec<DVec3> {
    let mut pts = Vec::new();
    for pad in 0..3 {
        for r in 0..6 {
            for c in 0..13 {
                let a = 0.35 * (r as f64 / 5.0 - 0.5) + pad as f64 * 0.2;
                pts.push(DVec3::new(
                    0.8 + 0.04 * a.cos(),
                    0.04 * a.sin(),
                    0.05 + 0.0034 * c as f64,
                ));
            }
        }
    }
    pts
}

fn bench(c: &mut Criterion) {
    let cloud = cylinder_cloud();
    let params = SurfaceParams::default();
    let mut g = c.benchmark_group("touch");
    g.sample_size(10);
    g.bench_function("gp_fit_2000", |b| {
        b.iter(|| ImplicitSurface::from_visual(&cloud, DVec3::X, params.clone()).unwrap())
    });
    let model = ImplicitSurface::from_visual(&cloud, DVec3::X, params.clone()).unwrap();
    let touch = back_touch();
    g.bench_function("gp_append_touch", |b| {
        b.iter_batched(
            || model.clone(),
            |mut m| {
                m.add_touch(&touch).unwrap();
                m
            },
            criterion::BatchSize::LargeInput,
        )
    });
    g.bench_function("mean_grid_0.75cm", |b| b.iter(|| model.mean_grid()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
