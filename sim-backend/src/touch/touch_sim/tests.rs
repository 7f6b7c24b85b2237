use glam::{DVec2, DVec3, Vec3};
use rand::SeedableRng;
use rand::rngs::SmallRng;

use super::*;
use crate::touch::objects::{ObjectPose, TouchObject, paper_object};

fn object(name: &str, x: f32, y: f32, yaw: f32) -> TouchObject {
    TouchObject::new(
        paper_object(name).expect("paper object"),
        ObjectPose::new(x, y, yaw),
    )
}

/// A hand that neither pushes the object nor blurs cell positions.
fn exact_hand() -> TactileHand {
    TactileHand {
        position_noise: 0.0,
        shift: ShiftNoise::NONE,
        ..TactileHand::default()
    }
}

fn sd(o: &TouchObject, p: Vec3) -> f32 {
    Scene::new(o).signed_distance(p)
}

#[test]
fn box_side_touch_reads_both_opposing_faces() {
    // box-3 is 8 (x) × 6 (y) cm; from +x the grasp closes across y.
    let mut o = object("box-3", 0.0, 0.0, 0.0);
    let hand = exact_hand();
    let mut rng = SmallRng::seed_from_u64(1);
    let action = TouchAction {
        angle: 0.0,
        height: 0.08,
    };
    let out = hand.touch(&mut o, action, DVec2::ZERO, &mut rng);
    assert_eq!(out.finger_touched, [true; 3], "{out:?}");
    let thumb: Vec<_> = out.cells.iter().filter(|c| c.finger == 0).collect();
    let fingers: Vec<_> = out.cells.iter().filter(|c| c.finger != 0).collect();
    assert!(!thumb.is_empty() && !fingers.is_empty());
    // Thumb at −hand x = +y world, fingers at −y.
    for c in &thumb {
        assert!((c.position.y - 0.03).abs() < 2e-3, "{c:?}");
    }
    for c in &fingers {
        assert!((c.position.y + 0.03).abs() < 2e-3, "{c:?}");
    }
    for c in &out.cells {
        assert!(sd(&o, c.position).abs() < 2e-3, "{c:?}");
        assert!(c.pressure > 0.0 && c.pressure <= 1.0);
    }
    // The upper finger's cells are above the lower finger's.
    let mean_z = |f: usize| {
        let zs: Vec<f32> = out
            .cells
            .iter()
            .filter(|c| c.finger == f)
            .map(|c| c.position.z)
            .collect();
        zs.iter().sum::<f32>() / zs.len().max(1) as f32
    };
    assert!(mean_z(1) > 0.08 + 0.02 && mean_z(2) < 0.08 - 0.02);
    assert!(out.cells.len() <= 486);
}

#[test]
fn cylinder_touch_contacts_both_sides() {
    let mut o = object("cyl-3", 0.2, -0.1, 0.0);
    let hand = exact_hand();
    let mut rng = SmallRng::seed_from_u64(2);
    let axis = DVec2::new(0.2, -0.1);
    let action = TouchAction {
        angle: 1.0,
        height: 0.07,
    };
    let out = hand.touch(&mut o, action, axis, &mut rng);
    let across = out.hand_pose.transform_vector3(DVec3::X).as_vec3();
    let side = |c: &TouchedCell| (c.position.truncate() - axis.as_vec2()).dot(across.truncate());
    let thumb = out.cells.iter().filter(|c| c.finger == 0).count();
    let fingers = out.cells.iter().filter(|c| c.finger != 0).count();
    assert!(thumb > 0 && fingers > 0, "{out:?}");
    for c in &out.cells {
        let r = (c.position.truncate() - axis.as_vec2()).length();
        assert!((r - 0.0375).abs() < 2e-3, "{c:?} r {r}");
        // Thumb at −hand x, fingers at +hand x.
        assert_eq!(side(c) > 0.0, c.finger != 0, "{c:?}");
    }
}

#[test]
fn touch_above_the_top_senses_nothing_and_moves_nothing() {
    let mut o = object("box-2", 0.0, 0.0, 0.3);
    let before = o.pose;
    let hand = TactileHand::default();
    let mut rng = SmallRng::seed_from_u64(3);
    let action = TouchAction {
        angle: 0.5,
        height: 0.12,
    };
    let out = hand.touch(&mut o, action, DVec2::ZERO, &mut rng);
    assert!(out.cells.is_empty());
    assert_eq!(out.finger_touched, [false; 3]);
    assert_eq!(out.shift, (0.0, 0.0, 0.0));
    assert_eq!(o.pose, before);
    assert!(out.palm_distance.abs() < 1e-9, "palm reaches the axis");
}

#[test]
fn without_shift_noise_the_object_stays_put() {
    let mut o = object("spray-1", 0.1, 0.1, 0.4);
    let before = o.pose;
    let hand = TactileHand {
        shift: ShiftNoise::NONE,
        ..TactileHand::default()
    };
    let mut rng = SmallRng::seed_from_u64(4);
    let c = o.world_centroid();
    for angle in [0.0, 1.2, 2.5] {
        let action = TouchAction {
            angle,
            height: f64::from(c.z),
        };
        let out = hand.touch(&mut o, action, DVec2::new(0.1, 0.1), &mut rng);
        assert!(!out.cells.is_empty(), "angle {angle}");
        assert_eq!(out.shift, (0.0, 0.0, 0.0));
    }
    assert_eq!(o.pose, before);
}

#[test]
fn a_push_moves_the_object_and_the_cells_see_the_new_pose() {
    let mut o = object("cyl-1", 0.0, 0.0, 0.0);
    let hand = TactileHand {
        position_noise: 0.0,
        ..TactileHand::default()
    };
    let mut rng = SmallRng::seed_from_u64(5);
    let action = TouchAction {
        angle: 2.0,
        height: 0.06,
    };
    let out = hand.touch(&mut o, action, DVec2::ZERO, &mut rng);
    assert!(out.shift != (0.0, 0.0, 0.0));
    assert!((o.pose.translation.x - out.shift.0).abs() < 1e-7);
    assert!((o.pose.yaw - out.shift.2).abs() < 1e-7);
    assert!(!out.cells.is_empty());
    for c in &out.cells {
        assert!(sd(&o, c.position).abs() < 2e-3, "{c:?}");
    }
}

#[test]
fn touches_are_reproducible_from_the_seed() {
    let run = || {
        let mut o = object("spray-2", 0.0, 0.0, 0.0);
        let mut rng = SmallRng::seed_from_u64(9);
        let action = TouchAction {
            angle: 0.7,
            height: 0.09,
        };
        let out = TactileHand::default().touch(&mut o, action, DVec2::ZERO, &mut rng);
        (out, o.pose)
    };
    assert_eq!(run(), run());
}

fn cloud(o: &TouchObject, eye: Vec3, noise: &CloudNoise, seed: u64) -> Vec<Vec3> {
    let mut rng = SmallRng::seed_from_u64(seed);
    let target = o.world_centroid();
    camera_cloud(
        o,
        eye,
        target,
        &glance::render::PinholeCamera::kinect_640x480(),
        noise,
        &mut rng,
    )
}

#[test]
fn camera_sees_only_the_near_side() {
    let o = object("cyl-3", 0.0, 0.0, 0.0);
    let eye = Vec3::new(1.0, 0.0, 0.5);
    let pts = cloud(&o, eye, &CloudNoise::NONE, 1);
    assert!(pts.len() > 2000, "{}", pts.len());
    let h = o.shape.height();
    let mut facing = 0;
    for p in &pts {
        assert!(sd(&o, *p).abs() < 1e-4, "{p}");
        let n = if p.z > h - 1e-4 {
            Vec3::Z
        } else {
            p.truncate().normalize().extend(0.0)
        };
        if n.dot(eye - *p) > 0.0 {
            facing += 1;
        }
        // Nothing from the far half of the cylinder (beyond the axis, seen from the camera).
        assert!(p.x > -1e-3 || p.z > h - 1e-4, "{p}");
    }
    assert!(
        facing as f64 >= 0.995 * pts.len() as f64,
        "{facing}/{}",
        pts.len()
    );
}

#[test]
fn camera_noise_grows_with_distance() {
    let o = object("box-3", 0.0, 0.0, 0.0);
    let rms = |d: f32| {
        let eye = Vec3::new(d, 0.0, 0.3 * d);
        let pts = cloud(&o, eye, &CloudNoise::KINECT, 7);
        let s: f32 = pts.iter().map(|p| sd(&o, *p).powi(2)).sum();
        ((s / pts.len() as f32).sqrt(), pts.len())
    };
    let (near, n_near) = rms(0.8);
    let (far, n_far) = rms(2.0);
    assert!(n_near > n_far && n_far > 300, "{n_near} {n_far}");
    assert!(far > 2.5 * near, "rms {near} at 0.8 m, {far} at 2 m");
    assert!(near < 4e-3, "{near}");
}

#[test]
fn the_table_hides_nothing_above_it_and_blocks_views_from_below() {
    let o = object("box-2", 0.0, 0.0, 0.0);
    assert!(!cloud(&o, Vec3::new(1.0, 0.2, 0.6), &CloudNoise::NONE, 1).is_empty());
    // From under the table, the ray crosses z = 0 first.
    let under = cloud(&o, Vec3::new(1.0, 0.2, -0.3), &CloudNoise::NONE, 1);
    assert!(under.is_empty(), "{}", under.len());
}

/// Contact statistics over the paper's grid for every object (`cargo test -- --ignored
/// --nocapture survey`).
#[test]
#[ignore]
fn survey() {
    let hand = TactileHand::default();
    for name in crate::touch::objects::PAPER_OBJECTS {
        let mut o = object(name, 0.0, 0.0, 0.0);
        let c = o.world_centroid().as_dvec3();
        let grid = HandModel::action_grid(c, 9, 22.5f64.to_radians(), 6, 0.02);
        let mut rng = SmallRng::seed_from_u64(11);
        let (mut touches, mut cells, mut touched) = (0, 0, 0);
        let valid: Vec<_> = grid
            .into_iter()
            .filter(|a| o.shape.valid_height(a.height))
            .collect();
        for a in &valid {
            let out = hand.touch(&mut o, *a, c.truncate(), &mut rng);
            touches += 1;
            cells += out.cells.len();
            touched += usize::from(!out.cells.is_empty());
        }
        println!(
            "{name}: {touches} touches, {touched} with contact, {:.1} cells/touch, drift {:?}",
            cells as f64 / touches as f64,
            o.pose
        );
    }
}

#[test]
fn touching_fingers_stop_at_the_squeeze_depth() {
    let hand = exact_hand();
    let mut rng = SmallRng::seed_from_u64(6);
    for (name, angle) in [("cyl-1", 0.3), ("box-1", 1.2), ("spray-3", 2.8)] {
        let mut o = object(name, 0.0, 0.0, 0.0);
        let h = f64::from(o.world_centroid().z);
        let action = TouchAction { angle, height: h };
        let out = hand.touch(&mut o, action, DVec2::ZERO, &mut rng);
        assert!(out.finger_touched.iter().any(|&t| t), "{name}");
        let scene = Scene::new(&o);
        for f in 0..FINGERS {
            let depth = hand
                .model
                .finger_boxes(&out.hand_pose, f, out.finger_angles[f])
                .iter()
                .map(|b| scene.depth(b))
                .fold(0.0f32, f32::max);
            if out.finger_touched[f] {
                assert!(
                    (f64::from(depth) - hand.squeeze).abs() < 1e-4,
                    "{name} {f}: {depth}"
                );
            } else {
                assert!(depth < 1e-6 && out.finger_angles[f] == hand.model.closed_angle);
            }
        }
    }
}
