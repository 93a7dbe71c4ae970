//! Whitespace-separated tokens of a text, with their line numbers.

/// Walks the tokens of a text, counting lines, without allocating.
#[derive(Clone)]
pub(crate) struct Tokens<'a> {
    text: &'a [u8],
    pos: usize,
    line: u64,
}

impl<'a> Tokens<'a> {
    pub(crate) fn new(text: &'a str) -> Self {
        Tokens {
            text: text.as_bytes(),
            pos: 0,
            line: 1,
        }
    }

    /// The line the cursor is on.
    pub(crate) fn line(&self) -> u64 {
        self.line
    }

    /// The next token and its line, or `None` at the end.
    pub(crate) fn next_token(&mut self) -> Option<(&'a str, u64)> {
        let t = self.text;
        while self.pos < t.len() && t[self.pos].is_ascii_whitespace() {
            if t[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        if self.pos == t.len() {
            return None;
        }
        let start = self.pos;
        while self.pos < t.len() && !t[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        // Tokens end at ASCII whitespace, so they are slices of valid UTF-8.
        let s = std::str::from_utf8(&t[start..self.pos]).unwrap_or("");
        Some((s, self.line))
    }

    /// The rest of the current line (after the last token), trimmed, and moves to the next line.
    pub(crate) fn rest_of_line(&mut self) -> &'a str {
        let t = self.text;
        let start = self.pos;
        while self.pos < t.len() && t[self.pos] != b'\n' {
            self.pos += 1;
        }
        let s = std::str::from_utf8(&t[start..self.pos]).unwrap_or("");
        if self.pos < t.len() {
            self.pos += 1;
            self.line += 1;
        }
        s.trim()
    }
}

/// A finite `f64` from a token; `None` for anything else (text, NaN, infinity).
pub(crate) fn parse_finite(tok: &str) -> Option<f64> {
    match fast_float2::parse::<f64, _>(tok) {
        Ok(v) if v.is_finite() => Some(v),
        _ => None,
    }
}
