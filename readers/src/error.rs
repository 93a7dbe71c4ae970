//! Read errors that carry their position.

use std::fmt;
use std::path::PathBuf;
use thiserror::Error;

/// Where in a file an error was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Position {
    /// A 1-based line number.
    Line(u64),
    /// A snapshot, by its TIMESTEP.
    Timestep(u64),
    /// The file as a whole.
    File,
}

/// What went wrong, for callers that react differently (tests, `--allow-missing-contacts`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ErrorKind {
    /// The file could not be opened or read.
    Io,
    /// The text is not what the format says (a bad header, a short row, a bad number).
    #[default]
    Syntax,
    /// The file ended inside a snapshot.
    Truncated,
    /// The data is well formed but inconsistent (duplicate ids, unknown partners, boxes
    /// that disagree).
    Inconsistent,
    /// granavg cannot tell what the columns mean: the user must say (an option is named).
    Ambiguous,
    /// Particle and contact snapshots do not pair by TIMESTEP.
    Pairing,
    /// The file is of no known format.
    UnknownFormat,
}

/// An error reading or writing a file: one line, naming the file, the position and what
/// was expected.
#[derive(Debug, Error)]
pub struct ReadError {
    pub path: PathBuf,
    pub position: Position,
    pub message: String,
    pub kind: ErrorKind,
}

impl ReadError {
    /// An error at a line.
    pub fn at_line(path: impl Into<PathBuf>, line: u64, message: impl Into<String>) -> Self {
        ReadError {
            path: path.into(),
            position: Position::Line(line),
            message: message.into(),
            kind: ErrorKind::Syntax,
        }
    }

    /// A file whose last line, at `line`, has no newline. The engines end every line with
    /// one, so such a line is where the file was cut (a copy, or a run stopped while it
    /// wrote), and the cut can leave a shorter number that still parses: a mass
    /// `7.6340701482231949e-06` cut to `7.634070148223194` gave a density 1700 times too
    /// large without a word.
    pub fn unterminated(path: impl Into<PathBuf>, line: u64) -> Self {
        ReadError::at_line(
            path,
            line,
            "the file ends inside this line (no newline after it): it looks truncated; \
             engines end every line with a newline, so add one if the line is complete",
        )
        .with_kind(ErrorKind::Truncated)
    }

    /// An error in the snapshot of a TIMESTEP.
    pub fn at_timestep(
        path: impl Into<PathBuf>,
        timestep: u64,
        message: impl Into<String>,
    ) -> Self {
        ReadError {
            path: path.into(),
            position: Position::Timestep(timestep),
            message: message.into(),
            kind: ErrorKind::Inconsistent,
        }
    }

    /// An error about a whole file.
    pub fn in_file(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        ReadError {
            path: path.into(),
            position: Position::File,
            message: message.into(),
            kind: ErrorKind::Syntax,
        }
    }

    /// An I/O failure on `path`.
    pub fn io(path: impl Into<PathBuf>, err: &std::io::Error) -> Self {
        ReadError::in_file(path, err.to_string()).with_kind(ErrorKind::Io)
    }

    /// The same error, classified as `kind`.
    pub fn with_kind(mut self, kind: ErrorKind) -> Self {
        self.kind = kind;
        self
    }
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.path.display();
        match self.position {
            Position::Line(l) => write!(f, "{p}:{l}: {}", self.message),
            Position::Timestep(t) => write!(f, "{p}: TIMESTEP {t}: {}", self.message),
            Position::File => write!(f, "{p}: {}", self.message),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_file_and_line() {
        let e = ReadError::at_line(
            "dump.2000",
            9,
            "ITEM: ATOMS has no column for radius (need radius or --radius)",
        );
        assert_eq!(
            e.to_string(),
            "dump.2000:9: ITEM: ATOMS has no column for radius (need radius or --radius)"
        );
        assert_eq!(
            ReadError::at_timestep("c.dump", 500, "no contacts").to_string(),
            "c.dump: TIMESTEP 500: no contacts"
        );
    }
}
