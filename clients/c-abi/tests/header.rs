//! The committed `include/glance.h` is the header cbindgen generates from the current sources.

#[test]
fn committed_header_matches_the_generated_one() {
    let fresh = include_str!(concat!(env!("OUT_DIR"), "/glance.h"));
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/include/glance.h");
    let committed = std::fs::read_to_string(path).unwrap_or_else(|e| {
        panic!("{path}: {e} (generate it with GLANCE_C_WRITE_HEADER=1 cargo build)")
    });
    if committed != fresh {
        let line = committed
            .lines()
            .zip(fresh.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| committed.lines().count().min(fresh.lines().count()));
        panic!(
            "{path} is out of date (first difference at line {}): regenerate it with \
             `GLANCE_C_WRITE_HEADER=1 cargo build -p glance-c` and commit it",
            line + 1
        );
    }
}
