//! What the commands share: the orifice law's name on the command line, the value parser of
//! the model crates' enums, the output folder, the warnings about a killed run's leftovers
//! and the verdict of a sweep. A leaf of the command line: it imports no command's module.

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use damper::OrificeLaw;

/// Orifice law names on the command line: the kind of a [`OrificeLaw`], whose
/// `Regularized` variant carries its transition pressure, which the command line takes
/// separately (`--dp-t`), so this is not a copy of the law but its name alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LawArg {
    /// The paper's square-root law, eqs. (2.5)–(2.6).
    Exact,
    /// Square root with a laminar transition below `--dp-t` (default).
    Regularized,
}

impl LawArg {
    /// The kind of `law`.
    pub fn of(law: OrificeLaw) -> Self {
        match law {
            OrificeLaw::Exact => Self::Exact,
            OrificeLaw::Regularized { .. } => Self::Regularized,
        }
    }

    /// The law with its transition pressure `--dp-t` (the default
    /// [`DEFAULT_DP_T`](damper::model::orifice::DEFAULT_DP_T) when not given); an error when
    /// it is given with the exact law, which has none (it was ignored without a word).
    pub fn law(self, dp_t: Option<f64>) -> anyhow::Result<OrificeLaw> {
        match (self, dp_t) {
            (Self::Exact, Some(v)) => anyhow::bail!(
                "--dp-t {v}: the laminar transition pressure belongs to the regularized orifice \
                 law; --orifice-law exact has none (leave out --dp-t, or use --orifice-law \
                 regularized)"
            ),
            (Self::Exact, None) => Ok(OrificeLaw::Exact),
            (Self::Regularized, v) => Ok(OrificeLaw::Regularized {
                dp_t: v.unwrap_or(damper::model::orifice::DEFAULT_DP_T),
            }),
        }
    }
}

impl Default for LawArg {
    /// The kind of [`OrificeLaw::default`] (regularized).
    fn default() -> Self {
        Self::of(OrificeLaw::default())
    }
}

/// Warns on stderr about every leftover of a killed run in `folders` (partial MCAP logs,
/// temporary files of atomic writes), naming each and how to recover a log: they are never
/// deleted or overwritten silently.
pub(crate) fn warn_stale(folders: &[std::path::PathBuf]) {
    let mut seen = std::collections::BTreeSet::new();
    for dir in folders {
        for f in qcar_log::partial::stale_files(dir) {
            if !seen.insert(f.clone()) {
                continue;
            }
            let name = f.file_name().map(|n| n.to_string_lossy().into_owned());
            if name.is_some_and(|n| n.ends_with(qcar_log::partial::PARTIAL_SUFFIX)) {
                eprintln!(
                    "warning: {} is the log of a run that was killed before it finished (or is \
                     still running); recover its data with `qcar recover {}`, then delete it",
                    f.display(),
                    f.display()
                );
            } else {
                eprintln!(
                    "warning: {} is the temporary file of a write that was killed before it \
                     finished; it holds no result and can be deleted",
                    f.display()
                );
            }
        }
    }
}

/// Creates a command's output folder `out` (`--out`), refusing a path that is a file.
pub(crate) fn create_out(out: &std::path::Path) -> anyhow::Result<()> {
    if out.is_file() {
        anyhow::bail!(
            "--out {}: it is a file; allowed is a folder (created if missing)",
            out.display()
        );
    }
    anyhow::Context::with_context(std::fs::create_dir_all(out), || {
        format!("cannot create the output folder {}", out.display())
    })
}

/// The error of a sweep of `total` runs (`noun`: `tests`, `points`) whose rows hold
/// `errors`: how many failed and how many did not run (an error `not run: …`, a signal
/// stopped the sweep); `Ok` when none.
pub(crate) fn sweep_result<'a>(
    errors: impl Iterator<Item = Option<&'a str>>,
    total: usize,
    noun: &str,
) -> anyhow::Result<()> {
    let (mut failed, mut not_run) = (0, 0);
    for e in errors.flatten() {
        if e.starts_with("not run:") {
            not_run += 1;
        } else {
            failed += 1;
        }
    }
    if failed + not_run == 0 {
        return Ok(());
    }
    let stopped = if not_run > 0 {
        format!(" and {not_run} did not run (stopped by a signal)")
    } else {
        String::new()
    };
    anyhow::bail!(
        "{failed} of {total} {noun} failed{stopped} (their rows name the error; the others are \
         in the files)"
    )
}

/// The clap value parser of an enum of the model crates that parses itself ([`FromStr`]),
/// so the command line keeps no copy of it: `values` are the names `--help` lists and a bad
/// value's error offers (with hidden aliases for other accepted spellings), and a listed
/// name is handed to `T::from_str`.
///
/// [`FromStr`]: std::str::FromStr
pub(crate) fn enum_parser<T>(
    values: impl IntoIterator<Item = PossibleValue>,
) -> impl TypedValueParser<Value = T>
where
    T: std::str::FromStr + Clone + Send + Sync + 'static,
    T::Err: Into<Box<dyn std::error::Error + Send + Sync + 'static>>,
{
    PossibleValuesParser::new(values).try_map(|name: String| name.parse::<T>())
}
