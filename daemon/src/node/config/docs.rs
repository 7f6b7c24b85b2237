//! The documented defaults: every section and key with a one-line comment, rendered with the
//! default values of [`GlanceConfig::default`] (`glance config defaults`, `--print-config`,
//! `docs/glance.toml`). Tests check that every key of the configuration is documented here and
//! every documented key exists, so the two cannot drift apart.

use super::GlanceConfig;

/// A table of the file.
struct SectionDoc {
    /// Dotted table path.
    path: &'static str,
    /// What it configures and who reads it.
    doc: &'static str,
}

/// A key of the file.
struct KeyDoc {
    /// Dotted key path.
    path: &'static str,
    /// One line.
    doc: &'static str,
    /// For a key unset by default: an example value, shown commented out.
    unset: Option<&'static str>,
}

const fn key(path: &'static str, doc: &'static str) -> KeyDoc {
    KeyDoc {
        path,
        doc,
        unset: None,
    }
}

const fn unset(path: &'static str, doc: &'static str, example: &'static str) -> KeyDoc {
    KeyDoc {
        path,
        doc,
        unset: Some(example),
    }
}

const HEADER: &str = "\
# glance configuration: one file for every glance process. Each process reads it with
# `--config FILE` and uses its own sections (named above each one); an unknown section or key,
# or a value of the wrong type, is an error in any section. `glance config check FILE` reports
# every error with its line. Every key is optional: shown here with its default; a key shown
# commented out is unset by default. Relative paths are relative to this file.
";

const SECTIONS: &[SectionDoc] = &[
    SectionDoc {
        path: "ipc",
        doc: "Service names (every process).",
    },
    SectionDoc {
        path: "slip",
        doc: "The slip-boundary loop (glanced).",
    },
    SectionDoc {
        path: "slip.sensor",
        doc: "The wrist F/T sensor: accepted range and mount (glanced).",
    },
    SectionDoc {
        path: "rt",
        doc: "Real-time set-up of glanced's slip loop; each part is tried and may be refused (logged). The other processes ask for none.",
    },
    SectionDoc {
        path: "pose",
        doc: "The robot pose tracker, virtual visual servoing on camera/rgbd (glanced).",
    },
    SectionDoc {
        path: "camera",
        doc: "The RGB-D camera: glance-sim renders with these intrinsics from this mount; glanced's tracker uses the intrinsics only with pose.intrinsics = \"camera\", never the mount.",
    },
    SectionDoc {
        path: "sim",
        doc: "The simulated hand, wrist sensor, arm and camera (glance-sim).",
    },
    SectionDoc {
        path: "sim.hold",
        doc: "The hold scenario: a constant wrench at a fixed grasp (glance-sim).",
    },
    SectionDoc {
        path: "sim.training",
        doc: "The training scenario: paper B's training actions of one kind, one grasp each, then the simulator stops (glance-sim).",
    },
    SectionDoc {
        path: "touch",
        doc: "Touch planning (glance-touchd).",
    },
    SectionDoc {
        path: "touch.exploration",
        doc: "Touch planning's model, action space, descriptors and registration (glance-touchd).",
    },
    SectionDoc {
        path: "touch.exploration.surface",
        doc: "The GP implicit surface (paper A, Section III-B).",
    },
    SectionDoc {
        path: "touch.exploration.planner",
        doc: "The action space and the hand simulated against the model (paper A, Section III-C).",
    },
    SectionDoc {
        path: "touch.exploration.descriptor",
        doc: "The shape descriptors (paper A, Section III-D).",
    },
    SectionDoc {
        path: "touch.exploration.icp",
        doc: "Registration of later views to the first (trimmed ICP).",
    },
    SectionDoc {
        path: "gate",
        doc: "Task gating (glance-gated).",
    },
];

const KEYS: &[KeyDoc] = &[
    key(
        "ipc.prefix",
        "Service-name prefix; instances with different prefixes never see each other.",
    ),
    key("slip.rate_hz", "Loop rate, Hz (1..=10000)."),
    unset(
        "slip.model",
        "Slip model file (`glance slip train` writes one); unset: every state carries NO_MODEL.",
        "\"slip-model.toml\"",
    ),
    key(
        "slip.stale_periods",
        "The wrench is stale after this many periods without a sample (≥ 1).",
    ),
    key(
        "slip.grasp_timeout_ms",
        "The grasp state is stale after this long without an update, ms.",
    ),
    key(
        "slip.tare_on_grasp",
        "Tare the sensor at the start of each grasp (bias = mean unloaded reading).",
    ),
    key(
        "slip.sensor.force_limit",
        "Largest accepted |force| per axis, N; samples beyond are rejected (ATI Mini45).",
    ),
    key(
        "slip.sensor.torque_limit",
        "Largest accepted |torque| per axis, N·m.",
    ),
    key(
        "slip.sensor.hand_from_sensor",
        "Rotation from the sensor to the hand frame, row-major (the simulated hand's mount).",
    ),
    key(
        "slip.sensor.sensor_in_hand",
        "Sensor origin in the hand frame, m.",
    ),
    key(
        "rt.priority",
        "SCHED_FIFO priority, 1..=99; 0: the default scheduler.",
    ),
    unset(
        "rt.cpu",
        "CPU to pin the loop thread to; unset: not pinned.",
        "1",
    ),
    key(
        "rt.lock_memory",
        "Lock all memory (mlockall) against page faults.",
    ),
    key(
        "pose.enabled",
        "Run the tracker on camera/rgbd, publishing pose/estimate (`glanced --pose`).",
    ),
    unset(
        "pose.urdf",
        "Robot description (URDF); unset: the embedded robot.",
        "\"robot/robot.urdf\"",
    ),
    key(
        "pose.package_path",
        "Folders holding ROS packages, for package:// mesh paths.",
    ),
    key(
        "pose.simplify_mm",
        "Track with a mesh simplified to within this many mm (0: the full mesh).",
    ),
    key(
        "pose.camera_eye",
        "Initial guess of the camera position in the robot base frame, m.",
    ),
    key(
        "pose.camera_target",
        "Initial guess of the point the camera looks at, m (≠ camera_eye).",
    ),
    key(
        "pose.max_iterations",
        "Servoing iterations at most per frame (1..=500).",
    ),
    key(
        "pose.use_depth",
        "Use depth (3-D) features as well as edges.",
    ),
    key(
        "pose.refine_edge_weight",
        "With depth: once converged, refine with the edge residuals weighted by this (0..=1; \
         1: edges at full weight, no refinement unless depth_match refines). Shading moves image edges inward by a fraction of a pixel; the \
         depth points' minimum is closer to the truth.",
    ),
    key(
        "pose.depth_match",
        "With depth: how a model surface point finds its observed point: \"nearest\" (in 3-D, \
         paper C), \"same-pixel\" (on its own pixel: unbiased by the sensor's axial noise, a \
         narrow basin) or \"nearest-then-same-pixel\" (nearest until converged, then its own \
         pixel).",
    ),
    key(
        "pose.estimate_joints",
        "Estimate joint-angle corrections as well.",
    ),
    key(
        "pose.reinit_after",
        "Frames in a row without convergence before the estimate is reset to the guess.",
    ),
    key(
        "pose.fusion_time_s",
        "Camera fixed to the robot base: converged frames are fused, each weighted by what it \
         says about each direction, forgetting with this time constant, s (0: each frame's \
         own estimate).",
    ),
    key(
        "pose.intrinsics",
        "Tracker intrinsics: \"frame\" (what each frame carries) or \"camera\" ([camera]'s).",
    ),
    key(
        "pose.keypoints",
        "Start from ORB keypoints matched against the model's after start-up and a lost track \
         (paper C, III-C.3), as well as from the guess.",
    ),
    unset(
        "pose.keypoint_database",
        "Model keypoint database from `glance vvs keypoints` (relative to this file); unset: \
         built from the robot at start-up, in the background (a few seconds).",
        "\"robot/keypoints.glkp\"",
    ),
    key("camera.fx", "Focal length in x, px."),
    key("camera.fy", "Focal length in y, px."),
    key(
        "camera.cx",
        "Principal point x, px (pixel centres at integers).",
    ),
    key("camera.cy", "Principal point y, px."),
    key("camera.width", "Image width, px (at most 640)."),
    key("camera.height", "Image height, px (at most 480)."),
    key(
        "camera.eye",
        "Where the simulated camera is, robot base frame, m (ground truth; no estimator reads it).",
    ),
    key(
        "camera.target",
        "The point the simulated camera looks at, robot base frame, m (≠ eye).",
    ),
    key(
        "sim.scenario",
        "\"manipulate\" (grasp, lift, transport, pour, release; repeats), \"hold\" or \"training\".",
    ),
    key(
        "sim.noise",
        "Sensor noise, bias, drift and quantisation (false: an ideal sensor).",
    ),
    key("sim.seed", "Seed of the sensor and camera noise."),
    key(
        "sim.wrench_rate_hz",
        "Wrench and joint-state rate, Hz (1..=10000).",
    ),
    key(
        "sim.grasp_rate_hz",
        "Grasp-state rate, Hz (also on every change; ≤ wrench_rate_hz).",
    ),
    key(
        "sim.nan_every",
        "Fault injection: make every n-th wrench sample NaN (0: never).",
    ),
    key(
        "sim.camera",
        "Also stream RGB-D frames (30 Hz) and the true camera pose.",
    ),
    key(
        "sim.encoder_noise",
        "Encoder noise σ of the published joint states, rad.",
    ),
    key(
        "sim.encoder_bias",
        "Encoder bias of the published joint states, rad.",
    ),
    key(
        "sim.hold.wrench",
        "Hand-frame wrench fx, fy, fz, tx, ty, tz, N and N·m.",
    ),
    key("sim.hold.grasp_x", "Grasp position along the box, m."),
    key("sim.hold.grip_force", "Grip force, N."),
    key(
        "sim.training.action",
        "\"slide\" (trains f_slip), \"push\" or \"rotate\" (train τ_slip).",
    ),
    key(
        "sim.training.count",
        "Number of actions, at grasp positions spread along the box (≥ 1).",
    ),
    key("sim.training.grip_force", "Commanded grip force, N (> 0)."),
    key(
        "touch.strategy",
        "Next touch: \"ordered\" (maximum variance), \"random\" or \"exhaustive\".",
    ),
    key("touch.seed", "Seed of the random strategy."),
    key(
        "touch.register",
        "Register each later view to the first (ICP); false: integrate contacts as they come.",
    ),
    unset(
        "touch.references",
        "Reference library for category scores (`glance experiment touch` writes one).",
        "\"references.json\"",
    ),
    unset(
        "touch.snapshot_dir",
        "After every update write model.ply, visual.csv and tactile.csv into this folder.",
        "\"touch-snapshots\"",
    ),
    key(
        "touch.exploration.surface.scene_side_m",
        "Side L of the scene cube around the centroid, m (paper: 30 cm).",
    ),
    key(
        "touch.exploration.surface.noise_variance",
        "Observation noise σ_n² of the targets (paper: 0.1).",
    ),
    key(
        "touch.exploration.surface.length_unit_m",
        "Length unit of the GP inputs, m (sets the thin-plate prior scale against σ_n²).",
    ),
    key(
        "touch.exploration.surface.visual_budget",
        "Visual points kept after thinning (paper: about two thousand).",
    ),
    key(
        "touch.exploration.surface.exterior_per_edge",
        "Exterior points per edge of the scene cube (a k×k×k lattice's boundary).",
    ),
    key(
        "touch.exploration.surface.interior_offset_m",
        "Interior point offset from the centroid along the view, m (paper: 1 cm).",
    ),
    key(
        "touch.exploration.surface.touch_cell_m",
        "Cell of the grid each touch's points are thinned on, m.",
    ),
    key(
        "touch.exploration.surface.voxel_m",
        "Voxel side of the mean grid, m (paper: 0.75 cm).",
    ),
    key(
        "touch.exploration.planner.n_angles",
        "Approach angles (paper: 9).",
    ),
    key(
        "touch.exploration.planner.angle_step_deg",
        "Angle between approaches, degrees (paper: 22.5).",
    ),
    key("touch.exploration.planner.n_heights", "Heights (paper: 6)."),
    key(
        "touch.exploration.planner.height_step_m",
        "Height step, m (paper: 2 cm).",
    ),
    key(
        "touch.exploration.planner.table_height_m",
        "Table height, m.",
    ),
    key(
        "touch.exploration.planner.min_palm_height_m",
        "Lowest palm height above the table, m (the lower finger must clear it).",
    ),
    key(
        "touch.exploration.planner.top_margin_m",
        "The palm stays this far below the model's top, m.",
    ),
    key(
        "touch.exploration.planner.approach_clearance_m",
        "The approach stops this far short of the first contact, m.",
    ),
    key(
        "touch.exploration.planner.closing_step_deg",
        "Closing-angle step of the finger simulation, degrees.",
    ),
    key(
        "touch.exploration.planner.contact_distance_m",
        "A pad touches if the surface comes this close to its centre, m.",
    ),
    key(
        "touch.exploration.descriptor.curvature_samples",
        "Curvature measurements kept (paper: about 500; ≥ 10).",
    ),
    key(
        "touch.exploration.descriptor.sample_seed",
        "Seed of the curvature subsample (reproducible descriptors).",
    ),
    key(
        "touch.exploration.descriptor.mmd_sigma",
        "Gaussian kernel σ of the two-sample test, 1/cm (paper: 0.25).",
    ),
    key(
        "touch.exploration.descriptor.zernike_order",
        "Highest 3-D Zernike order (paper: 10).",
    ),
    key(
        "touch.exploration.descriptor.min_vertex_z",
        "Curvatures only from vertices at least this high, m (the unseen base is left out).",
    ),
    key(
        "touch.exploration.icp.max_iterations",
        "Correspondence/fit iterations at most.",
    ),
    key(
        "touch.exploration.icp.max_correspondence_distance",
        "Pairs farther apart than this are ignored, m.",
    ),
    key(
        "touch.exploration.icp.tolerance",
        "Stop when an update moves no point by more than this, m.",
    ),
    key(
        "touch.exploration.icp.trim_fraction",
        "Fraction in [0, 1) of worst pairs dropped each iteration (trimmed ICP).",
    ),
    unset(
        "gate.model",
        "Trained gate model (`glance experiment gate` writes gate-model.json); required here or with --model.",
        "\"gate-model.json\"",
    ),
    unset(
        "gate.threshold",
        "Acceptance threshold on p(task succeeds), 0..=1; unset: each task's trained threshold.",
        "0.5",
    ),
    key(
        "gate.idle_poll_us",
        "Server sleep when no query waits, µs (1..=100000): the worst added latency.",
    ),
];

/// The parent table and the leaf name of a dotted path.
fn split(path: &str) -> (&str, &str) {
    path.rsplit_once('.').unwrap_or(("", path))
}

fn lookup<'a>(value: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    path.split('.').try_fold(value, |v, k| v.get(k))
}

/// `text` as `# ` comment lines of at most about 95 characters.
fn comment(text: &str) -> String {
    let mut out = String::new();
    let mut line = String::from("#");
    for word in text.split(' ') {
        if line.len() > 1 && line.len() + 1 + word.len() > 95 {
            out.push_str(&line);
            out.push('\n');
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(word);
    }
    out.push_str(&line);
    out.push('\n');
    out
}

/// The whole configuration file with every key, its default and a one-line comment.
pub fn defaults_toml() -> String {
    let defaults = toml::Value::try_from(GlanceConfig::default()).expect("the config serialises");
    let mut out = String::from(HEADER);
    for s in SECTIONS {
        let keys: Vec<&KeyDoc> = KEYS.iter().filter(|k| split(k.path).0 == s.path).collect();
        // A table of tables only (`[touch.exploration]`) needs no header of its own.
        if keys.is_empty() {
            continue;
        }
        out.push('\n');
        out.push_str(&comment(s.doc));
        out.push_str(&format!("[{}]\n", s.path));
        for k in keys {
            let leaf = split(k.path).1;
            out.push_str(&format!("# {}\n", k.doc));
            match (lookup(&defaults, k.path), k.unset) {
                (Some(v), _) => out.push_str(&format!("{leaf} = {v}\n")),
                (None, Some(example)) => out.push_str(&format!("# {leaf} = {example}\n")),
                (None, None) => panic!("{}: no default and no example", k.path),
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leaves(v: &toml::Value, prefix: &str, tables: &mut Vec<String>, out: &mut Vec<String>) {
        if let toml::Value::Table(t) = v {
            for (k, v) in t {
                let path = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                if v.is_table() {
                    tables.push(path.clone());
                    leaves(v, &path, tables, out);
                } else {
                    out.push(path);
                }
            }
        }
    }

    #[test]
    fn every_key_is_documented_and_every_documented_key_exists() {
        let defaults = toml::Value::try_from(GlanceConfig::default()).unwrap();
        let (mut tables, mut keys) = (Vec::new(), Vec::new());
        leaves(&defaults, "", &mut tables, &mut keys);
        for k in &keys {
            assert!(
                KEYS.iter().any(|d| d.path == k && d.unset.is_none()),
                "{k} has no documentation in KEYS"
            );
        }
        for t in &tables {
            assert!(
                SECTIONS.iter().any(|s| s.path == t),
                "[{t}] has no documentation in SECTIONS"
            );
        }
        for d in KEYS {
            let present = keys.iter().any(|k| k == d.path);
            assert!(
                present != d.unset.is_some(),
                "{}: documented as {} but it is {} by default",
                d.path,
                if d.unset.is_some() { "unset" } else { "set" },
                if present { "set" } else { "unset" }
            );
            assert!(
                SECTIONS.iter().any(|s| s.path == split(d.path).0),
                "{}: its table is not documented",
                d.path
            );
        }
    }

    #[test]
    fn the_defaults_parse_back_to_the_defaults_and_each_example_has_the_right_type() {
        let text = defaults_toml();
        let back: GlanceConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, GlanceConfig::default());
        for d in KEYS.iter().filter(|d| d.unset.is_some()) {
            let (table, leaf) = split(d.path);
            let one = format!("[{table}]\n{leaf} = {}\n", d.unset.unwrap());
            let set: GlanceConfig =
                toml::from_str(&one).unwrap_or_else(|e| panic!("{}: {e}", d.path));
            assert_ne!(
                set,
                GlanceConfig::default(),
                "{} example has no effect",
                d.path
            );
        }
        // A comment line directly above every key that is set.
        let lines: Vec<&str> = text.lines().collect();
        for (i, l) in lines.iter().enumerate() {
            if !(l.is_empty() || l.starts_with('#') || l.starts_with('[')) {
                assert!(lines[i - 1].starts_with("# "), "no comment above {l:?}");
            }
        }
    }
}
