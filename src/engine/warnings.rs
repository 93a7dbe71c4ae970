//! Warnings collected while averaging, each said once.

use std::collections::BTreeSet;

/// Warnings in the order they first arose; a repeated key is not said again.
#[derive(Debug, Clone, Default)]
pub struct Warnings {
    keys: BTreeSet<String>,
    list: Vec<String>,
}

impl Warnings {
    /// Adds `message` unless a warning with the same `key` was given before.
    pub fn once(&mut self, key: &str, message: impl FnOnce() -> String) {
        if self.keys.insert(key.to_string()) {
            self.list.push(message());
        }
    }

    /// Adds `message` unconditionally.
    pub fn push(&mut self, message: String) {
        self.list.push(message);
    }

    /// The warnings said so far.
    pub fn list(&self) -> &[String] {
        &self.list
    }

    /// Takes the list.
    pub fn into_vec(self) -> Vec<String> {
        self.list
    }
}

/// "volumes 0, 3, 4 and 12 more": a short list of volume indices for a warning.
pub fn volume_list(indices: &[usize]) -> String {
    const SHOW: usize = 10;
    let shown: Vec<String> = indices.iter().take(SHOW).map(|i| i.to_string()).collect();
    let word = if indices.len() == 1 {
        "volume"
    } else {
        "volumes"
    };
    if indices.len() > SHOW {
        format!(
            "{word} {} and {} more",
            shown.join(", "),
            indices.len() - SHOW
        )
    } else {
        format!("{word} {}", shown.join(", "))
    }
}
