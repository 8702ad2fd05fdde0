//! Reading and validating vehicle files, case files and the seed's DCAP decks.
//! Every error names the file, the line or field, the value and the rule broken.

/// A file that could not be read, parsed or validated.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
}
