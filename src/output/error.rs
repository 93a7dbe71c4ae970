//! Errors of the output writers, naming the file.

use std::path::{Path, PathBuf};
use thiserror::Error;

/// A failed write.
#[derive(Debug, Error)]
pub enum OutputError {
    // The io error is in the message and not the `source()`: a chain printed whole (the
    // binary's `{:#}`) said it twice.
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{}: {message}", path.display())]
    Format { path: PathBuf, message: String },
}

impl OutputError {
    pub fn io(path: &Path, error: std::io::Error) -> Self {
        OutputError::Io {
            path: path.to_path_buf(),
            error,
        }
    }

    pub fn format(path: &Path, message: impl Into<String>) -> Self {
        OutputError::Format {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The io error is said once, also where the whole chain of causes is printed.
    #[test]
    fn the_io_error_is_said_once() {
        let e = OutputError::io(
            Path::new("out/fields.csv"),
            std::io::Error::from(std::io::ErrorKind::PermissionDenied),
        );
        assert_eq!(e.to_string(), "out/fields.csv: permission denied");
        assert!(std::error::Error::source(&e).is_none());
    }
}
