//! Why a damper's evaluation in a study failed.

/// Why a damper's evaluation failed: the text of its `error` in `evaluations.csv` and the
/// checkpoint.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeasureError {
    /// Not one result row per scenario of the study.
    #[error("{rows} result rows for {scenarios} scenarios")]
    RowCount {
        /// The rows given.
        rows: usize,
        /// The study's scenarios.
        scenarios: usize,
    },
    /// A run of the damper failed.
    #[error("scenario `{label}`: {error}")]
    RunFailed {
        /// The scenario's label in the study.
        label: String,
        /// The run's error, as its row records it.
        error: String,
    },
    /// A row with neither metrics nor error.
    #[error("scenario `{label}`: no metrics")]
    NoMetrics {
        /// The scenario's label in the study.
        label: String,
    },
    /// A metric the study reads that the run does not have (or that is not finite).
    #[error("scenario `{label}`: metric `{metric}` is not defined for this run")]
    Undefined {
        /// The scenario's label in the study.
        label: String,
        /// The metric's key.
        metric: &'static str,
    },
}
