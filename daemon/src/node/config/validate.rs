//! The value rules of every section. Each rule runs and reports on its own, so a file with
//! several bad values gets every complaint at once.

use std::path::Path;

use glance_ipc::{MAX_IMAGE_HEIGHT, MAX_IMAGE_WIDTH, ServicePrefix};

use super::{GlanceConfig, Section};

/// A value out of range: its dotted key and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Issue {
    /// Dotted key path, e.g. `slip.rate_hz`.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

/// Collects issues.
#[derive(Default)]
struct Rules(Vec<Issue>);

impl Rules {
    fn bad(&mut self, key: &str, message: impl Into<String>) {
        self.0.push(Issue {
            key: key.into(),
            message: message.into(),
        });
    }

    /// `v` must be finite and inside `lo..=hi`.
    fn range(&mut self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) {
        if !(v.is_finite() && (lo..=hi).contains(&v)) {
            self.bad(key, format!("must be in {lo}..={hi}{unit}, found {v}"));
        }
    }

    /// `v` must be finite and > 0.
    fn positive(&mut self, key: &str, v: f64) {
        if !(v.is_finite() && v > 0.0) {
            self.bad(key, format!("must be > 0, found {v}"));
        }
    }

    /// `v` must be finite and ≥ 0.
    fn non_negative(&mut self, key: &str, v: f64) {
        if !(v.is_finite() && v >= 0.0) {
            self.bad(key, format!("must be ≥ 0, found {v}"));
        }
    }

    fn finite(&mut self, key: &str, v: &[f64]) {
        if v.iter().any(|x| !x.is_finite()) {
            self.bad(key, format!("must be finite, found {v:?}"));
        }
    }

    /// A look-at pair: both finite and distinct.
    fn look_at(&mut self, eye_key: &str, eye: [f64; 3], target_key: &str, target: [f64; 3]) {
        self.finite(eye_key, &eye);
        self.finite(target_key, &target);
        if eye == target {
            self.bad(
                eye_key,
                format!("equals `{target_key}` ({eye:?}): the camera would look at itself"),
            );
        }
    }

    fn file(&mut self, key: &str, p: &Path) {
        if !p.is_file() {
            let what = if p.exists() {
                "is not a file"
            } else {
                "does not exist"
            };
            self.bad(key, format!("{} {what}", p.display()));
        }
    }

    fn dir(&mut self, key: &str, p: &Path) {
        if !p.is_dir() {
            let what = if p.exists() {
                "is not a folder"
            } else {
                "does not exist"
            };
            self.bad(key, format!("{} {what}", p.display()));
        }
    }
}

/// CPUs this machine has (configured, online or not).
fn cpu_count() -> usize {
    // SAFETY: sysconf has no preconditions.
    let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_CONF) };
    if n > 0 { n as usize } else { 1 }
}

impl GlanceConfig {
    /// Every value out of range in `sections` (paths must exist, so resolve them first).
    pub fn issues(&self, sections: &[Section]) -> Vec<Issue> {
        let mut r = Rules::default();
        for s in sections {
            match s {
                Section::Ipc => self.ipc_rules(&mut r),
                Section::Slip => self.slip_rules(&mut r),
                Section::Rt => self.rt_rules(&mut r),
                Section::Pose => self.pose_rules(&mut r),
                Section::Camera => self.camera_rules(&mut r),
                Section::Sim => self.sim_rules(&mut r),
                Section::Touch => self.touch_rules(&mut r),
                Section::Gate => self.gate_rules(&mut r),
            }
        }
        r.0
    }

    fn ipc_rules(&self, r: &mut Rules) {
        if let Err(e) = ServicePrefix::new(&self.ipc.prefix) {
            r.bad("ipc.prefix", e.to_string());
        }
    }

    fn slip_rules(&self, r: &mut Rules) {
        let s = &self.slip;
        r.range("slip.rate_hz", s.rate_hz, 1.0, 10_000.0, " Hz");
        if !(s.stale_periods.is_finite() && s.stale_periods >= 1.0) {
            r.bad(
                "slip.stale_periods",
                format!("must be ≥ 1, found {}", s.stale_periods),
            );
        }
        r.positive("slip.grasp_timeout_ms", s.grasp_timeout_ms);
        if let Some(m) = &s.model {
            r.file("slip.model", m);
        }
        for (key, v) in [
            ("slip.sensor.force_limit", s.sensor.force_limit),
            ("slip.sensor.torque_limit", s.sensor.torque_limit),
        ] {
            if v.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                r.bad(key, format!("every limit must be positive, found {v:?}"));
            }
        }
        let m = s.sensor.hand_from_sensor;
        let orthonormal = (0..3).all(|i| {
            (0..3).all(|j| {
                let dot: f64 = (0..3).map(|k| m[i][k] * m[j][k]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                dot.is_finite() && (dot - want).abs() <= 1e-6
            })
        });
        if !orthonormal {
            r.bad(
                "slip.sensor.hand_from_sensor",
                "must be a rotation matrix (orthonormal rows)",
            );
        }
        r.finite("slip.sensor.sensor_in_hand", &s.sensor.sensor_in_hand);
    }

    fn rt_rules(&self, r: &mut Rules) {
        if let Some(p) = self.rt.priority
            && !(0..=99).contains(&p)
        {
            r.bad(
                "rt.priority",
                format!("SCHED_FIFO priority must be 1..=99 (0: none), found {p}"),
            );
        }
        if let Some(c) = self.rt.cpu {
            let n = cpu_count();
            if c >= n {
                r.bad(
                    "rt.cpu",
                    format!(
                        "CPU {c} does not exist: this machine has CPUs 0..={}",
                        n - 1
                    ),
                );
            }
        }
    }

    fn pose_rules(&self, r: &mut Rules) {
        let p = &self.pose;
        r.look_at(
            "pose.camera_eye",
            p.camera_eye,
            "pose.camera_target",
            p.camera_target,
        );
        r.non_negative("pose.simplify_mm", p.simplify_mm);
        if !(1..=500).contains(&p.max_iterations) {
            r.bad(
                "pose.max_iterations",
                format!("must be 1..=500, found {}", p.max_iterations),
            );
        }
        r.non_negative("pose.fusion_time_s", p.fusion_time_s);
        if !(0.0..=1.0).contains(&p.refine_edge_weight) {
            r.bad(
                "pose.refine_edge_weight",
                format!("must be in 0..=1, found {}", p.refine_edge_weight),
            );
        }
        if p.reinit_after == 0 {
            r.bad("pose.reinit_after", "must be ≥ 1, found 0");
        }
        if let Some(u) = &p.urdf {
            r.file("pose.urdf", u);
        }
        for d in &p.package_path {
            r.dir("pose.package_path", d);
        }
    }

    fn camera_rules(&self, r: &mut Rules) {
        let c = &self.camera;
        r.positive("camera.fx", c.fx);
        r.positive("camera.fy", c.fy);
        if !(1..=MAX_IMAGE_WIDTH as u32).contains(&c.width) {
            r.bad(
                "camera.width",
                format!("must be 1..={MAX_IMAGE_WIDTH} px, found {}", c.width),
            );
        }
        if !(1..=MAX_IMAGE_HEIGHT as u32).contains(&c.height) {
            r.bad(
                "camera.height",
                format!("must be 1..={MAX_IMAGE_HEIGHT} px, found {}", c.height),
            );
        }
        // The principal point lies in the image (pixel centres at integers, as OpenCV).
        if !(c.cx.is_finite() && c.cx >= -0.5 && c.cx <= c.width as f64 - 0.5) {
            r.bad(
                "camera.cx",
                format!(
                    "must lie in the image, -0.5..={}, found {}",
                    c.width as f64 - 0.5,
                    c.cx
                ),
            );
        }
        if !(c.cy.is_finite() && c.cy >= -0.5 && c.cy <= c.height as f64 - 0.5) {
            r.bad(
                "camera.cy",
                format!(
                    "must lie in the image, -0.5..={}, found {}",
                    c.height as f64 - 0.5,
                    c.cy
                ),
            );
        }
        r.look_at("camera.eye", c.eye, "camera.target", c.target);
    }

    fn sim_rules(&self, r: &mut Rules) {
        let s = &self.sim;
        r.range("sim.wrench_rate_hz", s.wrench_rate_hz, 1.0, 10_000.0, " Hz");
        if !(s.grasp_rate_hz.is_finite()
            && s.grasp_rate_hz > 0.0
            && s.grasp_rate_hz <= s.wrench_rate_hz)
        {
            r.bad(
                "sim.grasp_rate_hz",
                format!(
                    "must be > 0 and at most sim.wrench_rate_hz ({}), found {}",
                    s.wrench_rate_hz, s.grasp_rate_hz
                ),
            );
        }
        r.non_negative("sim.encoder_noise", s.encoder_noise);
        r.finite("sim.encoder_bias", &[s.encoder_bias]);
        r.finite("sim.hold.wrench", &s.hold.wrench);
        r.finite("sim.hold.grasp_x", &[s.hold.grasp_x]);
        r.non_negative("sim.hold.grip_force", s.hold.grip_force);
        if s.training.count == 0 {
            r.bad("sim.training.count", "must be at least 1".to_string());
        }
        r.positive("sim.training.grip_force", s.training.grip_force);
    }

    fn touch_rules(&self, r: &mut Rules) {
        let t = &self.touch;
        let e = &t.exploration;
        if let Err(err) = e.surface.check() {
            let key = match &err {
                crate::touch::TouchError::BadParameter { name, .. } => {
                    format!("touch.exploration.surface.{name}")
                }
                _ => "touch.exploration.surface".into(),
            };
            r.bad(&key, err.to_string());
        }
        let p = &e.planner;
        if p.n_angles == 0 {
            r.bad("touch.exploration.planner.n_angles", "must be ≥ 1, found 0");
        }
        if p.n_heights == 0 {
            r.bad(
                "touch.exploration.planner.n_heights",
                "must be ≥ 1, found 0",
            );
        }
        r.positive("touch.exploration.planner.angle_step_deg", p.angle_step_deg);
        r.positive("touch.exploration.planner.height_step_m", p.height_step_m);
        r.positive(
            "touch.exploration.planner.closing_step_deg",
            p.closing_step_deg,
        );
        r.positive(
            "touch.exploration.planner.contact_distance_m",
            p.contact_distance_m,
        );
        let d = &e.descriptor;
        if d.curvature_samples < 10 {
            r.bad(
                "touch.exploration.descriptor.curvature_samples",
                format!("must be ≥ 10, found {}", d.curvature_samples),
            );
        }
        r.positive("touch.exploration.descriptor.mmd_sigma", d.mmd_sigma);
        let i = &e.icp;
        if i.max_iterations == 0 {
            r.bad(
                "touch.exploration.icp.max_iterations",
                "must be ≥ 1, found 0",
            );
        }
        r.positive(
            "touch.exploration.icp.max_correspondence_distance",
            i.max_correspondence_distance,
        );
        if !(i.trim_fraction.is_finite() && (0.0..1.0).contains(&i.trim_fraction)) {
            r.bad(
                "touch.exploration.icp.trim_fraction",
                format!("must be in [0, 1), found {}", i.trim_fraction),
            );
        }
        if let Some(p) = &t.references {
            r.file("touch.references", p);
        }
    }

    fn gate_rules(&self, r: &mut Rules) {
        let g = &self.gate;
        if let Some(t) = g.threshold
            && !(0.0..=1.0).contains(&t)
        {
            r.bad("gate.threshold", format!("{t} is not in 0…1"));
        }
        if g.idle_poll_us == 0 || g.idle_poll_us > 100_000 {
            r.bad(
                "gate.idle_poll_us",
                format!("{} is not in 1…100000", g.idle_poll_us),
            );
        }
        if let Some(m) = &g.model {
            r.file("gate.model", m);
        }
    }
}
