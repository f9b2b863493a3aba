//! The library's error type: every failure says what went wrong and where.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    // The cause is part of the message (not a `source`), so it is printed once.
    #[error("cannot read {path}: {cause}")]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("cannot write {path}: {cause}")]
    Write {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("{path}: {message}")]
    Gltf { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Image { path: PathBuf, message: String },
    #[error("invalid settings: {0}")]
    Settings(String),
    /// No Vulkan loader, no device, a missing feature, a failed call: what and where.
    #[error("Vulkan: {0}")]
    Vulkan(String),
    /// The device stopped answering (lost, or past the fence's time bound) with work in flight:
    /// nothing on it can be freed or waited for, so the process should exit without tearing it
    /// down.
    #[error("Vulkan device fault: {0}")]
    DeviceFault(String),
    #[error("shader {file}: {message}")]
    Shader { file: String, message: String },
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub fn io(path: impl Into<PathBuf>, cause: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            cause,
        }
    }

    pub fn write(path: impl Into<PathBuf>, cause: std::io::Error) -> Self {
        Error::Write {
            path: path.into(),
            cause,
        }
    }
}
