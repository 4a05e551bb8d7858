//! Golden results: every shipped scenario, the shipped batch, the rig and the paper's report,
//! run through the `qcar` binary at their shipped settings, compared with the files under
//! `tests/golden/` to the last bit.
//!
//! What is compared:
//! - `qcar run FILE --json` for every scenario of `scenarios/` (the line it prints, with the
//!   wall time removed), and a digest of every message of its MCAP log (topic, log time and
//!   payload bytes; the metadata record holds wall times and is left out);
//! - `qcar batch scenarios/batch_hard_vs_soft.json`: `results.json`, `results.csv` and
//!   `summary.md` as written;
//! - `qcar rig --json` on a sine (both orifice laws; timings removed) and a digest of its
//!   `--csv` time series;
//! - `qcar paper`: `report.json` and a digest of each figure's CSV.
//!
//! The CLI prints floats in their shortest round-trip form, so equal text means equal bits.
//! A refactor must leave every file unchanged; a change that is meant is re-blessed with
//! `QCAR_BLESS=1 cargo test -p qcar --test tests golden` and explained (which values, by how
//! much: the failure message lists the largest relative difference per file, and
//! `tools/golden_diff.py OLD [NEW]` the largest per key between two commits).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::util::qcar_ok;

/// The golden files' folder, `tests/golden/`.
fn golden_dir() -> PathBuf {
    qcar_testkit::repo_path("tests/golden")
}

fn bless() -> bool {
    std::env::var_os("QCAR_BLESS").is_some_and(|v| v == "1")
}

/// FNV-1a, 64 bit: a stable digest with no dependency.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// `text` (one JSON object) without the members named in `keys`, by text, so that no float
/// is parsed and printed again.
fn without_keys(text: &str, keys: &[&str]) -> String {
    let mut s = text.trim().to_string();
    for key in keys {
        let pat = format!("\"{key}\":");
        while let Some(start) = s.find(&pat) {
            let rest = &s[start + pat.len()..];
            let end = start + pat.len() + rest.find([',', '}']).expect("a JSON member ends");
            // remove the member and one adjacent comma
            if s[end..].starts_with(',') {
                s.replace_range(start..=end, "");
            } else if s[..start].ends_with(',') {
                s.replace_range(start - 1..end, "");
            } else {
                s.replace_range(start..end, "");
            }
        }
    }
    s
}

/// Digest of every message of an MCAP file: topic, log time, payload.
fn mcap_digest(path: &Path) -> String {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut all = Vec::new();
    let mut n = 0u64;
    for m in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let m = m.expect("a message");
        all.extend_from_slice(m.channel.topic.as_bytes());
        all.extend_from_slice(&m.log_time.to_le_bytes());
        all.extend_from_slice(&m.data);
        n += 1;
    }
    format!("{n} messages, fnv1a {:016x}", fnv1a(&all))
}

fn file_digest(path: &Path) -> String {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    format!("{} bytes, fnv1a {:016x}", bytes.len(), fnv1a(&bytes))
}

/// Every float of a JSON text, in order (for the report of a difference).
fn numbers(text: &str) -> Vec<f64> {
    let mut out = Vec::new();
    let mut cur = String::new();
    for c in text.chars().chain([' ']) {
        if c.is_ascii_digit() || matches!(c, '-' | '+' | '.' | 'e' | 'E') {
            cur.push(c);
        } else {
            if let Ok(v) = cur.parse::<f64>() {
                out.push(v);
            }
            cur.clear();
        }
    }
    out
}

/// The largest relative difference between the numbers of two texts of the same shape.
fn largest_difference(a: &str, b: &str) -> String {
    let (x, y) = (numbers(a), numbers(b));
    if x.len() != y.len() {
        return format!("{} numbers now, {} in the golden file", x.len(), y.len());
    }
    let (mut worst, mut changed) = (0.0_f64, 0);
    for (p, q) in x.iter().zip(&y) {
        if p.to_bits() != q.to_bits() {
            changed += 1;
            let scale = p.abs().max(q.abs()).max(f64::MIN_POSITIVE);
            worst = worst.max((p - q).abs() / scale);
        }
    }
    format!(
        "{changed} of {} numbers differ, largest relative difference {worst:.3e}",
        x.len()
    )
}

/// Compares (or with `QCAR_BLESS=1` writes) one golden text; returns a failure line.
fn check(name: &str, now: &str) -> Option<String> {
    let path = golden_dir().join(name);
    if bless() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, now).unwrap();
        return None;
    }
    let was = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) => {
            return Some(format!(
                "{name}: no golden file ({e}); bless with QCAR_BLESS=1"
            ));
        }
    };
    (was != now).then(|| format!("{name}: changed ({})", largest_difference(now, &was)))
}

fn assert_all(failures: Vec<String>) {
    assert!(
        failures.is_empty(),
        "golden results changed:\n  {}",
        failures.join("\n  ")
    );
}

fn scenario_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(qcar_testkit::repo_path("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension().is_some_and(|e| e == "json")
                && !p.file_name().is_some_and(|n| {
                    let n = n.to_string_lossy();
                    n.starts_with("batch_") || n.starts_with("tune_")
                })
        })
        .collect();
    files.sort();
    files
}

#[test]
fn golden_scenarios() {
    let dir = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    let mut digests = BTreeMap::new();
    let files = scenario_files();
    assert!(files.len() >= 7, "{files:?}");
    for f in &files {
        let stem = f.file_stem().unwrap().to_string_lossy().to_string();
        let out = dir.path().join(&stem);
        let mcap = dir.path().join(format!("{stem}.mcap"));
        let printed = qcar_ok(
            dir.path(),
            &[
                "run",
                f.to_str().unwrap(),
                "--json",
                "--out",
                out.to_str().unwrap(),
                "--mcap",
                mcap.to_str().unwrap(),
            ],
        );
        let metrics = without_keys(&printed, &["wall_s"]);
        failures.extend(check(&format!("run/{stem}.json"), &format!("{metrics}\n")));
        digests.insert(format!("run/{stem}.mcap"), mcap_digest(&mcap));
    }
    let text: String = digests.iter().map(|(k, v)| format!("{k}: {v}\n")).collect();
    failures.extend(check("run/mcap_digests.txt", &text));
    assert_all(failures);
}

#[test]
fn golden_batch() {
    let dir = tempfile::tempdir().unwrap();
    let batch = qcar_testkit::repo_path("scenarios/batch_hard_vs_soft.json");
    qcar_ok(
        dir.path(),
        &["batch", batch.to_str().unwrap(), "--out", "b"],
    );
    let mut failures = Vec::new();
    for name in ["results.json", "results.csv", "summary.md"] {
        let text = std::fs::read_to_string(dir.path().join("b").join(name)).unwrap();
        failures.extend(check(&format!("batch/{name}"), &text));
    }
    assert_all(failures);
}

#[test]
fn golden_rig() {
    let dir = tempfile::tempdir().unwrap();
    let timings = [
        "solve_time_median_s",
        "solve_time_min_s",
        "solve_time_max_s",
        "run_time_median_s",
        "run_time_min_s",
        "run_time_max_s",
        "solve_seconds_per_run",
        "solve_seconds_median",
    ];
    let mut failures = Vec::new();
    for (name, extra) in [
        ("sine_regularised", vec![]),
        ("sine_exact", vec!["--orifice-law", "exact"]),
    ] {
        let csv = format!("{name}.csv");
        let mut args = vec![
            "rig",
            "--amplitude",
            "0.05",
            "--frequency",
            "2",
            "--json",
            "--csv",
            &csv,
        ];
        args.extend(extra);
        let printed = qcar_ok(dir.path(), &args);
        let report = without_keys(&printed, &timings);
        failures.extend(check(&format!("rig/{name}.json"), &format!("{report}\n")));
        let digest = file_digest(&dir.path().join(&csv));
        failures.extend(check(
            &format!("rig/{name}.csv.digest"),
            &format!("{digest}\n"),
        ));
    }
    assert_all(failures);
}

#[test]
fn golden_paper() {
    let dir = tempfile::tempdir().unwrap();
    qcar_ok(dir.path(), &["paper", "--out", "p"]);
    let p = dir.path().join("p");
    let mut failures = Vec::new();
    let report = std::fs::read_to_string(p.join("report.json")).unwrap();
    failures.extend(check("paper/report.json", &report));
    let mut csvs: Vec<PathBuf> = std::fs::read_dir(&p)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|f| f.extension().is_some_and(|e| e == "csv"))
        .collect();
    csvs.sort();
    assert!(csvs.len() >= 5, "{csvs:?}");
    let text: String = csvs
        .iter()
        .map(|f| {
            format!(
                "{}: {}\n",
                f.file_name().unwrap().to_string_lossy(),
                file_digest(f)
            )
        })
        .collect();
    failures.extend(check("paper/csv_digests.txt", &text));
    assert_all(failures);
}

#[test]
fn without_keys_removes_members_by_text() {
    assert_eq!(
        without_keys(r#"{"a":1,"wall_s":0.25,"b":2}"#, &["wall_s"]),
        r#"{"a":1,"b":2}"#
    );
    assert_eq!(
        without_keys(r#"{"a":1,"wall_s":0.25}"#, &["wall_s"]),
        r#"{"a":1}"#
    );
    assert_eq!(without_keys(r#"{"wall_s":1e-3}"#, &["wall_s"]), "{}");
    assert!(largest_difference("[1.0, 2.0]", "[1.0, 2.5]").contains("1 of 2"));
}
