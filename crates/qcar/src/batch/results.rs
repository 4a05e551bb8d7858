//! The results of a batch or of one of its shards: one row per case, as written to
//! `results.json` (and read back by `qcar merge`).

use crate::error::{Result, refuse};
use serde::{Deserialize, Serialize};

use super::spec::{Case, Shard};
pub use qcar_core::formats::ordered::Ordered;
use qcar_core::metrics::record::{Metrics, Outcome};

/// The result of one case: one row of `results.csv`/`results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Row {
    /// Position in the batch (0-based).
    pub index: usize,
    /// Unique case name.
    pub case: String,
    /// Readable label.
    pub label: String,
    /// Summary table of the case (see [`Case::group`]).
    pub group: String,
    /// Label within the group.
    pub variant: String,
    /// Varied parameters, column → value.
    pub params: Ordered<String>,
    /// Why the case failed (invalid scenario or simulation error); `null` when it ran.
    pub error: Option<String>,
    /// Every metric of `qcar run` but `scenario` (the case name), `wall_s` (a timing,
    /// which would make results differ between identical runs) and `interrupted` (a case
    /// stopped by Ctrl-C is an error): the run's [`Outcome`]; `null` when it failed.
    pub metrics: Option<Outcome>,
}

/// `results.json` or a shard's `results.shard-I-of-N.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Results {
    /// Batch name.
    pub batch: String,
    /// Batch description.
    pub description: String,
    /// Varied-parameter columns.
    pub columns: Vec<String>,
    /// Number of cases of the whole batch.
    pub cases_total: usize,
    /// The shard this file holds; `null` for all cases.
    pub shard: Option<Shard>,
    /// A shard's digest of the expanded cases of its batch ([`super::spec::Batch::cases_digest`]):
    /// `qcar merge` joins only shards whose digests agree. Absent from the results of a whole
    /// batch (and so from a merged `results.json`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cases_digest: Option<String>,
    /// One row per case, in case order.
    pub results: Vec<Row>,
}

/// The row of `case`: its metrics (as in `qcar run`, without `scenario`, `wall_s` and
/// `interrupted`) or its error.
pub fn row(case: &Case, result: &Result<Metrics>) -> Row {
    let (error, metrics) = match result {
        // the run finished but its MCAP log could not be written: an error, and the metrics
        Ok(m) if m.log_error.is_some() => (
            m.log_error
                .as_ref()
                .map(|e| format!("case `{}`: {e} (the metrics were kept)", case.name)),
            Some(m.outcome.clone()),
        ),
        Ok(m) => (None, Some(m.outcome.clone())),
        Err(e) => (Some(format!("{e:#}")), None),
    };
    Row {
        index: case.index,
        case: case.name.clone(),
        label: case.label.clone(),
        group: case.group.clone(),
        variant: case.variant.clone(),
        params: Ordered(case.params.clone()),
        error,
        metrics,
    }
}

/// `results.shard-I-of-N.json`.
pub fn shard_file_name(s: Shard) -> String {
    format!("results.shard-{}-of-{}.json", s.index, s.count)
}

/// An error naming the failed cases of `res`, if any (`source` names the batch).
pub fn fail_if_any_failed(source: &str, res: &Results) -> Result<()> {
    let failed: Vec<String> = res
        .results
        .iter()
        .filter(|r| r.error.is_some())
        .map(|r| format!("`{}`", r.case))
        .collect();
    if !failed.is_empty() {
        refuse!(
            "{source}: {} of {} cases failed: {} (their errors are above and in the results)",
            failed.len(),
            res.results.len(),
            failed.join(", ")
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_read_back_to_the_same_bits() {
        let mut m = Outcome::example();
        m.comfort.accel_rms_m_s2 = 1.9905267977484862;
        m.road_holding.travel_mean_m = -0.0012974961804138945;
        let row = |index, metrics, error: Option<&str>| Row {
            index,
            case: format!("c{index}"),
            label: "c".into(),
            group: String::new(),
            variant: "v".into(),
            params: Ordered(vec![("damper.c_n_s_m".into(), "1500".into())]),
            error: error.map(Into::into),
            metrics,
        };
        let res = Results {
            batch: "b".into(),
            description: String::new(),
            columns: vec!["damper.c_n_s_m".into()],
            cases_total: 4,
            shard: Some(Shard { index: 1, count: 2 }),
            cases_digest: Some("fnv1a64:0123456789abcdef".into()),
            results: vec![row(1, Some(m), None), row(3, None, Some("failed"))],
        };
        let text = serde_json::to_string_pretty(&res).unwrap();
        let back: Results = serde_json::from_str(&text).unwrap();
        assert_eq!(back, res);
        assert_eq!(serde_json::to_string_pretty(&back).unwrap(), text);
    }
}
