//! Errors of building the controller's model from a URDF.

/// Why a URDF cannot be used as the controller's model. Every message names the file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotModelError {
    #[error("cannot read URDF {file}: {message}")]
    Read { file: String, message: String },
    #[error("URDF {file}: {message}")]
    Structure { file: String, message: String },
    /// A requested joint lock cannot be applied (no such joint, on the chain, out of range).
    #[error("URDF {file}: {message}")]
    Lock { file: String, message: String },
}

impl RobotModelError {
    pub(crate) fn structure(file: &str, message: impl Into<String>) -> Self {
        Self::Structure {
            file: file.to_string(),
            message: message.into(),
        }
    }
}
