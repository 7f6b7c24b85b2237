//! BIF output.

use crate::task::bn::Network;

/// Quote a name for BIF output when it is not a plain word.
fn bif_name(name: &str) -> String {
    let plain = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_alphanumeric() || "_-.+".contains(c));
    if plain {
        name.to_string()
    } else {
        format!("\"{}\"", name.replace('\\', "\\\\").replace('"', "\\\""))
    }
}

/// Write `net` as BIF text. Rows are listed in the CPT order and keyed by state names;
/// probabilities use Rust's shortest round-trip formatting, so parsing the output gives
/// back an identical network.
pub fn write_bif(net: &Network) -> String {
    use std::fmt::Write;
    let mut out = String::from("network unknown {\n}\n");
    for v in net.variables() {
        let states: Vec<String> = v.states.iter().map(|s| bif_name(s)).collect();
        let _ = writeln!(
            out,
            "variable {} {{\n  type discrete [ {} ] {{ {} }};\n}}",
            bif_name(&v.name),
            v.cardinality(),
            states.join(", ")
        );
    }
    for v in 0..net.len() {
        let name = bif_name(&net.variables()[v].name);
        let ps = net.parents(v);
        let card = net.cardinality(v);
        let fmt_row = |row: &[f64]| {
            row.iter()
                .map(|p| format!("{p}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if ps.is_empty() {
            let _ = writeln!(
                out,
                "probability ( {name} ) {{\n  table {};\n}}",
                fmt_row(net.cpt(v))
            );
            continue;
        }
        let pnames: Vec<String> = ps
            .iter()
            .map(|&p| bif_name(&net.variables()[p].name))
            .collect();
        let _ = writeln!(out, "probability ( {name} | {} ) {{", pnames.join(", "));
        let mut states = vec![0usize; ps.len()];
        for row in net.cpt(v).chunks_exact(card) {
            let key: Vec<String> = ps
                .iter()
                .zip(&states)
                .map(|(&p, &s)| bif_name(&net.variables()[p].states[s]))
                .collect();
            let _ = writeln!(out, "  ({}) {};", key.join(", "), fmt_row(row));
            // Advance the mixed-radix counter, last parent fastest (the CPT layout).
            for k in (0..ps.len()).rev() {
                states[k] += 1;
                if states[k] < net.cardinality(ps[k]) {
                    break;
                }
                states[k] = 0;
            }
        }
        out.push_str("}\n");
    }
    out
}
