//! The batch's overlays of its cases' time histories: for each group of cases compared in
//! one table of the summary (cross mode: the cases that differ in the first variant only,
//! e.g. the dampers on one road; [`Case::group`]), `timeseries_<group>.png`/`.svg` with every
//! case's time histories overlaid ([`crate::timeseries`]).
//!
//! Readable up to [`MAX_OVERLAY_CASES`] cases a group; a batch draws at most
//! [`MAX_OVERLAY_GROUPS`] groups (each case's decimated series is held until the batch
//! ends: bounded memory). A group above the limit, or a batch with too many groups, is skipped
//! with a [`Notice`] (which `qcar batch` prints on stderr); a batch run as shards draws none
//! (`qcar merge` has no time series).

use std::path::Path;

use super::spec::Case;
use crate::timeseries::TimeSeries;
use qcar_core::Env;
use qcar_core::formats::file_name::file_name;

/// Most cases of one overlay.
pub const MAX_OVERLAY_CASES: usize = 8;

/// Most overlays of one batch.
pub const MAX_OVERLAY_GROUPS: usize = 12;

/// What the overlays tell the user without failing the batch: a group not drawn, a figure
/// that could not be written. Displayed with its `note: ` or `warning: ` prefix.
#[derive(Debug, Clone, PartialEq)]
pub enum Notice {
    /// Something left out by design (too many cases or groups to draw readably).
    Note(String),
    /// Something that failed (a figure that could not be written).
    Warning(String),
}

impl std::fmt::Display for Notice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Note(t) => write!(f, "note: {t}"),
            Self::Warning(t) => write!(f, "warning: {t}"),
        }
    }
}

/// Which cases are overlaid, in which groups.
#[derive(Debug, Clone)]
pub struct Plan {
    /// By case index: whether its time histories are kept.
    pub keep: Vec<bool>,
    /// The groups drawn, each with its cases' indices in batch order.
    pub groups: Vec<(String, Vec<usize>)>,
}

/// The overlays of `cases` (`whole`: the batch's every case runs here, not a shard), `None`
/// when none is drawn, and a note for each group skipped.
pub fn plan(cases: &[&Case], whole: bool) -> (Option<Plan>, Vec<Notice>) {
    let mut notes = Vec::new();
    if !whole || cases.is_empty() {
        return (None, notes);
    }
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for c in cases {
        match groups.iter_mut().find(|(g, _)| *g == c.group) {
            Some((_, members)) => members.push(c.index),
            None => groups.push((c.group.clone(), vec![c.index])),
        }
    }
    let (small, large): (Vec<_>, Vec<_>) = groups
        .into_iter()
        .partition(|(_, m)| m.len() <= MAX_OVERLAY_CASES);
    for (g, m) in &large {
        notes.push(Notice::Note(format!(
            "no timeseries overlay for {}: {} cases, above the {MAX_OVERLAY_CASES} an overlay \
             shows readably (each case's own run has its metrics)",
            group_text(g),
            m.len()
        )));
    }
    if small.len() > MAX_OVERLAY_GROUPS {
        notes.push(Notice::Note(format!(
            "no timeseries overlays: {} groups of cases, above the {MAX_OVERLAY_GROUPS} a batch \
             draws",
            small.len()
        )));
        return (None, notes);
    }
    let max = cases.iter().map(|c| c.index).max().unwrap_or(0);
    let mut keep = vec![false; max + 1];
    for (_, m) in &small {
        for &i in m {
            keep[i] = true;
        }
    }
    let plan = (!small.is_empty()).then_some(Plan {
        keep,
        groups: small,
    });
    (plan, notes)
}

fn group_text(g: &str) -> String {
    if g.is_empty() {
        "the batch's cases".into()
    } else {
        format!("group `{g}`")
    }
}

/// Writes the overlay of each planned group from the kept `series` (the cases that ran;
/// a failed case is left out) into `out`; a figure that cannot be written is a warning
/// returned (the batch's results do not depend on it).
pub fn write(
    env: &Env,
    out: &Path,
    cases: &[&Case],
    plan: &Plan,
    series: Vec<(usize, TimeSeries)>,
) -> Vec<Notice> {
    let mut warnings = Vec::new();
    let mut used: Vec<String> = Vec::new();
    for (group, members) in &plan.groups {
        let runs: Vec<(String, &TimeSeries)> = members
            .iter()
            .filter_map(|i| {
                let case = cases.iter().find(|c| c.index == *i)?;
                let (_, ts) = series.iter().find(|(k, _)| k == i)?;
                let label = if case.variant.is_empty() {
                    case.label.clone()
                } else {
                    case.variant.clone()
                };
                (!ts.is_empty()).then_some((label, ts))
            })
            .collect();
        if runs.is_empty() {
            continue;
        }
        let base = if group.is_empty() {
            "timeseries_all".to_string()
        } else {
            // the group's labels (`road: eusama` is `eusama`), as the cases' names are made
            let labels: Vec<&str> = group
                .split(", ")
                .map(|p| p.split_once(": ").map_or(p, |(_, l)| l))
                .collect();
            format!("timeseries_{}", file_name(&labels.join("-")))
        };
        let mut name = base.clone();
        let mut k = 2;
        while used.contains(&name) {
            name = format!("{base}_{k}");
            k += 1;
        }
        used.push(name.clone());
        let charts = crate::timeseries::charts(&runs);
        if let Err(e) = crate::timeseries::write_named(&env.files, out, &name, &charts) {
            warnings.push(Notice::Warning(format!(
                "cannot write the overlay {name}: {e}"
            )));
        }
    }
    warnings
}
