//! Why shard results could not be read or merged (`qcar merge`).

use std::fmt;
use std::path::PathBuf;

use qcar_core::error::chain;

use super::shard::ShardError;

/// Why shard results could not be read or merged. Each message names the file and holds its
/// cause.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// A folder given could not be listed.
    #[error("cannot read folder {}: {cause}", dir.display())]
    ReadFolder {
        /// The folder.
        dir: PathBuf,
        /// The operating system's error.
        cause: std::io::Error,
    },
    /// A folder given holds no shard results.
    #[error("no shard results (results.shard-I-of-N.json) in {}", dir.display())]
    NoShards {
        /// The folder.
        dir: PathBuf,
    },
    /// A file could not be read (missing, too large, not UTF-8); boxed, as the core's
    /// error is large.
    #[error(transparent)]
    Read(Box<qcar_core::Error>),
    /// A file that is not strict JSON (a byte-order mark, a duplicate key, …).
    #[error("invalid shard results {}: {}", file.display(), chain(cause))]
    Json {
        /// The file.
        file: PathBuf,
        /// What is wrong with its JSON.
        cause: Box<qcar_core::Error>,
    },
    /// A field that is not what a batch writes.
    #[error("invalid shard results {}: at `{at}`: {cause}", file.display())]
    Field {
        /// The file.
        file: PathBuf,
        /// The field's path.
        at: String,
        /// What is wrong with it.
        cause: serde_json::Error,
    },
    /// A file's `shard` that is not one of a batch's slices.
    #[error("invalid shard results {}: at `shard`: {cause}", file.display())]
    Shard {
        /// The file.
        file: PathBuf,
        /// What is wrong with it.
        cause: ShardError,
    },
    /// A row with neither metrics nor an error.
    #[error(
        "invalid shard results {}: at `results[{row}]`: neither `metrics` nor `error`: a row a \
         batch wrote has one of them (was the file edited?)",
        file.display()
    )]
    EmptyRow {
        /// The file.
        file: PathBuf,
        /// The row's index in the file.
        row: usize,
    },
    /// A name or label that is not printable text (a control character, a bidirectional
    /// override): it would reach the terminal, `results.csv` and `summary.md` as it is.
    #[error("invalid shard results {}: {}", file.display(), chain(cause))]
    Unprintable {
        /// The file.
        file: PathBuf,
        /// The field and what is wrong with it.
        cause: Box<qcar_core::Error>,
    },
    /// A metric below zero that no run gives a negative value (an RMS, a time, a peak).
    #[error(
        "invalid shard results {}: at `results[{row}].metrics.{key}`: {value} is below zero, \
         which no run gives it (was the file edited?)",
        file.display()
    )]
    Impossible {
        /// The file.
        file: PathBuf,
        /// The row's index in the file.
        row: usize,
        /// The metric's key.
        key: &'static str,
        /// Its value.
        value: f64,
    },
    /// Two rows of the merged batch with one case name (each case has its own folder,
    /// `cases/<case>`).
    #[error(
        "batch `{batch}`: rows {first} and {second} are both case `{case}` (case names are \
         unique in a batch; was a shard edited?)"
    )]
    DuplicateCase {
        /// The batch.
        batch: String,
        /// The case name.
        case: String,
        /// The two rows' indices in the batch.
        first: usize,
        /// The second.
        second: usize,
    },
    /// No file to merge.
    #[error("no shard results to merge")]
    NothingToMerge,
    /// Results handed to [`merge_results`] whose `shard` is not one of a batch's slices
    /// (results not read by [`read_shards`], which checks it).
    #[error("{}: at `shard`: {cause}", file.display())]
    ShardOutOfRange {
        /// The file.
        file: PathBuf,
        /// What is wrong with it.
        cause: ShardError,
    },
    /// A file holding a whole batch's results.
    #[error("{} holds the results of a whole batch, not of a shard", file.display())]
    WholeBatch {
        /// The file.
        file: PathBuf,
    },
    /// A shard of another batch (name, case count, columns or shard count).
    #[error(
        "{} (batch `{}`, shard {}/{}, {} cases) does not belong with {} (batch `{}`, {} shards, \
         {} cases)",
        .0.file.display(),
        .0.batch,
        .0.index,
        .0.count,
        .0.cases,
        .0.first.display(),
        .0.first_batch,
        .0.first_count,
        .0.first_cases
    )]
    OtherBatch(Box<Mismatch>),
    /// A shard of the same batch name and size but another batch file (its cases differ).
    #[error(
        "{} (shard {}/{}) and {} come from different batch files: their cases differ (cases \
         digest {} vs {}), though both are batch `{}` with {} cases; run every shard from the \
         same batch file",
        .0.file.display(),
        .0.index,
        .0.first_count,
        .0.first.display(),
        .0.digest.as_deref().unwrap_or("none"),
        .0.first_digest.as_deref().unwrap_or("none"),
        .0.first_batch,
        .0.first_cases
    )]
    OtherCases(Box<Mismatch>),
    /// A shard given twice.
    #[error(
        "shard {index}/{count} is given twice: {} and {}",
        first.display(),
        second.display()
    )]
    Twice {
        /// The shard index.
        index: usize,
        /// The shard count.
        count: usize,
        /// The file read first.
        first: PathBuf,
        /// The file read second.
        second: PathBuf,
    },
    /// Shards not given.
    #[error(
        "shards {} of batch `{batch}` are missing (run `qcar batch FILE --shard I/{count}` for \
         them)",
        Slices(missing, *count)
    )]
    Missing {
        /// The missing shard indices.
        missing: Vec<usize>,
        /// The shard count.
        count: usize,
        /// The batch's name.
        batch: String,
    },
    /// Shards whose rows are not the batch's cases once each.
    #[error("the shards of batch `{batch}` hold {rows} rows, not its {cases} cases once each")]
    RowCount {
        /// The batch's name.
        batch: String,
        /// The rows the shards hold.
        rows: usize,
        /// The batch's case count.
        cases: usize,
    },
}

impl From<qcar_core::Error> for MergeError {
    fn from(e: qcar_core::Error) -> Self {
        Self::Read(Box::new(e))
    }
}

/// A shard that does not belong with the first one given: both as their files say.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    /// The shard's file.
    pub file: PathBuf,
    /// Its batch's name.
    pub batch: String,
    /// Its shard index.
    pub index: usize,
    /// Its shard count.
    pub count: usize,
    /// Its batch's case count.
    pub cases: usize,
    /// Its cases digest.
    pub digest: Option<String>,
    /// The first file.
    pub first: PathBuf,
    /// The first file's batch name.
    pub first_batch: String,
    /// The first file's shard count.
    pub first_count: usize,
    /// The first file's case count.
    pub first_cases: usize,
    /// The first file's cases digest.
    pub first_digest: Option<String>,
}

/// Shard indices as `I/N, J/N`.
struct Slices<'a>(&'a [usize], usize);

impl fmt::Display for Slices<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, i) in self.0.iter().enumerate() {
            if k > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{i}/{}", self.1)?;
        }
        Ok(())
    }
}
