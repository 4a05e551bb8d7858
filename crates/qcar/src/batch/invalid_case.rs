//! Why a case of a batch cannot run: the error its scenario had when the batch was read.

/// Why a case of a batch cannot run: its scenario's error when the batch was read, the core's
/// with its type ([`InvalidCase::error`]), shared by the case's clones. Displayed as that
/// error (whose message holds its causes; it is not also this error's `source`, so an error
/// chain prints it once); two compare equal when their messages do.
#[derive(Debug, Clone)]
pub struct InvalidCase(std::sync::Arc<qcar_core::Error>);

impl InvalidCase {
    /// The case's error.
    pub fn new(e: qcar_core::Error) -> Self {
        Self(std::sync::Arc::new(e))
    }

    /// The scenario's error, typed.
    pub fn error(&self) -> &qcar_core::Error {
        &self.0
    }

    /// The state of a case between its expansion and its check (never seen by a caller of
    /// [`super::parse`], which checks every case).
    pub(crate) fn not_checked() -> Self {
        Self::new(qcar_core::Error::message("not checked"))
    }
}

impl std::fmt::Display for InvalidCase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

impl std::error::Error for InvalidCase {}

impl PartialEq for InvalidCase {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0) || self.to_string() == other.to_string()
    }
}
