//! Robot model: URDF loading, meshes, forward kinematics against independent hand-derived
//! kinematics, Jacobians against finite differences, and clear errors for bad URDFs.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
use std::path::{Path, PathBuf};

use glam::{DAffine3, DMat3, DVec3};
use glance::model::{MeshResolver, ModelError, RobotModel, embedded_robot, load_urdf, parse_urdf};

/// `../shared/robots` from the project root, when present (it is in CI, not on users' machines).
fn shared_robots() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/robots");
    if p.is_dir() {
        Some(p)
    } else {
        eprintln!("../shared/robots not present: skipping the real-robot checks");
        None
    }
}

fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
    (a - b).abs().max_element() < tol
}

/// Jacobian columns against central differences of the link pose.
fn check_jacobian(robot: &RobotModel, q: &[f64], link: usize) {
    let jac = robot.jacobian(q, link);
    let h = 1e-6;
    for d in 0..robot.dof() {
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        qp[d] += h;
        qm[d] -= h;
        let (tp, tm) = (
            robot.forward_kinematics(&qp)[link],
            robot.forward_kinematics(&qm)[link],
        );
        let v = (tp.translation - tm.translation) / (2.0 * h);
        // ω from Ṙ Rᵀ (skew-symmetric).
        let r = robot.forward_kinematics(q)[link].matrix3;
        let rdot = (tp.matrix3 - tm.matrix3) * (1.0 / (2.0 * h));
        let w: DMat3 = rdot * r.transpose();
        let omega = DVec3::new(w.y_axis.z, w.z_axis.x, w.x_axis.y);
        let c = jac[d];
        assert!(
            close(v, DVec3::new(c[0], c[1], c[2]), 1e-6),
            "joint {d}: linear {v} vs {:?}",
            &c[..3]
        );
        assert!(
            close(omega, DVec3::new(c[3], c[4], c[5]), 1e-6),
            "joint {d}: angular {omega} vs {:?}",
            &c[3..]
        );
    }
}

#[test]
fn embedded_robot_is_a_13_dof_arm_with_a_three_finger_hand() {
    let r = embedded_robot();
    assert_eq!(r.dof(), 13);
    assert_eq!(r.links.len(), 15);
    let hand = r.link_index("hand").unwrap();
    let poses = r.forward_kinematics(&[0.0; 13]);
    // Straight up: the sum of the joint offsets.
    assert!(
        close(poses[hand].translation, DVec3::new(0.0, 0.0, 1.28), 1e-12),
        "{}",
        poses[hand].translation
    );
    // Elbow (joint 4, axis −y) at +90°: the forearm tilts towards −x.
    let mut q = vec![0.0; 13];
    q[3] = FRAC_PI_2;
    let p = r.forward_kinematics(&q)[hand].translation;
    assert!(
        close(
            p,
            DVec3::new(-(0.2 + 0.18 + 0.08 + 0.04), 0.0, 0.12 + 0.24 + 0.22 + 0.2),
            1e-12
        ),
        "{p}"
    );
    let q: Vec<f64> = (0..13).map(|i| 0.3 * ((i * 7) % 5) as f64 - 0.5).collect();
    check_jacobian(&r, &q, hand);
    check_jacobian(&r, &q, r.link_index("thumb_2").unwrap());
}

/// Franka's documented modified DH parameters (Craig), an independent description of the arm.
fn panda_dh(q: &[f64]) -> DAffine3 {
    let a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088, 0.0];
    let d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0, 0.107];
    let alpha = [
        0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, 0.0,
    ];
    let mut t = DAffine3::IDENTITY;
    for i in 0..8 {
        let theta = if i < 7 { q[i] } else { 0.0 };
        t = t
            * DAffine3::from_rotation_x(alpha[i])
            * DAffine3::from_translation(DVec3::new(a[i], 0.0, 0.0))
            * DAffine3::from_rotation_z(theta)
            * DAffine3::from_translation(DVec3::new(0.0, 0.0, d[i]));
    }
    t
}

#[test]
fn panda_forward_kinematics_matches_franka_dh_and_the_jacobian_matches_differences() {
    let Some(dir) = shared_robots() else { return };
    let r = load_urdf(&dir.join("franka_panda/panda.urdf"), &[]).unwrap();
    assert_eq!(
        r.dof(),
        9,
        "7 arm joints + 2 finger joints: {:?}",
        r.joint_names()
    );
    let tris = r.visual_triangle_count();
    assert!((95_000..115_000).contains(&tris), "{tris} visual triangles");
    let link8 = r.link_index("panda_link8").unwrap();
    let at_zero = r.forward_kinematics(&[0.0; 9])[link8].translation;
    assert!(
        close(at_zero, DVec3::new(0.088, 0.0, 0.926), 1e-9),
        "{at_zero}"
    );
    for q7 in [
        [
            0.0,
            -FRAC_PI_4,
            0.0,
            -3.0 * FRAC_PI_4,
            0.0,
            FRAC_PI_2,
            FRAC_PI_4,
        ],
        [0.3, 0.2, -0.4, -1.8, 0.6, 1.2, -0.9],
    ] {
        let mut q = q7.to_vec();
        q.extend([0.02, 0.02]);
        let t = r.forward_kinematics(&q)[link8];
        let dh = panda_dh(&q7);
        assert!(
            close(t.translation, dh.translation, 1e-9),
            "{} vs {}",
            t.translation,
            dh.translation
        );
        assert!((t.matrix3 - dh.matrix3).abs_diff_eq(DMat3::ZERO, 1e-9));
        check_jacobian(&r, &q, link8);
        check_jacobian(&r, &q, r.link_index("panda_leftfinger").unwrap());
    }
}

#[test]
fn kuka_iiwa_forward_kinematics_at_hand_computed_poses() {
    let Some(dir) = shared_robots() else { return };
    let r = load_urdf(&dir.join("kuka_iiwa/model.urdf"), &[]).unwrap();
    assert_eq!(r.dof(), 7);
    let tris = r.visual_triangle_count();
    assert!((13_000..17_000).contains(&tris), "{tris} visual triangles");
    let l7 = r.link_index("lbr_iiwa_link_7").unwrap();
    // Upright: 0.36 + 0.42 + 0.40 + 0.081 (the R820 link lengths).
    let p = r.forward_kinematics(&[0.0; 7])[l7].translation;
    assert!(close(p, DVec3::new(0.0, 0.0, 1.261), 1e-9), "{p}");
    // Joint 2 (axis +y of link 1) at +90°: everything above the shoulder lies along +x.
    let p = r.forward_kinematics(&[0.0, FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0])[l7].translation;
    assert!(close(p, DVec3::new(0.901, 0.0, 0.36), 1e-9), "{p}");
    // And turned by joint 1 to +y.
    let p = r.forward_kinematics(&[FRAC_PI_2, FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0])[l7].translation;
    assert!(close(p, DVec3::new(0.0, 0.901, 0.36), 1e-9), "{p}");
    check_jacobian(&r, &[0.1, 0.5, -0.3, -1.2, 0.4, 0.8, 0.2], l7);
}

fn parse(text: &str) -> Result<RobotModel, ModelError> {
    parse_urdf(
        text,
        Path::new("test.urdf"),
        &MeshResolver {
            urdf_dir: std::env::temp_dir(),
            search_path: vec![],
        },
    )
}

const TWO_LINKS: &str = r#"<robot name="r"><link name="a"/><link name="b"/>
<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;

#[test]
fn urdf_errors_name_the_file_link_joint_or_path() {
    parse(TWO_LINKS).unwrap();
    let e = parse(&TWO_LINKS.replace("type=\"revolute\"", "type=\"floating\""))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("test.urdf") && e.contains("joint `j`") && e.contains("floating"),
        "{e}"
    );
    let e = parse(&TWO_LINKS.replace("type=\"revolute\"", "type=\"hinge\""))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("test.urdf") && e.contains("not a valid URDF"),
        "{e}"
    );
    let e = parse(&TWO_LINKS.replace("<child link=\"b\"/>", "<child link=\"c\"/>"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown link `c`"), "{e}");
    let cycle = r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
<joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
<joint name="j2" type="fixed"><parent link="b"/><child link="c"/></joint>
<joint name="j3" type="fixed"><parent link="c"/><child link="b"/></joint></robot>"#;
    let e = parse(cycle).unwrap_err().to_string();
    assert!(e.contains("not a tree") && e.contains("`b`"), "{e}");
    let missing = r#"<robot name="r"><link name="arm"><visual><geometry><mesh filename="package://nowhere/meshes/arm.stl"/></geometry></visual></link></robot>"#;
    let e = parse(missing).unwrap_err().to_string();
    assert!(
        e.contains("link `arm`") && e.contains("package://nowhere/meshes/arm.stl"),
        "{e}"
    );
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("arm.dae"), "<COLLADA/>").unwrap();
    let dae = r#"<robot name="r"><link name="arm"><visual><geometry><mesh filename="arm.dae"/></geometry></visual></link></robot>"#;
    let e = parse_urdf(
        dae,
        Path::new("r.urdf"),
        &MeshResolver {
            urdf_dir: dir.path().into(),
            search_path: vec![],
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("link `arm`") && e.contains("arm.dae") && e.contains("unsupported format"),
        "{e}"
    );
    std::fs::write(
        dir.path().join("broken.stl"),
        "solid x\nfacet normal 0 0 1\n  outer loop\n vertex 0 0\n",
    )
    .unwrap();
    let bad = r#"<robot name="r"><link name="arm"><visual><geometry><mesh filename="broken.stl"/></geometry></visual></link></robot>"#;
    let e = parse_urdf(
        bad,
        Path::new("r.urdf"),
        &MeshResolver {
            urdf_dir: dir.path().into(),
            search_path: vec![],
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("broken.stl"), "{e}");
}

#[test]
fn package_paths_resolve_against_the_urdf_folder_and_the_search_path() {
    let dir = tempfile::tempdir().unwrap();
    let pkg = dir.path().join("my_robot");
    std::fs::create_dir_all(pkg.join("urdf")).unwrap();
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    std::fs::write(
        pkg.join("meshes/part.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let r = MeshResolver {
        urdf_dir: pkg.join("urdf"),
        search_path: vec![],
    };
    assert_eq!(
        r.resolve("package://my_robot/meshes/part.obj", "l")
            .unwrap(),
        pkg.join("meshes/part.obj")
    );
    let other = MeshResolver {
        urdf_dir: dir.path().join("elsewhere"),
        search_path: vec![dir.path().into()],
    };
    assert_eq!(
        other
            .resolve("package://my_robot/meshes/part.obj", "l")
            .unwrap(),
        dir.path().join("my_robot/meshes/part.obj")
    );
    let urdf = r#"<robot name="r"><link name="l"><visual><geometry><mesh filename="package://my_robot/meshes/part.obj" scale="2 2 2"/></geometry></visual></link></robot>"#;
    let m = parse_urdf(urdf, Path::new("r.urdf"), &r).unwrap();
    assert_eq!(m.meshes[0].positions[1], glam::Vec3::new(2.0, 0.0, 0.0));
}

/// Link colours come from the URDF's materials: named top-level ones (the KUKA iiwa's Grey,
/// Blue, Orange) and the embedded robot's own (orange arm, dark grey hand).
#[test]
fn link_colours_come_from_the_urdf_materials() {
    let robot = glance::model::embedded_robot();
    let hand = robot.links.iter().position(|l| l.name == "hand").unwrap();
    let link1 = robot.links.iter().position(|l| l.name == "link_1").unwrap();
    assert_eq!(robot.link_colour(hand), Some(glance::model::HAND_COLOUR));
    assert_eq!(robot.link_colour(link1), Some(glance::model::ARM_COLOUR));
    let inline = r#"<robot name="r"><link name="a"><visual><geometry><box size="1 1 1"/></geometry>
        <material name="m"><color rgba="0.1 0.2 0.3 1"/></material></visual></link>
        <link name="b"><visual><geometry><box size="1 1 1"/></geometry></visual></link>
        <joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#;
    let r = glance::model::parse_urdf(
        inline,
        Path::new("inline.urdf"),
        &glance::model::MeshResolver::default(),
    )
    .unwrap();
    assert_eq!(r.link_colour(0), Some([0.1, 0.2, 0.3]));
    assert_eq!(r.link_colour(1), None, "no material, no colour");
    let Some(dir) = shared_robots() else { return };
    let iiwa = glance::model::load_urdf(&dir.join("kuka_iiwa/model.urdf"), &[]).unwrap();
    let colour = |name: &str| {
        let l = iiwa.links.iter().position(|l| l.name == name).unwrap();
        iiwa.link_colour(l)
    };
    assert_eq!(colour("lbr_iiwa_link_0"), Some([0.2, 0.2, 0.2]));
    assert_eq!(colour("lbr_iiwa_link_1"), Some([0.5, 0.7, 1.0]));
    let orange = colour("lbr_iiwa_link_3").unwrap();
    assert!((orange[1] - 0.4235).abs() < 1e-3, "{orange:?}");
}
