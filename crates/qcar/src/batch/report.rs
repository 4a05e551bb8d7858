//! The outputs of a batch: `results.json`, `results.csv`, `summary.md` (the key metrics per
//! table, the best in bold) and the comfort/road-holding trade-off plot.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::{Error, Result};
use serde_json::Value;

use super::results::{Results, Row};
use super::spec::display;
use qcar_core::formats::atomic::{self, AtomicFile};
use qcar_core::formats::file_name::file_name;
use qcar_core::formats::files::Files;
use qcar_core::metrics::keys::{Better, Metric};
use qcar_plot::{LabelledPoint, PointChart};

/// Checks, before a batch computes anything, that its output folder `out` can take its
/// files: creates the folder (and `cases/` in it, with `cases`), creates (and removes) a
/// temporary file in it as writing each output will, and refuses outputs that are inputs of
/// the run (recorded in `files`).
pub fn check_writable(files: &Files, out: &Path, cases: bool) -> Result<()> {
    let folder = if cases {
        out.join("cases")
    } else {
        out.to_path_buf()
    };
    std::fs::create_dir_all(&folder).map_err(|cause| Error::OutputFolder {
        check: "create",
        path: folder.clone(),
        cause,
    })?;
    // dropped without a commit, the temporary file is removed
    AtomicFile::create(files, &out.join("results.json"), ".qcar-", ".tmp").map_err(|cause| {
        Error::OutputFolder {
            check: "write into",
            path: out.to_path_buf(),
            cause,
        }
    })?;
    for name in ["results.csv", "summary.md", "tradeoff.svg", "tradeoff.png"] {
        files.refuse_input(&out.join(name)).map_err(Error::System)?;
    }
    Ok(())
}

/// The error `e` of writing the outputs of `res`, with the results saved where they can be
/// found: `res` is written to the folder `scratch` (the command line's temporary folder,
/// `$TMPDIR`; as `qcar-<batch>-<pid>.results.json`, or the shard file's name for a shard)
/// and the error names that file, or says that it could not be written either.
pub fn keep_results(files: &Files, scratch: &Path, res: &Results, e: Error) -> Error {
    let stem = format!("qcar-{}-{}", file_name(&res.batch), std::process::id());
    let (name, how) = match res.shard {
        Some(s) => (
            format!("{stem}.{}", super::results::shard_file_name(s)),
            "`qcar merge` takes it as a shard file",
        ),
        None => (
            format!("{stem}.results.json"),
            "copy it to the output folder as results.json",
        ),
    };
    let path = scratch.join(name);
    let ran = res.results.iter().filter(|r| r.error.is_none()).count();
    match atomic::write_json(files, &path, res) {
        Ok(()) => Error::OutputsNotWritten {
            cases: res.results.len(),
            ran,
            saved: Ok(path),
            how,
            cause: Box::new(e),
        },
        Err(e2) => Error::OutputsNotWritten {
            cases: res.results.len(),
            ran,
            saved: Err((path, Box::new(e2.into()))),
            how,
            cause: Box::new(e),
        },
    }
}

/// Writes `results.json`, `results.csv`, `summary.md` and `tradeoff.svg`/`.png` into `out`.
pub fn write_outputs(files: &Files, out: &Path, res: &Results) -> Result<()> {
    atomic::write_json(files, &out.join("results.json"), res)?;
    write_csv(files, &out.join("results.csv"), res)?;
    atomic::write_text(files, &out.join("summary.md"), &summary(res))?;
    let charts = tradeoff_charts(res);
    for ext in ["svg", "png"] {
        let path = out.join(format!("tradeoff.{ext}"));
        if charts.is_empty() {
            // no case ran: an earlier batch's plot must not pass for this one's
            if std::fs::symlink_metadata(&path).is_ok_and(|m| m.file_type().is_file()) {
                std::fs::remove_file(&path)
                    .map_err(|e| Error::io("remove the earlier", &path, e))?;
            }
        } else {
            qcar_plot::write_points(files, &path, &charts, (640, 480)).map_err(|e| {
                Error::WriteFile {
                    path: path.clone(),
                    cause: Box::new(e.into()),
                }
            })?;
        }
    }
    Ok(())
}

/// `text` as the text of one Markdown table cell: a `|` in a label would end the cell.
pub fn md_cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// Whether [`write_outputs`] draws the trade-off plot for `res` (some case ran).
pub fn has_tradeoff(res: &Results) -> bool {
    !tradeoff_charts(res).is_empty()
}

/// The metrics of any row, in the order of their keys (metrics only some cases have, such as
/// the EUSAMA result, are columns only if a case has them).
fn metric_columns(res: &Results) -> Vec<Metric> {
    Metric::ALL
        .iter()
        .copied()
        .filter(|k| {
            res.results
                .iter()
                .filter_map(|r| r.metrics.as_ref())
                .any(|m| k.field(m).is_some())
        })
        .collect()
}

fn write_csv(files: &Files, path: &Path, res: &Results) -> Result<()> {
    let keys = metric_columns(res);
    Ok(atomic::write_atomic(files, path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        let mut header = vec!["case".to_string(), "label".to_string()];
        header.extend(res.columns.iter().cloned());
        header.extend(keys.iter().map(|k| k.key().to_string()));
        header.push("error".into());
        csv.write_record(&header)?;
        for r in &res.results {
            let mut rec = vec![r.case.clone(), r.label.clone()];
            rec.extend(
                res.columns
                    .iter()
                    .map(|c| r.params.get(c).cloned().unwrap_or_default()),
            );
            rec.extend(
                keys.iter()
                    .map(|k| match r.metrics.as_ref().and_then(|m| k.json(m)) {
                        None | Some(Value::Null) => String::new(),
                        Some(v) => display(&v),
                    }),
            );
            rec.push(r.error.clone().unwrap_or_default());
            csv.write_record(&rec)?;
        }
        csv.flush()?;
        Ok(())
    })?)
}

/// The key metrics of the summary, its columns in order.
const KEY_METRICS: [Metric; 8] = [
    Metric::AccelWkRms,
    Metric::Vdv,
    Metric::TyreLoadRms,
    Metric::TyreLoadMin,
    Metric::LiftOff,
    Metric::TravelRms,
    Metric::EusamaPercent,
    Metric::PhaseMin,
];

/// `k`'s value `v` in the unit of its header, four significant digits, no exponent for the
/// magnitudes of these metrics.
fn fmt_metric(k: Metric, v: f64) -> String {
    let v = v * k.scale();
    if v == 0.0 {
        return "0".into();
    }
    let decimals = (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    format!("{v:.decimals$}")
}

/// Whether the case ran with a warning (a damper chamber pressure below
/// [`damper::CAVITATION_PA`]: the oil would cavitate, which the model does not include).
fn warned(r: &Row) -> bool {
    r.metrics.as_ref().is_some_and(|m| m.warning.is_some())
}

fn summary(res: &Results) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Batch `{}`\n", res.batch);
    if !res.description.is_empty() {
        let _ = writeln!(s, "{}\n", res.description);
    }
    let failed: Vec<&Row> = res.results.iter().filter(|r| r.error.is_some()).collect();
    let _ = writeln!(
        s,
        "{} cases, {} ran, {} failed. The best case per metric{} is in **bold**.\n",
        res.results.len(),
        res.results.len() - failed.len(),
        failed.len(),
        if res.results.iter().any(|r| !r.group.is_empty()) {
            " within each table"
        } else {
            ""
        }
    );
    let mut groups: Vec<&str> = Vec::new();
    for r in &res.results {
        if !groups.contains(&r.group.as_str()) {
            groups.push(&r.group);
        }
    }
    let case_header = res.columns.first().map_or("case", String::as_str);
    let mut used = Vec::new();
    for g in &groups {
        let rows: Vec<&Row> = res
            .results
            .iter()
            .filter(|r| r.group == *g && r.metrics.is_some())
            .collect();
        if !g.is_empty() {
            let _ = writeln!(s, "## {g}\n");
        }
        if rows.is_empty() {
            let _ = writeln!(s, "No case of this table ran.\n");
            continue;
        }
        for c in group_table(&mut s, &rows, case_header) {
            if !used.contains(&c) {
                used.push(c);
            }
        }
    }
    if !used.is_empty() {
        let _ = writeln!(s, "{}\n", which_is_better(&used));
    }
    warnings_and_failures(&mut s, res, &failed);
    s
}

/// A key metric's value of a row: `None` where it has none (a non-finite number is `null`
/// in the results: no value).
fn metric_value(r: &Row, k: Metric) -> Option<f64> {
    r.metrics
        .as_ref()
        .and_then(|m| k.value(m))
        .filter(|v| v.is_finite())
}

/// Writes the table of one group's `rows` (each has metrics) into `s`: a column per key
/// metric any of them has, the best value per column in bold. Returns the columns.
fn group_table(s: &mut String, rows: &[&Row], case_header: &str) -> Vec<Metric> {
    let cols: Vec<Metric> = KEY_METRICS
        .into_iter()
        .filter(|k| rows.iter().any(|r| metric_value(r, *k).is_some()))
        .collect();
    let _ = write!(s, "| {} |", md_cell(case_header));
    for k in &cols {
        let _ = write!(s, " {} |", k.header());
    }
    let _ = write!(s, "\n|---|");
    for _ in &cols {
        let _ = write!(s, "---:|");
    }
    s.push('\n');
    let best: Vec<Option<f64>> = cols.iter().map(|k| best_value(rows, *k)).collect();
    for r in rows {
        let mark = if warned(r) { " ⚠" } else { "" };
        let _ = write!(s, "| {}{mark} |", md_cell(&r.variant));
        for (k, b) in cols.iter().zip(&best) {
            match metric_value(r, *k) {
                None => s.push_str(" – |"),
                Some(v) if Some(v) == *b && !warned(r) => {
                    let _ = write!(s, " **{}** |", fmt_metric(*k, v));
                }
                Some(v) => {
                    let _ = write!(s, " {} |", fmt_metric(*k, v));
                }
            }
        }
        s.push('\n');
    }
    s.push('\n');
    cols
}

/// The best value of metric `k` over `rows` (the highest or the lowest, as the metric is
/// better): `None` for a metric without a better direction, when fewer than two cases have
/// it, or when every case has the same value. A case outside the model (cavitation) is
/// never the best.
fn best_value(rows: &[&Row], k: Metric) -> Option<f64> {
    let higher = match k.better() {
        Better::Higher => true,
        Better::Lower => false,
        Better::Neither => return None,
    };
    let vals: Vec<f64> = rows
        .iter()
        .filter(|r| !warned(r))
        .filter_map(|r| metric_value(r, k))
        .collect();
    let b = vals.iter().copied().fold(None, |acc: Option<f64>, v| {
        Some(match acc {
            None => v,
            Some(a) if higher => a.max(v),
            Some(a) => a.min(v),
        })
    })?;
    (vals.len() > 1 && vals.iter().any(|v| *v != b)).then_some(b)
}

/// The sentence on which direction is better, for the metrics of the tables (`used`).
fn which_is_better(used: &[Metric]) -> String {
    let headers = |better: Better| -> Vec<String> {
        KEY_METRICS
            .into_iter()
            .filter(|k| k.better() == better && used.contains(k))
            .map(Metric::header)
            .collect()
    };
    let (lower, higher) = (headers(Better::Lower), headers(Better::Higher));
    format!(
        "Lower is better for {} (comfort: ISO 2631-1 weighted body acceleration and vibration \
         dose; road holding: smaller dynamic tyre load and less time off the ground; \
         packaging: less suspension travel).{}",
        lower.join(", "),
        if higher.is_empty() {
            String::new()
        } else {
            format!(
                " Higher is better for {} (the tyre stays further from lift-off; EUSAMA > 40 % \
                 is rated good, a phase shift φ_min ≥ 35° passes).",
                higher.join(", ")
            )
        }
    )
}

/// The sections of the cases with a warning and of the `failed` cases, where there are any.
fn warnings_and_failures(s: &mut String, res: &Results, failed: &[&Row]) {
    let warnings: Vec<(&Row, &str)> = res
        .results
        .iter()
        .filter_map(|r| Some((r, r.metrics.as_ref()?.warning.as_deref()?)))
        .collect();
    if !warnings.is_empty() {
        let _ = writeln!(
            s,
            "## Warnings\n\nThe cases marked ⚠ ran outside the model (their numbers are shown but \
             none is counted as the best):\n"
        );
        for (r, w) in warnings {
            let _ = writeln!(s, "- `{}`: {w}", r.case);
        }
        s.push('\n');
    }
    if !failed.is_empty() {
        let _ = writeln!(s, "## Failed cases\n");
        for r in failed {
            let _ = writeln!(
                s,
                "- `{}`: {}",
                r.case,
                r.error.as_deref().unwrap_or_default()
            );
        }
        s.push('\n');
    }
}

/// Comfort against road holding: one panel per summary table (one in all when there are more
/// than four tables), one labelled point per case that ran.
fn tradeoff_charts(res: &Results) -> Vec<PointChart> {
    let point = |r: &Row, label: &str| {
        let m = r.metrics.as_ref()?;
        let x = Metric::AccelWkRms.value(m)?;
        let y = Metric::TyreLoadRms.value(m)?;
        (x.is_finite() && y.is_finite()).then(|| LabelledPoint {
            label: label.to_string(),
            x,
            y,
            warning: m.warning.is_some(),
        })
    };
    let chart = |title: String, points: Vec<LabelledPoint>| PointChart {
        title,
        x_label: "comfort: weighted body accel. RMS a_w [m/s²]".into(),
        y_label: "road holding: dynamic tyre load RMS [× static]".into(),
        points,
    };
    let mut groups: Vec<&str> = Vec::new();
    for r in &res.results {
        if !groups.contains(&r.group.as_str()) {
            groups.push(&r.group);
        }
    }
    let charts: Vec<PointChart> = if groups.len() <= 4 {
        groups
            .iter()
            .map(|g| {
                let pts = res
                    .results
                    .iter()
                    .filter(|r| r.group == *g)
                    .filter_map(|r| point(r, &r.variant))
                    .collect();
                let title = if g.is_empty() {
                    res.batch.clone()
                } else {
                    g.to_string()
                };
                chart(title, pts)
            })
            .collect()
    } else {
        vec![chart(
            res.batch.clone(),
            res.results
                .iter()
                .filter_map(|r| point(r, &r.label))
                .collect(),
        )]
    };
    charts
        .into_iter()
        .filter(|c| !c.points.is_empty())
        .collect()
}
