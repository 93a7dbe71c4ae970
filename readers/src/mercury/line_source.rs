//! Lines of a text stream with their numbers, into one reused buffer.

use crate::error::ReadError;
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// Reads a stream line by line into one `String`, counting lines, so that a reader never
/// holds more than one line and never allocates per line.
pub(crate) struct LineSource<R> {
    src: R,
    pub(crate) path: PathBuf,
    pub(crate) buf: String,
    pub(crate) line: u64,
    /// A line read ahead and not yet consumed.
    pub(crate) pending: bool,
}

impl<R: BufRead> LineSource<R> {
    pub(crate) fn new(path: &Path, src: R) -> Self {
        LineSource {
            src,
            path: path.to_path_buf(),
            buf: String::new(),
            line: 0,
            pending: false,
        }
    }

    /// Moves to the next line; `false` at the end of the stream.
    pub(crate) fn advance(&mut self) -> Result<bool, ReadError> {
        if self.pending {
            self.pending = false;
            return Ok(true);
        }
        self.buf.clear();
        let n = self.src.read_line(&mut self.buf).map_err(|e| {
            ReadError::at_line(&self.path, self.line + 1, format!("cannot read: {e}"))
        })?;
        if n == 0 {
            return Ok(false);
        }
        self.line += 1;
        // MercuryDPM ends every line with a newline; a last line without one is a cut file.
        if !self.buf.ends_with('\n') {
            if self.buf.trim().is_empty() {
                return Ok(false);
            }
            return Err(ReadError::unterminated(&self.path, self.line));
        }
        Ok(true)
    }

    /// Keeps the current line for the next [`Self::advance`].
    pub(crate) fn push_back(&mut self) {
        self.pending = true;
    }

    pub(crate) fn err(&self, msg: impl Into<String>) -> ReadError {
        ReadError::at_line(&self.path, self.line, msg)
    }
}

/// Parses the whitespace-separated numbers of `line` into `out`; the error names the
/// column (1-based) and what was found.
pub(crate) fn numbers(line: &str, out: &mut Vec<f64>) -> Result<(), String> {
    out.clear();
    for (k, t) in line.split_ascii_whitespace().enumerate() {
        match fast_float2::parse::<f64, _>(t) {
            Ok(v) if v.is_finite() => out.push(v),
            _ => {
                let shown: String = t.chars().take(40).collect();
                return Err(format!(
                    "column {} is '{shown}', expected a finite number",
                    k + 1
                ));
            }
        }
    }
    Ok(())
}
