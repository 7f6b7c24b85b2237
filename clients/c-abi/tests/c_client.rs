//! The C example, compiled with the system C compiler against the built library and the
//! committed header, reads slip states from a live glance (glance-sim → glanced, real shared
//! memory).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use common::{LiveGlance, Proc, STATES, check_states, parse_layout, profile_dir, wire_layout};

const CRATE: &str = env!("CARGO_MANIFEST_DIR");

/// The C compiler: `$CC` or `cc`.
fn cc() -> String {
    std::env::var("CC").unwrap_or_else(|_| "cc".into())
}

/// The folder holding `libglance_c.{so,a}`: `target/<profile>` after `cargo build`, or
/// `target/<profile>/deps`, where `cargo test` leaves the library this test was built with.
fn lib_dir() -> PathBuf {
    let profile = profile_dir();
    let has_both = |d: &Path| {
        ["libglance_c.so", "libglance_c.a"]
            .iter()
            .all(|l| d.join(l).is_file())
    };
    [profile.join("deps"), profile.clone()]
        .into_iter()
        .find(|d| has_both(d))
        .unwrap_or_else(|| {
            panic!(
                "libglance_c.so and libglance_c.a not found in {0} or {0}/deps",
                profile.display()
            )
        })
}

/// Compiles `source` with strict warnings into `out`, linking `link` after it.
fn compile(source: &Path, out: &Path, link: &[String]) {
    let include = Path::new(CRATE).join("include");
    let output = Command::new(cc())
        .args([
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O1",
        ])
        .arg("-I")
        .arg(&include)
        .arg(source)
        .arg("-o")
        .arg(out)
        .args(link)
        .output()
        .unwrap_or_else(|e| panic!("running the C compiler `{}`: {e}", cc()));
    assert!(
        output.status.success(),
        "compiling {}: {}\n{}",
        source.display(),
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Links against `libglance_c.so`, found at run time through the rpath.
fn dynamic_link(lib: &Path) -> Vec<String> {
    vec![
        format!("-L{}", lib.display()),
        "-lglance_c".into(),
        format!("-Wl,-rpath,{}", lib.display()),
    ]
}

/// Links `libglance_c.a` in, with the system libraries the Rust standard library needs
/// (`rustc --print native-static-libs`).
fn static_link(lib: &Path) -> Vec<String> {
    let mut v = vec![lib.join("libglance_c.a").display().to_string()];
    v.extend(
        [
            "-lgcc_s",
            "-lutil",
            "-lrt",
            "-lpthread",
            "-lm",
            "-ldl",
            "-lc",
        ]
        .map(String::from),
    );
    v
}

#[test]
fn c_example_reads_consecutive_slip_states_from_a_live_glance() {
    let lib = lib_dir();
    let build = tempfile::tempdir().expect("temporary folder");
    let source = Path::new(CRATE).join("examples/c/slip_reader.c");
    let dynamic = build.path().join("slip_reader_dynamic");
    let statik = build.path().join("slip_reader_static");
    // Compile before starting glance, so that the readers meet a running stream.
    compile(&source, &dynamic, &dynamic_link(&lib));
    compile(&source, &statik, &static_link(&lib));

    let glance = LiveGlance::start("c");
    let n = STATES.to_string();
    // Two clients at once, one per way of linking.
    let readers = [
        Proc::spawn("slip_reader (dynamic)", &dynamic, &[&glance.prefix, &n]),
        Proc::spawn("slip_reader (static)", &statik, &[&glance.prefix, &n]),
    ];
    for (name, reader) in ["dynamic", "static"].into_iter().zip(readers) {
        let (status, stdout) = reader.wait(Duration::from_secs(60));
        let got = check_states(name, &stdout);
        assert_eq!(status.code(), Some(0), "slip_reader ({name}): {status}");
        assert_eq!(got, STATES, "slip_reader ({name}) printed {got} states");
        eprintln!("slip_reader ({name}): {got} consecutive slip states");
    }
    glance.expect_clean_exit();
}

#[test]
fn c_example_fails_cleanly_on_a_bad_prefix() {
    let lib = lib_dir();
    let build = tempfile::tempdir().expect("temporary folder");
    let exe = build.path().join("slip_reader");
    compile(
        &Path::new(CRATE).join("examples/c/slip_reader.c"),
        &exe,
        &dynamic_link(&lib),
    );
    let output = Command::new(&exe)
        .args(["no spaces allowed", "5"])
        .output()
        .expect("running slip_reader");
    assert_eq!(output.status.code(), Some(2), "{}", output.status);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("not a valid glance service prefix"),
        "stderr: {stderr}"
    );
}

/// The C compiler's view of the generated header matches the Rust wire type, field by field.
#[test]
fn c_compiler_sees_the_wire_layout_of_slip_state() {
    let build = tempfile::tempdir().expect("temporary folder");
    let source = build.path().join("layout.c");
    let mut c = String::from(
        "#include <stddef.h>\n#include <stdio.h>\n#include \"glance.h\"\n\
         #define F(name, expr, type) printf(\"%s %zu %zu\\n\", name, offsetof(GlanceSlipState, expr), sizeof(type))\n\
         int main(void) {\n  GlanceSlipState s;\n  (void)s;\n",
    );
    for (name, _, _) in wire_layout() {
        if name == "sizeof" {
            c.push_str(
                "  printf(\"sizeof %zu %zu\\n\", sizeof(GlanceSlipState), _Alignof(GlanceSlipState));\n",
            );
        } else {
            c.push_str(&format!("  F(\"{name}\", {name}, s.{name});\n"));
        }
    }
    c.push_str("  return 0;\n}\n");
    std::fs::write(&source, c).expect("write layout.c");
    let exe = build.path().join("layout");
    compile(&source, &exe, &[]);
    let output = Command::new(&exe).output().expect("running layout");
    assert!(output.status.success());
    let c_layout = parse_layout("C", &String::from_utf8_lossy(&output.stdout));
    assert_eq!(c_layout, wire_layout());
}
