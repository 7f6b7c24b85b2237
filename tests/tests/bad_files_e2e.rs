//! Malformed files, as a user would feed them: every glance program that reads a URDF, mesh,
//! MCAP recording, CSV table, model or configuration file fails on a broken one with an
//! error that names the file and the place, exits non-zero, and never panics.

mod common;

use std::path::Path;
use std::process::Command;

/// One malformed input: files to write, the command, what its error must mention.
struct Case {
    what: &'static str,
    files: Vec<(&'static str, &'static [u8])>,
    program: &'static str,
    args: &'static [&'static str],
    expect: &'static [&'static str],
}

const URDF_HEAD: &str = r#"<?xml version="1.0"?>
<robot name="r">
  <link name="base"><visual><geometry><mesh filename="MESH"/></geometry></visual></link>
</robot>
"#;

fn urdf_with_mesh(mesh: &str) -> Vec<u8> {
    URDF_HEAD.replace("MESH", mesh).into_bytes()
}

/// A binary STL that claims 1000 triangles and holds one.
fn truncated_stl() -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&1000u32.to_le_bytes());
    b.extend_from_slice(&[0u8; 50]);
    b
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            what: "configuration: a TOML syntax error",
            files: vec![(
                "glance.toml",
                b"[slip]\nrate_hz = 650\nstale_periods = = 2\n",
            )],
            program: "glance",
            args: &["config", "check", "glance.toml"],
            expect: &["glance.toml:3"],
        },
        Case {
            what: "configuration: a value out of range, read by glanced",
            files: vec![("glance.toml", b"[slip]\nrate_hz = -5.0\n")],
            program: "glanced",
            args: &["--config", "glance.toml", "--no-rt", "--duration", "1"],
            expect: &["glance.toml:2", "slip.rate_hz"],
        },
        Case {
            what: "slip model: not TOML",
            files: vec![("model.toml", b"\x00\x01 this is not a model")],
            program: "glanced",
            args: &["--model", "model.toml", "--no-rt", "--duration", "1"],
            expect: &["model.toml"],
        },
        Case {
            what: "URDF: broken XML",
            files: vec![("r.urdf", b"<robot name=\"r\"><link name=\"a\">")],
            program: "glance",
            args: &["render", "--urdf", "r.urdf", "--out", "x.png"],
            expect: &["r.urdf"],
        },
        Case {
            what: "URDF: a mesh that does not exist",
            files: vec![("r.urdf", b"")],
            program: "glance",
            args: &["render", "--urdf", "missing.urdf", "--out", "x.png"],
            expect: &["missing.urdf"],
        },
        Case {
            what: "URDF: a mesh file that is missing",
            files: vec![("r.urdf", URDF_HEAD.as_bytes())],
            program: "glance",
            args: &["render", "--urdf", "r.urdf", "--out", "x.png"],
            expect: &["base", "MESH"],
        },
        Case {
            what: "mesh: a truncated binary STL",
            files: vec![],
            program: "glance",
            args: &["render", "--urdf", "stl.urdf", "--out", "x.png"],
            expect: &["part.stl", "base", "1000 triangles"],
        },
        Case {
            what: "mesh: an OBJ face with an index beyond its vertices",
            files: vec![],
            program: "glance",
            args: &["render", "--urdf", "obj.urdf", "--out", "x.png"],
            expect: &["part.obj", "base", "line 4"],
        },
        Case {
            what: "mesh: an unsupported format",
            files: vec![],
            program: "glance",
            args: &["render", "--urdf", "dae.urdf", "--out", "x.png"],
            expect: &["part.dae", "base"],
        },
        Case {
            what: "MCAP: not a recording, replayed",
            files: vec![("rec.mcap", b"this is not an MCAP file at all, just text")],
            program: "glance",
            args: &["replay", "rec.mcap", "--max"],
            expect: &["rec.mcap"],
        },
        Case {
            what: "MCAP: not a recording, offline",
            files: vec![("rec.mcap", b"\x89MCAP0\r\n garbage after the magic")],
            program: "glanced",
            args: &["--offline", "rec.mcap", "--out", "out.mcap"],
            expect: &["rec.mcap"],
        },
        Case {
            what: "CSV: a ragged row",
            files: vec![("t.csv", b"a,b,c\n1,2,3\n4,5\n6,7,8\n")],
            program: "glance",
            args: &["bn", "learn", "--csv", "t.csv", "--out", "m.json"],
            expect: &["t.csv", "3"],
        },
        Case {
            what: "CSV: a slip-fit table with a non-number",
            files: vec![("s.csv", b"f_n,f_slip\n1.0,2.0\nabc,3.0\n")],
            program: "glance",
            args: &["slip", "fit", "--csv", "s.csv"],
            expect: &["s.csv"],
        },
        Case {
            what: "gate model: truncated JSON",
            files: vec![("gate.json", b"{\"tasks\": [ {\"name\": ")],
            program: "glance-gated",
            args: &["--model", "gate.json", "--duration", "1"],
            expect: &["gate.json"],
        },
        Case {
            what: "touch references: not JSON",
            files: vec![("refs.json", b"[1, 2, oops]")],
            program: "glance-touchd",
            args: &["--references", "refs.json", "--duration", "1"],
            expect: &["refs.json"],
        },
        Case {
            what: "BN model: not a model",
            files: vec![("m.json", b"{}")],
            program: "glance",
            args: &["bn", "query", "--model", "m.json", "--target", "a"],
            expect: &["m.json"],
        },
    ]
}

fn write(dir: &Path, name: &str, bytes: &[u8]) {
    std::fs::write(dir.join(name), bytes).unwrap();
}

#[test]
fn every_malformed_file_fails_with_its_name_and_place_and_no_panic() {
    let mut failures = Vec::new();
    for case in cases() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for (name, bytes) in &case.files {
            write(d, name, bytes);
        }
        // Meshes for the mesh cases, each behind a one-link URDF.
        write(d, "stl.urdf", &urdf_with_mesh("part.stl"));
        write(d, "part.stl", &truncated_stl());
        write(d, "obj.urdf", &urdf_with_mesh("part.obj"));
        write(d, "part.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
        write(d, "dae.urdf", &urdf_with_mesh("part.dae"));
        write(d, "part.dae", b"<COLLADA/>");
        let out = Command::new(common::bin(case.program))
            .args(case.args)
            .current_dir(d)
            .env("RUST_BACKTRACE", "0")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let all = format!("{stderr}{}", String::from_utf8_lossy(&out.stdout));
        if out.status.success() {
            failures.push(format!(
                "{}: {} {:?} succeeded",
                case.what, case.program, case.args
            ));
        }
        if all.contains("panicked") {
            failures.push(format!("{}: {} panicked:\n{all}", case.what, case.program));
        }
        for e in case.expect {
            if !all.contains(e) {
                failures.push(format!(
                    "{}: the error does not mention {e:?}:\n{all}",
                    case.what
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
