//! The one error type of the configuration module.

use std::fmt;

/// One thing wrong in a cell file: the key (dotted path) and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub key: String,
    pub reason: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.key, self.reason)
    }
}

/// Why a cell file could not be used. Every variant names the file.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not among the files embedded in this binary (give a cell file on disk)")]
    NotEmbedded { path: String },
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: format_version {found} is not supported (this build reads {expected})")]
    Version {
        file: String,
        found: u32,
        expected: u32,
    },
    #[error("{file}: {} problem(s):\n{}", problems.len(), list(problems))]
    Invalid {
        file: String,
        problems: Vec<Problem>,
    },
}

fn list(problems: &[Problem]) -> String {
    problems
        .iter()
        .map(|p| format!("  - {p}"))
        .collect::<Vec<_>>()
        .join("\n")
}
