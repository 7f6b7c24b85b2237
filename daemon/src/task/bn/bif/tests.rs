use super::*;
use crate::task::bn::testgen::{random_dag, random_network, random_variables};
use rand::SeedableRng;
use rand::rngs::SmallRng;

const ASIA: &str = include_str!("asia.bif");
const ALARM: &str = include_str!("alarm.bif");

fn arcs(net: &Network) -> usize {
    net.parent_sets().iter().map(Vec::len).sum()
}

#[test]
fn alarm_and_asia_have_their_published_sizes() {
    let alarm = parse_bif(ALARM, "alarm.bif").expect("valid file");
    assert_eq!((alarm.len(), arcs(&alarm)), (37, 46));
    let asia = parse_bif(ASIA, "asia.bif").expect("valid file");
    assert_eq!((asia.len(), arcs(&asia)), (8, 8));
}

#[test]
fn rows_are_keyed_by_state_names_not_position() {
    let asia = parse_bif(ASIA, "asia.bif").expect("valid file");
    let either = asia.index_of("either").expect("declared");
    let names: Vec<&str> = asia
        .parents(either)
        .iter()
        .map(|&p| asia.variables()[p].name.as_str())
        .collect();
    assert_eq!(names, ["lung", "tub"]);
    // Row = lung * 2 + tub (last parent fastest); only (no, no) gives either = no.
    assert_eq!(asia.cpt(either), &[1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
    let dysp = asia.index_of("dysp").expect("declared");
    // (bronc = no, either = yes) is row 2: 0.7, 0.3.
    assert_eq!(&asia.cpt(dysp)[4..6], &[0.7, 0.3]);
    let alarm = parse_bif(ALARM, "alarm.bif").expect("valid file");
    let hrbp = alarm.index_of("HRBP").expect("declared");
    // ERRLOWOUTPUT = FALSE (1), HR = LOW (0): row 3, listed second in the file.
    assert_eq!(&alarm.cpt(hrbp)[9..12], &[0.40, 0.59, 0.01]);
}

#[test]
fn write_then_parse_is_the_identity() {
    for text in [ASIA, ALARM] {
        let net = parse_bif(text, "in.bif").expect("valid file");
        assert_eq!(
            parse_bif(&write_bif(&net), "out.bif").expect("own output parses"),
            net
        );
    }
    let mut rng = SmallRng::seed_from_u64(11);
    for _ in 0..20 {
        let mut vars = random_variables(6, &mut rng);
        vars[0].name = "needs \"quotes\" {x}".into();
        vars[1].states[0] = "a, b".into();
        let net = random_network(vars, random_dag(6, 0.5, 3, &mut rng), &mut rng);
        assert_eq!(
            parse_bif(&write_bif(&net), "out.bif").expect("own output parses"),
            net
        );
    }
}

#[test]
fn comments_properties_and_default_rows_are_understood() {
    let text = "// header\nnetwork \"x\" { property version 1.0 ; }\n\
        variable a { type discrete [ 2 ] { t, f }; property position = (1, 2); }\n\
        variable b { type discrete [ 3 ] { l, m, h }; }\n/* block\ncomment */\n\
        probability ( a ) { table 0.25, 0.75; }\n\
        probability ( b | a ) { (f) 0.2, 0.3, 0.5; default 1.0, 0.0, 0.0; }\n";
    let net = parse_bif(text, "t.bif").expect("valid file");
    assert_eq!(net.cpt(1), &[1.0, 0.0, 0.0, 0.2, 0.3, 0.5]);
}

/// The error message for `text`, asserting it is a parse error at `line`.
fn error_at(text: &str, line: usize) -> String {
    match parse_bif(text, "bad.bif") {
        Err(BnError::Parse { location, message }) => {
            assert_eq!(location, format!("bad.bif line {line}"), "{message}");
            message
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn errors_name_the_line_and_the_problem() {
    let head = "network n {\n}\nvariable a {\n  type discrete [ 2 ] { t, f };\n}\n\
        variable b {\n  type discrete [ 2 ] { t, f };\n}\nprobability ( a ) {\n  table 0.5, 0.5;\n}\n";
    // Lines 1–11 are the header above; the b block starts on line 12.
    let m = error_at(
        &format!("{head}probability ( b | a ) {{\n  (t) 0.5, 0.5;\n  (x) 0.5, 0.5;\n}}\n"),
        14,
    );
    assert!(m.contains("no state 'x'"), "{m}");
    let m = error_at(
        &format!("{head}probability ( b | a ) {{\n  (t) 0.5, 0.5;\n}}\n"),
        12,
    );
    assert!(m.contains("no row for parent states (f)"), "{m}");
    let m = error_at(
        &format!("{head}probability ( b | a ) {{\n  (t) 0.5, 0.5;\n  (f) 0.5, 0.6;\n}}\n"),
        14,
    );
    assert!(m.contains("not a distribution"), "{m}");
    let m = error_at(
        &format!("{head}probability ( b | a ) {{\n  (t) 0.5, 0.5;\n  (t) 0.5, 0.5;\n}}\n"),
        14,
    );
    assert!(m.contains("given twice (first on line 13)"), "{m}");
    let m = error_at(&format!("{head}probability ( b | c ) {{\n}}\n"), 12);
    assert!(m.contains("'c' is not a declared variable"), "{m}");
    let m = error_at(
        &format!("{head}probability ( b | a ) {{\n  (t) 0.5;\n}}\n"),
        13,
    );
    assert!(m.contains("has 2 states but the row has 1"), "{m}");
    let m = error_at(
        &format!("{head}probability ( b | a ) {{\n  (t) 0.5, zero;\n}}\n"),
        13,
    );
    assert!(m.contains("'zero' is not a number"), "{m}");
    let m = error_at(
        &format!("{head}probability ( b | a ) {{\n  (t) 0.5, 0.5;\n"),
        13,
    );
    assert!(m.contains("unexpected end of file"), "{m}");
    let m = error_at("variable a {\n  type discrete [ 3 ] { t, f };\n}\n", 2);
    assert!(m.contains("declares 3 states but lists 2"), "{m}");
    let m = error_at("variable a {\n  type discrete [ 2 ] { t, f };\n}\n", 1);
    assert!(m.contains("no probability block"), "{m}");
    let m = error_at(
        &format!("{head}probability ( a ) {{\n  table 1.0, 0.0;\n}}\n"),
        12,
    );
    assert!(m.contains("second probability block"), "{m}");
    // A cycle is reported for the file as a whole.
    let cyc = "variable a { type discrete [ 1 ] { t }; }\nvariable b { type discrete [ 1 ] { t }; }\n\
        probability ( a | b ) { (t) 1; }\nprobability ( b | a ) { (t) 1; }\n";
    assert!(
        matches!(parse_bif(cyc, "c.bif"), Err(BnError::Parse { location, message })
        if location == "c.bif" && message.contains("cycle"))
    );
}
