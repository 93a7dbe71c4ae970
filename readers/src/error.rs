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

/// An error reading or writing a file: one line, naming the file, the position and what
/// was expected.
#[derive(Debug, Error)]
pub struct ReadError {
    pub path: PathBuf,
    pub position: Position,
    pub message: String,
}

impl ReadError {
    /// An error at a line.
    pub fn at_line(path: impl Into<PathBuf>, line: u64, message: impl Into<String>) -> Self {
        ReadError {
            path: path.into(),
            position: Position::Line(line),
            message: message.into(),
        }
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
        }
    }

    /// An error about a whole file.
    pub fn in_file(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        ReadError {
            path: path.into(),
            position: Position::File,
            message: message.into(),
        }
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
