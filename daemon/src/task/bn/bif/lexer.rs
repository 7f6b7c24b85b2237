//! Tokens of BIF text, each with its line number.

use std::fmt;

use crate::task::bn::BnError;

/// A BIF token.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Token {
    /// A name, keyword or number (quotes removed from quoted names).
    Word(String),
    /// One of `{ } ( ) [ ] , ; |`.
    Punct(char),
}

impl fmt::Display for Token {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Token::Word(w) => write!(f, "'{w}'"),
            Token::Punct(c) => write!(f, "'{c}'"),
        }
    }
}

/// A token and the line (1-based) where it starts.
#[derive(Debug, Clone)]
pub(super) struct Lexed {
    pub token: Token,
    pub line: usize,
}

const PUNCT: &str = "{}()[],;|";

/// Split BIF text into tokens. Comments are dropped and so is every `property ...;`
/// statement (free text up to the next `;`), since nothing in it affects the network.
pub(super) fn tokenize(text: &str, source: &str) -> Result<Vec<Lexed>, BnError> {
    let err = |line: usize, message: &str| BnError::Parse {
        location: format!("{source} line {line}"),
        message: message.to_string(),
    };
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut line = 1;
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c == '\n' {
            line += 1;
            i += 1;
        } else if c.is_whitespace() {
            i += 1;
        } else if c == '/' && chars.get(i + 1) == Some(&'/') {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && chars.get(i + 1) == Some(&'*') {
            let start = line;
            i += 2;
            loop {
                match chars.get(i) {
                    None => return Err(err(start, "comment '/*' is never closed")),
                    Some('*') if chars.get(i + 1) == Some(&'/') => {
                        i += 2;
                        break;
                    }
                    Some('\n') => line += 1,
                    Some(_) => {}
                }
                i += 1;
            }
        } else if PUNCT.contains(c) {
            out.push(Lexed {
                token: Token::Punct(c),
                line,
            });
            i += 1;
        } else if c == '"' {
            let start = line;
            let mut word = String::new();
            i += 1;
            loop {
                match chars.get(i) {
                    None => return Err(err(start, "quoted name is never closed")),
                    Some('"') => break,
                    Some('\\') if i + 1 < chars.len() => {
                        word.push(chars[i + 1]);
                        i += 1;
                    }
                    Some(&ch) => {
                        if ch == '\n' {
                            line += 1;
                        }
                        word.push(ch);
                    }
                }
                i += 1;
            }
            i += 1;
            out.push(Lexed {
                token: Token::Word(word),
                line: start,
            });
        } else {
            let start = i;
            while i < chars.len()
                && !chars[i].is_whitespace()
                && !PUNCT.contains(chars[i])
                && chars[i] != '"'
            {
                i += 1;
            }
            let word: String = chars[start..i].iter().collect();
            if word == "property" {
                let at = line;
                while i < chars.len() && chars[i] != ';' {
                    if chars[i] == '\n' {
                        line += 1;
                    }
                    i += 1;
                }
                if i == chars.len() {
                    return Err(err(at, "'property' statement has no closing ';'"));
                }
                i += 1;
            } else {
                out.push(Lexed {
                    token: Token::Word(word),
                    line,
                });
            }
        }
    }
    Ok(out)
}
