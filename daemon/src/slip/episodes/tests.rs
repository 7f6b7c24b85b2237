use glance_ipc::{GraspState, Header, Pose, WrenchLimits, WrenchSample};

use super::*;

const MOUNT: SensorMount = SensorMount::SIMULATED_HAND;
/// 1/650 s, ns.
const DT_NS: u64 = 1_538_462;

fn grasp(x: f64, grasped: bool) -> GraspState {
    GraspState {
        header: Header::new(0, 0, 0),
        object_id: grasped as u32,
        grasped: grasped as u32,
        hand_in_object: Pose {
            position: [if grasped { x } else { 0.0 }, 0.0, 0.0],
            orientation: [0.0, 0.0, 0.0, 1.0],
        },
        grip_force: if grasped { 12.0 } else { 0.0 },
        ..Default::default()
    }
}

/// A sensor-frame wrench sample of a hand-frame tangential force `f_t` along y_H.
fn wrench(f_t: f64) -> WrenchSample {
    let (force, torque) = MOUNT.to_sensor(&[0.0, f_t, 0.0], &[0.0; 3]);
    WrenchSample {
        header: Header::new(0, 0, 0),
        force,
        torque,
    }
}

/// A slide's load: rest, a linear ramp to `peak`, then sliding at 70 % of it.
fn slide_loads(peak: f64) -> Vec<f64> {
    let rest = 100;
    let ramp = 400;
    (0..rest + ramp + 200)
        .map(|i| match i {
            i if i < rest => 0.0,
            i if i < rest + ramp => peak * (i - rest + 1) as f64 / ramp as f64,
            _ => 0.7 * peak,
        })
        .collect()
}

/// Feeds a stream: per action, its grasp state (republished every 13 samples as the
/// simulator does at 50 Hz), its wrench samples, then 50 released samples.
fn feed(splitter: &mut EpisodeSplitter, actions: &[(f64, Vec<f64>)], t: &mut u64) {
    for (x, loads) in actions {
        let g = grasp(*x, true);
        for (i, &l) in loads.iter().enumerate() {
            if i % 13 == 0 {
                splitter.grasp(&g, *t);
            }
            splitter.wrench(&wrench(l), *t);
            *t += DT_NS;
        }
        splitter.grasp(&grasp(0.0, false), *t);
        for _ in 0..50 {
            splitter.wrench(&wrench(0.0), *t);
            *t += DT_NS;
        }
    }
}

#[test]
fn each_grasp_is_one_episode_and_its_peak_is_the_slip_force() {
    let mut s = EpisodeSplitter::new(WrenchLimits::default());
    let mut t = 1_000_000_000;
    let actions = [(0.05, slide_loads(6.0)), (0.15, slide_loads(9.0))];
    feed(&mut s, &actions, &mut t);
    let (episodes, counts) = s.finish();
    assert_eq!(episodes.len(), 2);
    assert_eq!(counts.wrench_samples, 2 * 700);
    assert_eq!(counts.released_samples, 2 * 50);
    assert_eq!(counts.rejected, 0);
    for (e, (x, loads)) in episodes.iter().zip(&actions) {
        assert_eq!(e.profile.len(), loads.len());
        assert_eq!(e.grasp.hand_in_object.position[0], *x);
        assert!(e.end_ns > e.start_ns);
        let ex = example_from_episode(
            e,
            TrainingAction::Slide,
            &[Feature::HandX],
            &MOUNT,
            &PeakOptions::default(),
        )
        .unwrap();
        let peak = loads.iter().cloned().fold(0.0, f64::max);
        assert_eq!(ex.features, vec![*x]);
        assert!(
            (ex.value - peak).abs() / peak < 0.02,
            "extracted {} true {peak}",
            ex.value
        );
    }
}

#[test]
fn a_changed_grasp_without_release_starts_a_new_episode() {
    let mut s = EpisodeSplitter::new(WrenchLimits::default());
    for (i, x) in [0.05, 0.05, 0.08].into_iter().enumerate() {
        s.grasp(&grasp(x, true), i as u64 * 10);
        s.wrench(&wrench(1.0), i as u64 * 10 + 1);
    }
    let (episodes, counts) = s.finish();
    assert_eq!(episodes.len(), 2);
    assert_eq!(episodes[0].profile.len(), 2);
    assert_eq!(episodes[1].profile.len(), 1);
    assert_eq!(counts.grasp_states, 3);
}

#[test]
fn invalid_samples_are_left_out_and_counted() {
    let mut s = EpisodeSplitter::new(WrenchLimits::default());
    s.grasp(&grasp(0.1, true), 0);
    s.wrench(&wrench(1.0), 1);
    let mut nan = wrench(2.0);
    nan.force[1] = f64::NAN;
    s.wrench(&nan, 2);
    let mut old = wrench(3.0);
    old.header.schema_version = 0;
    s.wrench(&old, 3);
    let mut bad_grasp = grasp(0.3, true);
    bad_grasp.hand_in_object.orientation = [0.0; 4];
    s.grasp(&bad_grasp, 4);
    s.wrench(&wrench(4.0), 5);
    let (episodes, counts) = s.finish();
    assert_eq!(counts.rejected, 3);
    assert_eq!(episodes.len(), 1, "the invalid grasp state changed nothing");
    let f_t: Vec<f64> = episodes[0]
        .profile
        .iter()
        .map(|p| MOUNT.to_hand(&[p[0], p[1], p[2]], &[p[3], p[4], p[5]]).0[1])
        .collect();
    assert_eq!(f_t.len(), 2);
    assert!((f_t[0] - 1.0).abs() < 1e-12 && (f_t[1] - 4.0).abs() < 1e-12);
}

#[test]
fn short_episodes_and_missing_features_are_errors() {
    let mut s = EpisodeSplitter::new(WrenchLimits::default());
    let mut t = 0;
    feed(
        &mut s,
        &[(0.1, vec![0.0; 20]), (0.2, slide_loads(5.0))],
        &mut t,
    );
    let (episodes, _) = s.finish();
    let short = example_from_episode(
        &episodes[0],
        TrainingAction::Slide,
        &[Feature::HandX],
        &MOUNT,
        &PeakOptions::default(),
    );
    assert!(
        matches!(short, Err(EpisodeError::TooShort { samples: 20, .. })),
        "{short:?}"
    );
    let missing = example_from_episode(
        &episodes[1],
        TrainingAction::Slide,
        &[Feature::HandX, Feature::Extra(0)],
        &MOUNT,
        &PeakOptions::default(),
    );
    let Err(e) = missing else {
        panic!("{missing:?}")
    };
    assert!(matches!(e, EpisodeError::MissingFeature(_)));
    assert!(e.to_string().contains("extra"), "{e}");
}

#[test]
fn nothing_held_gives_no_episode() {
    let mut s = EpisodeSplitter::new(WrenchLimits::default());
    s.grasp(&grasp(0.0, false), 0);
    s.wrench(&wrench(1.0), 1);
    let (episodes, counts) = s.finish();
    assert!(episodes.is_empty());
    assert_eq!(counts.released_samples, 1);
}
