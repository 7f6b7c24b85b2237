use std::path::Path;
use std::sync::OnceLock;

use glam::{DAffine3, DQuat, DVec3};
use rand::SeedableRng;
use rand::rngs::SmallRng;

use super::csv::{CsvError, parse_csv, to_csv};
use super::dataset::{DatasetParams, GraspDataset, generate, hypothesis_rng, run_hypothesis};
use super::execute::{PoseNoise, execute, plan};
use super::labels::{LabelParams, Task, geometric};
use super::objects::{GRASP_OBJECTS, GraspObject, ObjectClass, grasp_object, grasp_objects};
use super::sampler::Hypothesis;
use super::stability::{Manipulation, StabilityParams, assess, contacts};
use crate::touch::objects::{ObjectPose, TouchObject};

fn object(name: &str) -> GraspObject {
    grasp_object(name).expect("built-in object")
}

fn placed(o: &GraspObject) -> TouchObject {
    TouchObject::new(o.shape().clone(), ObjectPose::IDENTITY)
}

/// A side grasp from +x at `frac` of the height, closing plane horizontal.
fn side(o: &GraspObject, frac: f64) -> Hypothesis {
    Hypothesis {
        approach: -DVec3::X,
        target: DVec3::new(o.axis().x, o.axis().y, frac * o.size().z),
        roll: 0.0,
    }
}

/// Margins of Tr, R90, R180 after executing `h` with `noise`.
fn margins(o: &GraspObject, h: &Hypothesis, noise: &PoseNoise, seed: u64) -> [f64; 3] {
    let p = DatasetParams::default();
    let world = placed(o);
    let mut rng = SmallRng::seed_from_u64(seed);
    let planned = plan(&p.hand, o, &world, h, &mut rng);
    let ex = execute(&p.hand, &world, &planned.hand_pose, noise, &mut rng);
    let cs = contacts(&ex, &p.hand.model, &DAffine3::IDENTITY);
    Manipulation::ALL.map(|m| assess(o, &cs, &ex.hand_pose, m, &StabilityParams::default()).margin)
}

/// A small dataset shared by the tests (debug builds are slow).
fn small() -> &'static GraspDataset {
    static D: OnceLock<GraspDataset> = OnceLock::new();
    D.get_or_init(|| {
        let objects = vec![object("water"), object("mug-2")];
        let params = DatasetParams {
            hypotheses_per_object: 10,
            seed: 7,
            threads: 2,
            ..DatasetParams::default()
        };
        generate(&objects, &params, None)
    })
}

#[test]
fn built_in_objects_are_valid() {
    let all = grasp_objects();
    assert_eq!(all.len(), GRASP_OBJECTS.len());
    for o in &all {
        let size = o.size();
        assert!(
            size.min_element() > 0.03 && size.z < 0.35,
            "{}: {size}",
            o.name()
        );
        assert!(
            o.mass() > 0.1 && o.mass() < 1.6,
            "{}: {}",
            o.name(),
            o.mass()
        );
        assert!(!o.opening().is_empty() && !o.outer_surface().is_empty());
        match o.class() {
            ObjectClass::Bottle => {
                assert!(o.cvox() > 0.85, "{}: cvox {}", o.name(), o.cvox());
                assert!(o.handle().is_empty() && o.rim().is_empty());
            }
            ObjectClass::Mug => {
                // An open cup with a handle: its hull holds the cavity and the handle gap.
                assert!(o.cvox() < 0.5, "{}: cvox {}", o.name(), o.cvox());
                assert!(!o.handle().is_empty() && !o.rim().is_empty());
                let inside_cavity =
                    placed(o).contains((o.axis().extend(0.7 * o.size().z)).as_vec3());
                assert!(!inside_cavity, "{}: the cup is hollow", o.name());
            }
        }
    }
}

#[test]
fn liquid_shifts_the_centre_of_mass_when_tilted() {
    let o = object("detergent");
    let (m, upright) = o.load(-DVec3::Z);
    let (_, tilted) = o.load(DVec3::X);
    assert!((m - o.mass()).abs() < 1e-12);
    assert!(upright.z < 0.5 * o.size().z, "liquid sits low: {upright}");
    assert!(
        tilted.x > upright.x + 0.005,
        "liquid runs toward +x: {tilted} vs {upright}"
    );
}

#[test]
fn side_grasp_at_the_centre_of_mass_is_stable_for_transport() {
    let o = object("water");
    let (_, com) = o.load(-DVec3::Z);
    let h = side(&o, com.z / o.size().z);
    let m = margins(&o, &h, &PoseNoise::NONE, 1);
    assert!(m[0] > 0.0, "margins {m:?}");
}

#[test]
fn grasps_at_the_top_fail_the_rotation_more_often() {
    // The gravity torque about the contacts grows with the distance to the centre of mass.
    let o = object("water");
    let count = |frac: f64| {
        (0..12)
            .filter(|&s| margins(&o, &side(&o, frac), &PoseNoise::default(), 100 + s)[1] >= 0.0)
            .count()
    };
    let (mid, top) = (count(0.45), count(0.95));
    assert!(mid > top, "R90 stable: mid-height {mid}/12, top {top}/12");
}

#[test]
fn pouring_rejects_top_grasps_over_the_opening() {
    let p = DatasetParams::default();
    for name in ["water", "mug-1"] {
        let o = object(name);
        let h = Hypothesis {
            approach: -DVec3::Z,
            target: o.axis().extend(o.size().z),
            roll: 0.0,
        };
        let mut rng = SmallRng::seed_from_u64(3);
        let planned = plan(&p.hand, &o, &placed(&o), &h, &mut rng);
        let g = geometric(
            &o,
            &p.hand.model,
            &planned.hand_pose,
            planned.finger_angles,
            &LabelParams::default(),
        );
        assert!(!g[Task::Pouring.index()], "{name}: {g:?}");
        assert!(!g[Task::DishWashing.index()], "{name}: {g:?}");
        // A side grasp low on the body leaves the opening free.
        let h = side(&o, 0.3);
        let planned = plan(&p.hand, &o, &placed(&o), &h, &mut rng);
        let g = geometric(
            &o,
            &p.hand.model,
            &planned.hand_pose,
            planned.finger_angles,
            &LabelParams::default(),
        );
        assert!(g[Task::Pouring.index()], "{name} side: {g:?}");
    }
}

#[test]
fn dish_washing_is_never_positive_for_bottles() {
    let d = small();
    let bottles: Vec<_> = d.records.iter().filter(|r| r.object == "water").collect();
    assert!(!bottles.is_empty());
    for r in bottles {
        assert!(!r.geometric[2] && !r.label[2], "{r:?}");
    }
}

#[test]
fn feature_ranges() {
    let d = small();
    assert!(d.records.len() >= 5, "{} grasps", d.records.len());
    for r in &d.records {
        let f = &r.features;
        let q: f64 = f.dir.iter().map(|v| v * v).sum();
        assert!((q - 1.0).abs() < 1e-9 && f.dir[3] >= 0.0, "{:?}", f.dir);
        let n: f64 = f.npos.iter().map(|v| v * v).sum();
        assert!((n - 1.0).abs() < 1e-9, "{:?}", f.npos);
        let a: f64 = f.anv.iter().map(|v| v * v).sum();
        assert!(a <= 1.0 + 1e-9, "{:?}", f.anv);
        assert!(f.rad > 0.0 && f.fcon[0] == 0.0);
        assert!(f.values().iter().all(|v| v.is_finite()));
        for t in 0..3 {
            assert_eq!(r.label[t], r.geometric[t] && r.stable[t]);
            assert_eq!(r.stable[t], r.margin[t] >= 0.0);
        }
    }
}

#[test]
fn features_do_not_depend_on_the_objects_yaw_placement() {
    // Rotating and moving the object with the grasp changes nothing in object-frame
    // features. The collider works in f32, so a link that grazes the object can stop on it
    // in one placement and slip past in the other (with 1 cm pose noise, grazing contacts
    // are common): the planned features (O, A₁₋₃) must always agree, the executed ones
    // (fcon, H) in a clear majority.
    let o = object("water");
    let base = DatasetParams::default();
    let turned = DatasetParams {
        placement: ObjectPose::new(0.3, -0.2, 1.1),
        ..DatasetParams::default()
    };
    let (mut compared, mut identical) = (0, 0);
    for i in 0..14 {
        let run = |p: &DatasetParams| {
            let world = TouchObject::new(o.shape().clone(), p.placement);
            run_hypothesis(&o, &world, p, &mut hypothesis_rng(5, 0, i), i as u64)
        };
        let (Some(a), Some(b)) = (run(&base), run(&turned)) else {
            continue;
        };
        compared += 1;
        let (va, vb) = (a.features.values(), b.features.values());
        let close = |k: usize| (va[k] - vb[k]).abs() < 2e-3 * (1.0 + va[k].abs());
        // obcl, size, cvox, dir, npos, rad: columns 0..13.
        for k in 0..13 {
            assert!(
                close(k),
                "hypothesis {i}, feature {k}: {} vs {}",
                va[k],
                vb[k]
            );
        }
        assert_eq!(a.geometric, b.geometric);
        // (Margins may differ a little: the cells' position noise is drawn in the world
        // frame, so it lands differently on a turned object.)
        if (13..va.len()).all(close) {
            identical += 1;
        }
    }
    assert!(compared >= 4, "only {compared} grasps succeeded");
    assert!(
        3 * identical >= 2 * compared,
        "{identical} of {compared} executions agree"
    );
}

#[test]
fn quaternion_feature_turns_with_the_hand() {
    // dir is the hand orientation in the object frame: a pure yaw of the approach shows.
    let o = object("water");
    let p = DatasetParams::default();
    let mut rng = SmallRng::seed_from_u64(2);
    let planned = plan(&p.hand, &o, &placed(&o), &side(&o, 0.5), &mut rng);
    let f = super::features::features(&o, &p.hand.model, &planned.hand_pose, &planned);
    let q = DQuat::from_xyzw(f.dir[0], f.dir[1], f.dir[2], f.dir[3]);
    assert!((q * DVec3::Z - (-DVec3::X)).length() < 1e-9);
    assert!(
        (f.npos[0] - 1.0).abs() < 0.05,
        "palm on the +x side: {:?}",
        f.npos
    );
}

#[test]
fn csv_round_trip_is_exact() {
    let d = small();
    let text = to_csv(&d.records).expect("names are plain");
    let back = parse_csv(&text, Path::new("mem.csv")).expect("parses");
    assert_eq!(back, d.records);
    assert!(text.starts_with("obcl,size_0,size_1,size_2,cvox,dir_0"));
}

#[test]
fn ragged_csv_row_names_the_file_and_row() {
    let d = small();
    let text = to_csv(&d.records[..2]).expect("csv");
    let mut lines: Vec<&str> = text.lines().collect();
    let cut = lines[2].rsplit_once(',').map(|(a, _)| a).unwrap_or("");
    lines[2] = cut;
    match parse_csv(&lines.join("\n"), Path::new("grasps.csv")) {
        Err(e @ CsvError::Row { row: 3, .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("grasps.csv") && msg.contains("row 3"), "{msg}");
        }
        r => panic!("{r:?}"),
    }
    let bad = text.replacen("obcl", "class", 1);
    assert!(matches!(
        parse_csv(&bad, Path::new("x.csv")),
        Err(CsvError::Header { .. })
    ));
}

#[test]
fn generation_is_deterministic_and_independent_of_threads() {
    let objects = vec![object("mug-4")];
    let params = |threads| DatasetParams {
        hypotheses_per_object: 6,
        seed: 11,
        threads,
        ..DatasetParams::default()
    };
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let progress = |_: super::dataset::Progress| {
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    };
    let a = generate(&objects, &params(1), Some(&progress));
    let b = generate(&objects, &params(2), None);
    let c = generate(&objects, &params(3), None);
    assert_eq!(a, b);
    assert_eq!(a, c);
    assert_eq!(calls.into_inner(), 6);
    let fails: usize = a.failed.iter().map(|f| f.1).sum();
    assert_eq!(a.records.len() + fails, 6);
}

#[test]
fn balanced_subsets_have_equal_classes() {
    let d = small();
    let mut rng = SmallRng::seed_from_u64(1);
    for t in Task::ALL {
        let idx = d.balanced(t, 1000, &mut rng);
        let pos = idx.iter().filter(|&&i| d.records[i].positive(t)).count();
        assert_eq!(2 * pos, idx.len());
        let (p, n) = d.counts(t);
        assert_eq!(idx.len(), 2 * p.min(n));
    }
}

/// Generation statistics and time, and paper D's yield (release: `cargo test --release -p
/// glance-sim --lib grasp::tests::generation_statistics -- --ignored --nocapture`; `GRASP_N`
/// hypotheses per object on average, 1400 by default = 9800 in all, as `glance experiment
/// gate` runs). Paper D's balanced sets
/// have 1026, 1143 and 831 positives (Sec. IV-A); the default run must give ≥ 850 positives
/// and at least as many negatives per task, with under 5 % of the hypotheses failed.
#[test]
#[ignore = "timing; run in release"]
fn generation_statistics() {
    let n: usize = std::env::var("GRASP_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1400);
    let objects = grasp_objects();
    let params = DatasetParams {
        hypotheses_per_object: n,
        ..DatasetParams::default()
    };
    let t0 = std::time::Instant::now();
    let d = generate(&objects, &params, None);
    let dt = t0.elapsed();
    eprintln!(
        "{} hypotheses on {} threads: {:.1} s; {} grasps, failed {:?}",
        n * objects.len(),
        std::thread::available_parallelism().map_or(1, |t| t.get()),
        dt.as_secs_f64(),
        d.records.len(),
        d.failed
    );
    let failed: usize = d.failed.iter().map(|f| f.1).sum();
    let total = n * objects.len();
    eprintln!(
        "failure rate {:.1} % ({failed} of {total})",
        100.0 * failed as f64 / total as f64
    );
    let mut counts = Vec::new();
    for t in Task::ALL {
        let (p, q) = d.counts(t);
        let geo = d.records.iter().filter(|r| r.geometric[t.index()]).count();
        let st = d.records.iter().filter(|r| r.stable[t.index()]).count();
        eprintln!(
            "{:>12}: positive {p}, negative {q}; geometric {geo}, stable {st}",
            t.name()
        );
        counts.push((t, p, q));
    }
    for k in 0..=6 {
        let rs: Vec<_> = d
            .records
            .iter()
            .filter(|r| r.features.n_pads == k)
            .collect();
        let st = |i: usize| rs.iter().filter(|r| r.stable[i]).count();
        eprintln!(
            "n_pads {k}: {} grasps, stable {} {} {}",
            rs.len(),
            st(0),
            st(1),
            st(2)
        );
    }
    for o in &objects {
        let rs: Vec<_> = d.records.iter().filter(|r| r.object == o.name()).collect();
        let c =
            |f: &dyn Fn(&super::dataset::GraspRecord) -> bool| rs.iter().filter(|r| f(r)).count();
        eprintln!(
            "{:>10} m={:.2} cvox={:.2}: n {} | geo {} {} {} | stable {} {} {} | T {} {} {}",
            o.name(),
            o.mass(),
            o.cvox(),
            rs.len(),
            c(&|r| r.geometric[0]),
            c(&|r| r.geometric[1]),
            c(&|r| r.geometric[2]),
            c(&|r| r.stable[0]),
            c(&|r| r.stable[1]),
            c(&|r| r.stable[2]),
            c(&|r| r.label[0]),
            c(&|r| r.label[1]),
            c(&|r| r.label[2]),
        );
    }
    // The yield goals hold for the default run only (a smaller GRASP_N is for quick looks).
    if n >= 1400 {
        assert!(20 * failed < total, "{failed} of {total} hypotheses failed");
        for (t, p, q) in counts {
            assert!(
                p >= 850 && q >= p,
                "{}: {p} positives, {q} negatives",
                t.name()
            );
        }
    }
}

#[test]
fn allocation_follows_the_class_weights() {
    use super::dataset::allocation;
    let objects = grasp_objects();
    let params = DatasetParams {
        hypotheses_per_object: 101,
        ..DatasetParams::default()
    };
    let counts = allocation(&objects, &params);
    assert_eq!(counts.iter().sum::<usize>(), 101 * objects.len());
    let [wb, wm] = params.class_weights;
    for (o, &c) in objects.iter().zip(&counts) {
        let w = if o.class() == ObjectClass::Mug {
            wm
        } else {
            wb
        };
        let exact = 101.0 * 7.0 * w / (3.0 * wb + 4.0 * wm);
        assert!(
            (c as f64 - exact).abs() < 1.0,
            "{}: {c} vs {exact}",
            o.name()
        );
    }
    // Equal weights give every object the same share; unusable weights fall back to that.
    for w in [[1.0, 1.0], [0.0, 0.0], [f64::NAN, -1.0]] {
        let p = DatasetParams {
            class_weights: w,
            ..params.clone()
        };
        assert_eq!(allocation(&objects, &p), vec![101; 7], "{w:?}");
    }
}
