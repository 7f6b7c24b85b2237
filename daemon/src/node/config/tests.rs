use std::path::Path;

use super::*;

fn diagnostics(text: &str) -> Vec<(usize, String)> {
    check(text, Path::new("/nonexistent-base"), Process::All)
        .diagnostics
        .into_iter()
        .map(|d| (d.line, d.key))
        .collect()
}

#[test]
fn defaults_round_trip() {
    let text = GlanceConfig::default_toml();
    let cfg = GlanceConfig::parse(&text, Path::new("d.toml")).unwrap();
    assert_eq!(cfg, GlanceConfig::default());
    assert_eq!(cfg.slip.rate_hz, 650.0);
    let checked = check(&text, Path::new("."), Process::All);
    assert!(checked.diagnostics.is_empty(), "{:?}", checked.diagnostics);
}

#[test]
fn errors_name_the_file_and_the_line_and_the_key() {
    let p = Path::new("glance.toml");
    let e = GlanceConfig::parse("[slip]\nrate_hz = \"fast\"\n", p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("glance.toml") && e.contains("line 2") && e.contains("slip.rate_hz"),
        "{e}"
    );
    let e = GlanceConfig::parse("[slip]\nrat_hz = 650.0\n", p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("rat_hz") && e.contains("line 2"), "{e}");
    let e = GlanceConfig::parse("[slip]\nrate_hz = 0.0\n", p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("glance.toml:2:11: slip.rate_hz: must be in"),
        "{e}"
    );
    let e = GlanceConfig::parse("[ipc]\nprefix = \"a b\"\n", p)
        .unwrap_err()
        .to_string();
    assert!(e.contains(": ipc.prefix: "), "{e}");
    let e = GlanceConfig::parse("[rt]\npriority = 120\nlock_memory = true\n", p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("glance.toml:2:12: rt.priority: "), "{e}");
    let e = GlanceConfig::parse(
        "[slip.sensor]\nhand_from_sensor = [[2.0,0,0],[0,1,0],[0,0,1]]\n",
        p,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains(":2:20: slip.sensor.hand_from_sensor: "), "{e}");
    let e = GlanceConfig::parse(
        "[pose]\ncamera_eye = [0, 0, 0]\ncamera_target = [0, 0, 0]\n",
        p,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains(":2:14: pose.camera_eye: "), "{e}");
}

/// The file of `glance config check`'s documentation: one error of each kind.
// Shared with the CLI test of `glance config check` (clients/tests/config_cli.rs).
const MANY_ERRORS: &str = include_str!("../../../tests/fixtures/many-errors.toml");

#[test]
fn every_error_of_a_file_is_reported_with_its_line() {
    let got = diagnostics(MANY_ERRORS);
    let want: Vec<(usize, String)> = [
        (2, "ipc.prefix"),
        (5, "slip.rate_hz"),
        (6, "slip.stale_periods"),
        (7, "slip.modle"),
        (10, "slip.sensor.force_limit"),
        (13, "rt.priority"),
        (16, "pose.camera_eye"),
        (18, "pose.urdf"),
        (21, "camera.width"),
        (24, "gate.threshold"),
        (25, "gate.idle_poll_us"),
        (27, "gatee"),
    ]
    .into_iter()
    .map(|(l, k)| (l, k.to_string()))
    .collect();
    assert_eq!(got, want);
    // Messages and columns.
    let all = check(MANY_ERRORS, Path::new("/nonexistent-base"), Process::All).diagnostics;
    let lines: Vec<String> = all.iter().map(|d| d.display(Path::new("f.toml"))).collect();
    let text = lines.join("\n");
    assert!(
        text.contains(
            "f.toml:6:17: slip.stale_periods: invalid type: string \"two\", expected f64"
        ),
        "{text}"
    );
    assert!(
        text.contains("f.toml:7:1: slip.modle: unknown field `modle`"),
        "{text}"
    );
    assert!(
        text.contains("f.toml:18:8: pose.urdf: /nonexistent-base/missing.urdf does not exist"),
        "{text}"
    );
    assert!(
        text.contains("f.toml:27:2: gatee: unknown section `[gatee]`"),
        "{text}"
    );
}

#[test]
fn a_process_validates_only_its_sections_but_the_structure_of_all() {
    let text = "[gate]\nthreshold = 1.5\n[slip]\nrate_hz = 650.0\n";
    let base = Path::new(".");
    assert!(check(text, base, Process::Glanced).diagnostics.is_empty());
    assert_eq!(check(text, base, Process::Gated).diagnostics.len(), 1);
    // An unknown key in another process's section is an error everywhere.
    let text = "[gate]\nthresold = 0.5\n";
    for p in [
        Process::Glanced,
        Process::Sim,
        Process::Touchd,
        Process::Gated,
    ] {
        let d = check(text, base, p).diagnostics;
        assert_eq!(d.len(), 1, "{p:?}: {d:?}");
        assert_eq!((d[0].line, d[0].key.as_str()), (2, "gate.thresold"));
    }
}

#[test]
fn syntax_errors_are_all_reported_and_the_rest_is_still_checked() {
    let got = diagnostics(
        "[slip]\nrate_hz = 1.0 x\nstale_periods = 0.5\n[ipc\nprefix = 3\n[pose]\nmax_iterations = 0\n",
    );
    let keys: Vec<(usize, &str)> = got.iter().map(|(l, k)| (*l, k.as_str())).collect();
    assert_eq!(
        keys,
        [
            (2, "slip.rate_hz"),
            (3, "slip.stale_periods"),
            (4, "-"),
            (7, "pose.max_iterations")
        ]
    );
}

#[test]
fn wrong_types_inside_arrays_and_tables_and_bad_variants_are_reported() {
    let got = diagnostics(
        "[slip.sensor]\nforce_limit = [1.0, \"x\", 3.0]\ntorque_limit = [1.0, 2.0]\n[touch]\nstrategy = \"best\"\nexploration = 3\n[sim]\nscenario = \"fly\"\nhold.grasp_x = \"far\"\n",
    );
    let keys: Vec<(usize, &str)> = got.iter().map(|(l, k)| (*l, k.as_str())).collect();
    assert_eq!(
        keys,
        [
            (2, "slip.sensor.force_limit"),
            (3, "slip.sensor.torque_limit"),
            (5, "touch.strategy"),
            (6, "touch.exploration"),
            (8, "sim.scenario"),
            (9, "sim.hold.grasp_x"),
        ]
    );
}

#[test]
fn relative_paths_are_relative_to_the_file_and_must_exist() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.toml");
    std::fs::write(dir.path().join("m.json"), "{}").unwrap();
    std::fs::write(
        &path,
        "[gate]\nmodel = \"m.json\"\n[touch]\nreferences = \"refs.json\"\n",
    )
    .unwrap();
    let c = GlanceConfig::load_for(&path, Process::Gated).unwrap();
    assert_eq!(c.gate.model, Some(dir.path().join("m.json")));
    let e = GlanceConfig::load_for(&path, Process::Touchd)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("g.toml:4:14: touch.references: ") && e.contains("refs.json does not exist"),
        "{e}"
    );
    let e = GlanceConfig::load_for(&dir.path().join("nope.toml"), Process::Gated)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope.toml"), "{e}");
}

#[test]
fn overrides_are_validated_by_key() {
    let mut c = GlanceConfig::default();
    c.ipc.prefix = "a b".into();
    c.gate.threshold = Some(2.0);
    let e = c
        .validate_for(Process::Gated, Path::new("command line"))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("command line: `ipc.prefix`: ")
            && e.contains("`gate.threshold`: 2 is not in 0…1"),
        "{e}"
    );
    assert!(c.validate_for(Process::Touchd, Path::new("x")).is_err());
    c.ipc.prefix = "ok".into();
    assert!(c.validate_for(Process::Touchd, Path::new("x")).is_ok());
}

#[test]
fn rt_keys_are_each_optional_and_priority_zero_asks_for_none() {
    let c = GlanceConfig::parse("[rt]\ncpu = 0\n", Path::new("r.toml")).unwrap();
    assert_eq!(c.rt.priority, Some(80));
    assert!(c.rt.lock_memory);
    let c = GlanceConfig::parse("[rt]\npriority = 0\n", Path::new("r.toml")).unwrap();
    assert_eq!(c.rt_request().priority, None);
    let d = diagnostics("[rt]\ncpu = 100000\n");
    assert_eq!(d, [(2, "rt.cpu".to_string())]);
}
