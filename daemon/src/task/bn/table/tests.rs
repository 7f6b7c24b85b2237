use super::*;

fn message(r: Result<impl std::fmt::Debug, BnError>) -> String {
    match r {
        Err(e) => e.to_string(),
        Ok(v) => panic!("expected an error, got {v:?}"),
    }
}

#[test]
fn ragged_rows_are_reported_with_their_file_row() {
    let m = message(Table::parse("a,b\n1,2\n3\n4,5\n", "t.csv"));
    assert_eq!(m, "t.csv row 3: expected 2 fields, found 1");
    let m = message(Table::parse("a,b\n1,2\n3,4,5\n", "t.csv"));
    assert_eq!(m, "t.csv row 3: expected 2 fields, found 3");
    // A blank line still counts as a line of the file.
    let m = message(Table::parse("a,b\n\n1,2,3\n", "t.csv"));
    assert_eq!(m, "t.csv row 3: expected 2 fields, found 3");
    // So does the second line of a quoted multi-line cell.
    let m = message(Table::parse("a,b\r\n\"x\r\ny\",1\r\n3\r\n", "t.csv"));
    assert_eq!(m, "t.csv row 4: expected 2 fields, found 1");
}

#[test]
fn empty_input_and_bad_headers_are_errors() {
    assert!(matches!(Table::parse("", "e.csv"), Err(BnError::Empty(m)) if m.contains("e.csv")));
    let m = message(Table::parse("a,b,a\n1,2,3\n", "d.csv"));
    assert_eq!(
        m,
        "d.csv row 1: duplicate column name 'a' (columns 1 and 3)"
    );
    let m = message(Table::parse("a,,c\n1,2,3\n", "d.csv"));
    assert!(m.contains("column 2 has an empty name"), "{m}");
    // A header alone is a valid, empty table, but has no data to discretise.
    let t = Table::parse("a,b\n", "h.csv").expect("valid");
    assert_eq!(t.rows(), 0);
    assert!(matches!(t.discrete(&[0]), Err(BnError::Empty(_))));
}

#[test]
fn unknown_columns_list_the_available_names() {
    let t = Table::parse("force, slip ,label\n1,2,a\n", "g.csv").expect("valid");
    assert_eq!(t.index_of("slip").expect("trimmed name"), 1);
    let m = message(t.index_of("torque"));
    assert_eq!(m, "g.csv: no column 'torque' (columns: force, slip, label)");
    assert!(message(t.numeric(3)).contains("out of range"));
}

#[test]
fn numeric_errors_name_row_and_column() {
    let t = Table::parse("x,y\n1,2.5\n2,abc\n3,NaN\n4,inf\n", "n.csv").expect("valid");
    assert_eq!(t.numeric(0).expect("all numbers"), vec![1.0, 2.0, 3.0, 4.0]);
    assert_eq!(
        message(t.numeric(1)),
        "n.csv row 3, column 'y': 'abc' is not a number"
    );
    let t = Table::parse("x,y\n1,NaN\n", "n.csv").expect("valid");
    assert_eq!(
        message(t.numeric(1)),
        "n.csv row 2, column 'y': 'NaN' is not a finite number"
    );
    let t = Table::parse("x,y\n1,-inf\n", "n.csv").expect("valid");
    assert!(message(t.numeric(1)).contains("row 2, column 'y'"));
}

#[test]
fn discrete_states_sort_numerically_or_lexicographically() {
    let t = Table::parse("n,s,m\n10,b,1\n9,a,x\n2,c,1\n10,a,2\n", "c.csv").expect("valid");
    let d = t.discrete(&[0, 1, 2]).expect("no empty cells");
    assert_eq!(d.variables()[0].states, ["2", "9", "10"]);
    assert_eq!(d.column(0), &[2, 1, 0, 2]);
    assert_eq!(d.variables()[1].states, ["a", "b", "c"]);
    assert_eq!(d.column(1), &[1, 0, 2, 0]);
    // Mixed numbers and text: plain text order.
    assert_eq!(d.variables()[2].states, ["1", "2", "x"]);
    // Column order follows the request.
    let d = t.discrete(&[1, 0]).expect("valid");
    assert_eq!(d.variables()[0].name, "s");
    assert!(matches!(t.discrete(&[1, 1]), Err(BnError::Duplicate(_))));
    let t = Table::parse("a,b\n1,\n2,3\n", "m.csv").expect("valid");
    assert_eq!(
        message(t.discrete(&[1])),
        "m.csv row 2, column 'b': empty cell (missing values are not supported)"
    );
}

#[test]
fn reads_from_a_file() {
    let path = std::env::temp_dir().join(format!("bnlearn-table-{}.csv", std::process::id()));
    std::fs::write(&path, "a,b\n\"x, y\",1\nz,2\n").expect("temp dir is writable");
    let t = Table::read(&path);
    let _ = std::fs::remove_file(&path);
    let t = t.expect("valid file");
    assert_eq!(t.cell(0, 0), Some("x, y"));
    assert_eq!(t.numeric(1).expect("numbers"), vec![1.0, 2.0]);
    assert!(message(Table::read(Path::new("/nonexistent/file.csv"))).contains("cannot open"));
}
