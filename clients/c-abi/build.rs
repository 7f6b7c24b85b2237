//! Generates the C header with cbindgen: always into `$OUT_DIR/glance.h` (the header test
//! compares it with the committed `include/glance.h`), and into `include/glance.h` itself
//! when `GLANCE_C_WRITE_HEADER=1`.

use std::path::PathBuf;

fn main() {
    let crate_dir = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let out_dir = PathBuf::from(std::env::var_os("OUT_DIR").expect("set by cargo"));
    println!("cargo::rerun-if-changed=cbindgen.toml");
    println!("cargo::rerun-if-changed=src");
    println!("cargo::rerun-if-env-changed=GLANCE_C_WRITE_HEADER");

    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml"))
        .expect("cbindgen.toml is valid");
    // Only this crate's own sources, from `src/lib.rs` along its `mod` declarations: no
    // `cargo metadata` run and no dependency parsing.
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(crate_dir.join("src").join("lib.rs"))
        .generate()
        .expect("cbindgen parses the crate");
    bindings.write_to_file(out_dir.join("glance.h"));
    if std::env::var_os("GLANCE_C_WRITE_HEADER").is_some_and(|v| v == "1") {
        bindings.write_to_file(crate_dir.join("include").join("glance.h"));
    }
}
