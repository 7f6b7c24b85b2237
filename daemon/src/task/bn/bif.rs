//! The BIF (Bayesian Interchange Format, Cozman 1998, version 0.15) text format, as used by
//! the bnlearn repository networks (ALARM, ASIA) and by pgmpy's `BIFReader` / `BIFWriter`.
//!
//! Supported: `network NAME { ... }` (contents ignored), `variable X { type discrete [ n ]
//! { s1, s2 }; }`, `probability ( X | A, B ) { (a1, b1) p1, p2; ... }` with rows keyed by
//! parent state names in any order, an optional `default p1, p2;` row for rows not listed,
//! `table p1, p2;` for parentless variables, `property ...;` statements (skipped), `//` and
//! `/* */` comments and double-quoted names.

mod assemble;
mod lexer;
mod write;

use std::path::Path;

use crate::task::bn::{BnError, Network, Variable};

use lexer::{Lexed, Token, tokenize};
pub use write::write_bif;

/// Tolerance on row sums checked while parsing (the same as [`Network::new`]'s).
const ROW_SUM_TOLERANCE: f64 = 1e-6;

/// Read and parse a BIF file; error locations name the file and line.
pub fn read_bif(path: &Path) -> Result<Network, BnError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| BnError::Parse {
        location: name.clone(),
        message: format!("cannot read: {e}"),
    })?;
    parse_bif(&text, &name)
}

/// Parse BIF text; `source` (e.g. the file name) prefixes error locations
/// (`"alarm.bif line 12"`). Variables keep their declaration order.
pub fn parse_bif(text: &str, source: &str) -> Result<Network, BnError> {
    let tokens = tokenize(text, source)?;
    let mut p = Parser {
        tokens,
        pos: 0,
        source,
        variables: Vec::new(),
        declared_at: Vec::new(),
        tables: Vec::new(),
    };
    p.document()?;
    p.finish()
}

/// One `probability` block before assembly.
struct Table {
    line: usize,
    child: usize,
    parents: Vec<usize>,
    /// `(line, parent state names, values)`; for `table` the names are empty.
    rows: Vec<(usize, Vec<String>, Vec<f64>)>,
    default: Option<(usize, Vec<f64>)>,
    is_table: bool,
}

struct Parser<'a> {
    tokens: Vec<Lexed>,
    pos: usize,
    source: &'a str,
    variables: Vec<Variable>,
    declared_at: Vec<usize>,
    tables: Vec<Table>,
}

impl Parser<'_> {
    fn err(&self, line: usize, message: impl Into<String>) -> BnError {
        BnError::Parse {
            location: format!("{} line {line}", self.source),
            message: message.into(),
        }
    }

    /// Line of the current token (or of the last one at end of input).
    fn line(&self) -> usize {
        self.tokens
            .get(self.pos)
            .or(self.tokens.last())
            .map_or(1, |t| t.line)
    }

    fn next(&mut self, what: &str) -> Result<Lexed, BnError> {
        let t = self.tokens.get(self.pos).cloned().ok_or_else(|| {
            self.err(
                self.line(),
                format!("unexpected end of file, expected {what}"),
            )
        })?;
        self.pos += 1;
        Ok(t)
    }

    fn peek_punct(&self, c: char) -> bool {
        matches!(self.tokens.get(self.pos), Some(Lexed { token: Token::Punct(x), .. }) if *x == c)
    }

    fn expect_punct(&mut self, c: char) -> Result<(), BnError> {
        let t = self.next(&format!("'{c}'"))?;
        match t.token {
            Token::Punct(x) if x == c => Ok(()),
            other => Err(self.err(t.line, format!("expected '{c}', found {other}"))),
        }
    }

    fn word(&mut self, what: &str) -> Result<(String, usize), BnError> {
        let t = self.next(what)?;
        match t.token {
            Token::Word(w) => Ok((w, t.line)),
            other => Err(self.err(t.line, format!("expected {what}, found {other}"))),
        }
    }

    fn keyword(&mut self, kw: &str) -> Result<(), BnError> {
        let (w, line) = self.word(&format!("'{kw}'"))?;
        if w == kw {
            Ok(())
        } else {
            Err(self.err(line, format!("expected '{kw}', found '{w}'")))
        }
    }

    fn document(&mut self) -> Result<(), BnError> {
        while self.pos < self.tokens.len() {
            let (w, line) = self.word("'network', 'variable' or 'probability'")?;
            match w.as_str() {
                "network" => self.network()?,
                "variable" => self.variable(line)?,
                "probability" => self.probability(line)?,
                _ => {
                    return Err(self.err(
                        line,
                        format!("expected 'network', 'variable' or 'probability', found '{w}'"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// `network NAME { ... }`: the name and block contents carry nothing we need.
    fn network(&mut self) -> Result<(), BnError> {
        if !self.peek_punct('{') {
            self.word("network name")?;
        }
        let open = self.line();
        self.expect_punct('{')?;
        let mut depth = 1;
        while depth > 0 {
            let t = self
                .next("'}'")
                .map_err(|_| self.err(open, "network block is never closed"))?;
            match t.token {
                Token::Punct('{') => depth += 1,
                Token::Punct('}') => depth -= 1,
                _ => {}
            }
        }
        Ok(())
    }

    fn variable(&mut self, line: usize) -> Result<(), BnError> {
        let (name, _) = self.word("variable name")?;
        if self.variables.iter().any(|v| v.name == name) {
            return Err(self.err(line, format!("variable '{name}' is declared twice")));
        }
        self.expect_punct('{')?;
        let mut states: Option<Vec<String>> = None;
        while !self.peek_punct('}') {
            let (w, wline) = self.word("'type' or '}'")?;
            if w != "type" {
                return Err(self.err(
                    wline,
                    format!("expected 'type' or '}}' in variable '{name}', found '{w}'"),
                ));
            }
            self.keyword("discrete")?;
            self.expect_punct('[')?;
            let (n, nline) = self.word("number of states")?;
            let n: usize = n.parse().map_err(|_| {
                self.err(
                    nline,
                    format!("number of states '{n}' is not a whole number"),
                )
            })?;
            self.expect_punct(']')?;
            self.expect_punct('{')?;
            let list = self.word_list('}', "state name")?;
            self.expect_punct(';')?;
            if list.len() != n {
                return Err(self.err(
                    wline,
                    format!(
                        "variable '{name}' declares {n} states but lists {}",
                        list.len()
                    ),
                ));
            }
            if n == 0 {
                return Err(self.err(wline, format!("variable '{name}' has no states")));
            }
            for (k, s) in list.iter().enumerate() {
                if list[..k].contains(s) {
                    return Err(
                        self.err(wline, format!("variable '{name}' lists state '{s}' twice"))
                    );
                }
            }
            states = Some(list);
        }
        self.expect_punct('}')?;
        let states = states.ok_or_else(|| {
            self.err(
                line,
                format!("variable '{name}' has no 'type discrete' line"),
            )
        })?;
        self.variables.push(Variable { name, states });
        self.declared_at.push(line);
        Ok(())
    }

    /// Comma-separated words up to (and consuming) `close`.
    fn word_list(&mut self, close: char, what: &str) -> Result<Vec<String>, BnError> {
        let mut out = Vec::new();
        loop {
            if self.peek_punct(close) && out.is_empty() {
                self.pos += 1;
                return Ok(out);
            }
            out.push(self.word(what)?.0);
            let t = self.next(&format!("',' or '{close}'"))?;
            match t.token {
                Token::Punct(',') => {}
                Token::Punct(c) if c == close => return Ok(out),
                other => {
                    return Err(
                        self.err(t.line, format!("expected ',' or '{close}', found {other}"))
                    );
                }
            }
        }
    }

    fn index_of(&self, name: &str, line: usize) -> Result<usize, BnError> {
        self.variables
            .iter()
            .position(|v| v.name == name)
            .ok_or_else(|| self.err(line, format!("'{name}' is not a declared variable")))
    }

    fn probability(&mut self, line: usize) -> Result<(), BnError> {
        self.expect_punct('(')?;
        let (child_name, cline) = self.word("variable name")?;
        let child = self.index_of(&child_name, cline)?;
        let mut parents = Vec::new();
        if self.peek_punct('|') {
            self.pos += 1;
            for name in self.word_list(')', "parent name")? {
                let p = self.index_of(&name, line)?;
                if p == child || parents.contains(&p) {
                    return Err(self.err(
                        line,
                        format!("'{name}' is listed twice or as its own parent"),
                    ));
                }
                parents.push(p);
            }
        } else {
            self.expect_punct(')')?;
        }
        if self.tables.iter().any(|t| t.child == child) {
            return Err(self.err(line, format!("second probability block for '{child_name}'")));
        }
        self.expect_punct('{')?;
        let mut table = Table {
            line,
            child,
            parents,
            rows: Vec::new(),
            default: None,
            is_table: false,
        };
        while !self.peek_punct('}') {
            let row_line = self.line();
            if self.peek_punct('(') {
                self.pos += 1;
                let key = self.word_list(')', "parent state")?;
                let values = self.numbers()?;
                table.rows.push((row_line, key, values));
            } else {
                let (w, wline) = self.word("'table', 'default', '(' or '}'")?;
                match w.as_str() {
                    "table" => {
                        table.is_table = true;
                        let values = self.numbers()?;
                        table.rows.push((wline, Vec::new(), values));
                    }
                    "default" => table.default = Some((wline, self.numbers()?)),
                    _ => {
                        return Err(self.err(
                            wline,
                            format!("expected 'table', 'default', '(' or '}}', found '{w}'"),
                        ));
                    }
                }
            }
        }
        self.expect_punct('}')?;
        self.tables.push(table);
        Ok(())
    }

    /// Probabilities separated by commas (or just blanks), ending with ';'.
    fn numbers(&mut self) -> Result<Vec<f64>, BnError> {
        let mut out = Vec::new();
        loop {
            let t = self.next("a probability or ';'")?;
            match t.token {
                Token::Punct(';') => return Ok(out),
                Token::Punct(',') if !out.is_empty() => {}
                Token::Word(w) => {
                    let x: f64 = w
                        .parse()
                        .map_err(|_| self.err(t.line, format!("'{w}' is not a number")))?;
                    out.push(x);
                }
                other => {
                    return Err(self.err(
                        t.line,
                        format!("expected a probability or ';', found {other}"),
                    ));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
