use super::*;

fn pad(pads: &[PadFrame; 6], finger: usize, link: usize) -> PadFrame {
    pads[finger * LINKS_PER_FINGER + link]
}

#[test]
fn pads_face_each_other_in_the_preshape() {
    let h = HandModel::sdh();
    let pads = h.pads(&DAffine3::IDENTITY, h.preshape());
    for f in [1, 2] {
        let d = pad(&pads, 0, 1).normal.dot(pad(&pads, f, 1).normal);
        assert!(d < -0.9, "distal thumb vs finger {f}: {d}");
    }
    // Proximal pads are parallel when the proximal links are (θ = 0).
    let pads = h.pads(&DAffine3::IDENTITY, [0.0; 3]);
    assert!(pad(&pads, 0, 0).normal.dot(pad(&pads, 1, 0).normal) < -0.9);
    // Normals point into the grasp: toward the hand axis.
    let pads = h.pads(&DAffine3::IDENTITY, h.preshape());
    for p in &pads {
        assert!(p.normal.x * p.centre.x < 0.0, "{p:?}");
    }
}

#[test]
fn cell_count_is_486() {
    let h = HandModel::sdh();
    assert_eq!(h.cell_count(), 486);
    let pads = h.pads(&DAffine3::IDENTITY, h.preshape());
    assert_eq!(pads.iter().map(PadFrame::cell_count).sum::<usize>(), 486);
}

#[test]
fn closing_moves_pads_toward_the_axis() {
    let h = HandModel::sdh();
    let open = h.pads(&DAffine3::IDENTITY, h.preshape());
    let half = h.pads(&DAffine3::IDENTITY, [0.0; 3]);
    for (a, b) in open.iter().zip(&half) {
        assert!(b.centre.x.abs() < a.centre.x.abs(), "{a:?} -> {b:?}");
    }
}

#[test]
fn pads_lie_on_the_inner_faces_of_their_boxes() {
    let h = HandModel::sdh();
    let pose = h.approach_pose(
        TouchAction {
            angle: 0.7,
            height: 0.1,
        },
        DVec2::new(0.2, -0.1),
        0.3,
    );
    let angles = [0.1, -0.2, 0.4];
    let pads = h.pads(&pose, angles);
    let boxes = h.link_boxes(&pose, angles);
    for p in &pads {
        let b = boxes[1 + p.finger * 2 + p.link];
        for (r, c) in [(0, 0), (p.rows - 1, p.cols - 1)] {
            let local = b.rotation.inverse() * (p.cell_position(r, c) - b.centre);
            assert!((local.x + b.half_extents.x).abs() < 1e-12, "{local}");
            assert!(local.y.abs() <= b.half_extents.y + 1e-12);
            assert!(local.z.abs() <= b.half_extents.z + 1e-12);
        }
        let n = b.rotation * DVec3::NEG_X;
        assert!((n - p.normal).length() < 1e-12);
    }
}

#[test]
fn approach_pose_points_z_at_the_axis() {
    let h = HandModel::sdh();
    let axis = DVec2::new(0.3, -0.2);
    for a in [0.0, 0.5, 2.0, 3.1] {
        let action = TouchAction {
            angle: a,
            height: 0.07,
        };
        let pose = h.approach_pose(action, axis, 0.25);
        let palm = pose.translation;
        assert!((palm.z - 0.07).abs() < 1e-12);
        let to_axis = (axis.extend(0.07) - palm).normalize();
        assert!((pose.transform_vector3(DVec3::Z) - to_axis).length() < 1e-12);
        assert!((pose.transform_vector3(DVec3::Y) - DVec3::Z).length() < 1e-12);
        assert!((pose.matrix3.determinant() - 1.0).abs() < 1e-12);
        let back = axis + DVec2::new(a.cos(), a.sin()) * 0.25;
        assert!((palm.truncate() - back).length() < 1e-12);
    }
}

#[test]
fn action_grid_is_9_by_6_centred_on_the_centroid() {
    let g = HandModel::action_grid(DVec3::new(0.0, 0.0, 0.08), 9, 22.5f64.to_radians(), 6, 0.02);
    assert_eq!(g.len(), 54);
    assert!((g.last().map_or(0.0, |a| a.angle) - std::f64::consts::PI).abs() < 1e-12);
    let hs: Vec<f64> = g[..6].iter().map(|a| a.height).collect();
    for (h, e) in hs.iter().zip([0.03, 0.05, 0.07, 0.09, 0.11, 0.13]) {
        assert!((h - e).abs() < 1e-12, "{hs:?}");
    }
}

#[test]
fn sweep_radius_bounds_point_motion() {
    let h = HandModel::sdh();
    let radii = h.link_sweep_radii();
    let dt = 1e-4;
    for f in 0..3 {
        for k in 0..20 {
            let t = h.open_angle + k as f64 * 0.05;
            let a = h.finger_boxes(&DAffine3::IDENTITY, f, t);
            let b = h.finger_boxes(&DAffine3::IDENTITY, f, t + dt);
            for ((ba, bb), r) in a.iter().zip(&b).zip(radii) {
                for s in [
                    DVec3::ONE,
                    DVec3::new(-1.0, 1.0, 1.0),
                    DVec3::new(1.0, -1.0, 1.0),
                ] {
                    let pa = ba.centre + ba.rotation * (ba.half_extents * s);
                    let pb = bb.centre + bb.rotation * (bb.half_extents * s);
                    assert!((pb - pa).length() <= r * dt * 1.0001);
                }
            }
        }
    }
}
