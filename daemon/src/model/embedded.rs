//! glance's own robot, generated in code so that glance runs with no files: a 7-DoF arm
//! (alternating z and y axes, like the KUKA iiwa) with a three-finger hand whose thumb opposes
//! two fingers (the preshape of paper A), built from URDF primitives.

use std::fmt::Write as _;
use std::path::Path;

use super::{
    MeshResolver, ModelError, RobotModel, Tessellation, parse_urdf, parse_urdf_tessellated,
};

/// Name of the embedded robot.
pub const EMBEDDED_ROBOT_NAME: &str = "glance_arm";

struct Segment {
    axis: &'static str,
    offset: f64,
    radius: f64,
    length: f64,
    limit: f64,
}

/// Arm joints 1–7: axis, distance from the previous joint, link cylinder radius and length,
/// symmetric limit (rad).
const ARM: [Segment; 7] = [
    Segment {
        axis: "0 0 1",
        offset: 0.12,
        radius: 0.065,
        length: 0.24,
        limit: 2.96,
    },
    Segment {
        axis: "0 1 0",
        offset: 0.24,
        radius: 0.06,
        length: 0.22,
        limit: 2.09,
    },
    Segment {
        axis: "0 0 1",
        offset: 0.22,
        radius: 0.055,
        length: 0.20,
        limit: 2.96,
    },
    Segment {
        axis: "0 -1 0",
        offset: 0.20,
        radius: 0.055,
        length: 0.20,
        limit: 2.09,
    },
    Segment {
        axis: "0 0 1",
        offset: 0.20,
        radius: 0.05,
        length: 0.18,
        limit: 2.96,
    },
    Segment {
        axis: "0 1 0",
        offset: 0.18,
        radius: 0.045,
        length: 0.08,
        limit: 2.09,
    },
    Segment {
        axis: "0 0 1",
        offset: 0.08,
        radius: 0.04,
        length: 0.04,
        limit: 3.05,
    },
];

/// Fingers: name, position on the palm, yaw (the thumb faces the two fingers).
const FINGERS: [(&str, [f64; 3], f64); 3] = [
    ("thumb", [0.03, 0.0, 0.04], std::f64::consts::PI),
    ("finger_a", [-0.03, 0.025, 0.04], 0.0),
    ("finger_b", [-0.03, -0.025, 0.04], 0.0),
];

/// Colours of the arm (a KUKA-like orange) and of the hand (dark grey), linear RGB.
pub const ARM_COLOUR: [f32; 3] = [0.882, 0.51, 0.176];
/// See [`ARM_COLOUR`].
pub const HAND_COLOUR: [f32; 3] = [0.275, 0.275, 0.306];

fn visual(out: &mut String, xyz: [f64; 3], geometry: &str) {
    visual_of(out, xyz, geometry, "arm");
}

fn visual_of(out: &mut String, xyz: [f64; 3], geometry: &str, material: &str) {
    let _ = writeln!(
        out,
        "    <visual><origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/><geometry>{geometry}</geometry>\
         <material name=\"{material}\"/></visual>",
        xyz[0], xyz[1], xyz[2]
    );
}

/// The embedded robot's URDF text.
pub fn embedded_urdf() -> String {
    let mut s = format!("<?xml version=\"1.0\"?>\n<robot name=\"{EMBEDDED_ROBOT_NAME}\">\n");
    for (name, c) in [("arm", ARM_COLOUR), ("hand", HAND_COLOUR)] {
        let _ = writeln!(
            s,
            "  <material name=\"{name}\"><color rgba=\"{} {} {} 1\"/></material>",
            c[0], c[1], c[2]
        );
    }
    s += "  <link name=\"base_link\">\n";
    visual(
        &mut s,
        [0.0, 0.0, 0.06],
        "<cylinder radius=\"0.09\" length=\"0.12\"/>",
    );
    s += "  </link>\n";
    let mut parent = "base_link".to_string();
    for (i, seg) in ARM.iter().enumerate() {
        let link = format!("link_{}", i + 1);
        let _ = writeln!(
            s,
            "  <joint name=\"joint_{n}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"{link}\"/>\
             <origin xyz=\"0 0 {o}\" rpy=\"0 0 0\"/><axis xyz=\"{a}\"/>\
             <limit lower=\"{lo}\" upper=\"{hi}\" effort=\"100\" velocity=\"1.7\"/></joint>",
            n = i + 1,
            o = seg.offset,
            a = seg.axis,
            lo = -seg.limit,
            hi = seg.limit
        );
        let _ = writeln!(s, "  <link name=\"{link}\">");
        visual(
            &mut s,
            [0.0, 0.0, seg.length / 2.0],
            &format!(
                "<cylinder radius=\"{}\" length=\"{}\"/>",
                seg.radius, seg.length
            ),
        );
        if seg.axis.contains('1') && !seg.axis.ends_with('1') {
            // A sphere at each pitch joint closes the elbow.
            visual(
                &mut s,
                [0.0; 3],
                &format!("<sphere radius=\"{}\"/>", seg.radius * 1.1),
            );
        }
        s += "  </link>\n";
        parent = link;
    }
    let _ = writeln!(
        s,
        "  <joint name=\"hand_mount\" type=\"fixed\"><parent link=\"{parent}\"/><child link=\"hand\"/><origin xyz=\"0 0 0.04\" rpy=\"0 0 0\"/></joint>"
    );
    s += "  <link name=\"hand\">\n";
    visual_of(
        &mut s,
        [0.0, 0.0, 0.02],
        "<box size=\"0.09 0.09 0.04\"/>",
        "hand",
    );
    s += "  </link>\n";
    for (name, p, yaw) in FINGERS {
        let _ = writeln!(
            s,
            "  <joint name=\"{name}_proximal\" type=\"revolute\"><parent link=\"hand\"/><child link=\"{name}_1\"/>\
             <origin xyz=\"{} {} {}\" rpy=\"0 0 {yaw}\"/><axis xyz=\"0 1 0\"/>\
             <limit lower=\"-0.2\" upper=\"1.6\" effort=\"5\" velocity=\"2\"/></joint>",
            p[0], p[1], p[2]
        );
        let _ = writeln!(s, "  <link name=\"{name}_1\">");
        visual_of(
            &mut s,
            [0.0, 0.0, 0.025],
            "<box size=\"0.02 0.02 0.05\"/>",
            "hand",
        );
        s += "  </link>\n";
        let _ = writeln!(
            s,
            "  <joint name=\"{name}_distal\" type=\"revolute\"><parent link=\"{name}_1\"/><child link=\"{name}_2\"/>\
             <origin xyz=\"0 0 0.05\" rpy=\"0 0 0\"/><axis xyz=\"0 1 0\"/>\
             <limit lower=\"0\" upper=\"1.6\" effort=\"5\" velocity=\"2\"/></joint>"
        );
        let _ = writeln!(s, "  <link name=\"{name}_2\">");
        visual_of(
            &mut s,
            [0.0, 0.0, 0.02],
            "<box size=\"0.018 0.018 0.04\"/>",
            "hand",
        );
        s += "  </link>\n";
    }
    s += "</robot>\n";
    s
}

/// The embedded robot with the simulator's finer tessellation (its "full-resolution" meshes).
pub fn embedded_robot_fine() -> RobotModel {
    parse_urdf_tessellated(
        &embedded_urdf(),
        Path::new("<embedded robot>"),
        &MeshResolver::default(),
        Tessellation::FINE,
    )
    .unwrap_or_else(|e: ModelError| panic!("the embedded robot description is valid: {e}"))
}

/// The embedded robot, parsed from [`embedded_urdf`].
pub fn embedded_robot() -> RobotModel {
    parse_urdf(
        &embedded_urdf(),
        Path::new("<embedded robot>"),
        &MeshResolver::default(),
    )
    .unwrap_or_else(|e: ModelError| panic!("the embedded robot description is valid: {e}"))
}
