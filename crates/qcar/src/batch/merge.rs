//! Joining the shard results of a batch (`qcar batch --shard I/N`, then `qcar merge`) into
//! the results of the whole batch.

use std::path::{Path, PathBuf};

use qcar_core::formats::files::Files;

use super::results::Results;

pub use super::merge_error::{MergeError, Mismatch};

type Result<T> = std::result::Result<T, MergeError>;

/// The shard result files among `inputs`: each folder contributes its
/// `results.shard-*-of-*.json` (sorted), each file itself.
pub fn shard_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(input)
                .map_err(|cause| MergeError::ReadFolder {
                    dir: input.clone(),
                    cause,
                })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.starts_with("results.shard-") && n.ends_with(".json"))
                })
                .collect();
            if found.is_empty() {
                return Err(MergeError::NoShards { dir: input.clone() });
            }
            found.sort();
            files.extend(found);
        } else {
            files.push(input.clone());
        }
    }
    Ok(files)
}

/// Reads the shard results in `paths` through `files`.
pub fn read_shards(files: &Files, paths: &[PathBuf]) -> Result<Vec<(PathBuf, Results)>> {
    let mut shards = Vec::new();
    for f in paths {
        let text = qcar_core::formats::input::read_json_text(files, f, "shard results")?;
        qcar_core::formats::json::check(&text).map_err(|cause| MergeError::Json {
            file: f.clone(),
            cause: Box::new(cause),
        })?;
        // straight from the text: a `Value` would sort the metric keys
        let r: Results =
            serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(&text))
                .map_err(|e| MergeError::Field {
                    file: f.clone(),
                    at: e.path().to_string(),
                    cause: e.into_inner(),
                })?;
        if let Some(s) = r.shard {
            s.validate().map_err(|cause| MergeError::Shard {
                file: f.clone(),
                cause,
            })?;
        }
        // the names and labels are printed and written as they are: printable text only
        let unprintable = |cause| MergeError::Unprintable {
            file: f.clone(),
            cause: Box::new(cause),
        };
        let printable = qcar_core::formats::file_name::check_printable;
        // (the description is free text, as the batch file has it)
        printable("batch", &r.batch).map_err(unprintable)?;
        for (i, c) in r.columns.iter().enumerate() {
            printable(&format!("columns[{i}]"), c).map_err(unprintable)?;
        }
        for (i, row) in r.results.iter().enumerate() {
            let texts = [
                ("case", &row.case),
                ("label", &row.label),
                ("group", &row.group),
                ("variant", &row.variant),
            ];
            for (field, text) in texts.into_iter().chain(
                row.params
                    .0
                    .iter()
                    .flat_map(|(k, v)| [("params", k), ("params", v)]),
            ) {
                printable(&format!("results[{i}].{field}"), text).map_err(unprintable)?;
            }
        }
        // a run's numbers, where they have a sign, are what a run can give
        for (i, row) in r.results.iter().enumerate() {
            if let Some(m) = &row.metrics
                && let Err((metric, value)) = qcar_core::metrics::keys::check_physical(m)
            {
                return Err(MergeError::Impossible {
                    file: f.clone(),
                    row: i,
                    key: metric.key(),
                    value,
                });
            }
        }
        // every case the batch wrote has its metrics, its error, or both
        if let Some(i) = r
            .results
            .iter()
            .position(|row| row.metrics.is_none() && row.error.is_none())
        {
            return Err(MergeError::EmptyRow {
                file: f.clone(),
                row: i,
            });
        }
        shards.push((f.clone(), r));
    }
    Ok(shards)
}

/// The output folder of `qcar merge` without `--out`: the first input if it is a folder,
/// else the folder of the first file.
pub fn default_out(inputs: &[PathBuf]) -> PathBuf {
    let first = &inputs[0];
    if first.is_dir() {
        first.clone()
    } else {
        first.parent().unwrap_or(Path::new(".")).to_path_buf()
    }
}

/// Joins shard results into the results of the whole batch, checking that every shard is
/// there once and that all belong to the same batch.
pub fn merge_results(shards: &[(PathBuf, Results)]) -> Result<Results> {
    let Some((first_path, first)) = shards.first() else {
        return Err(MergeError::NothingToMerge);
    };
    let Some(count) = first.shard.map(|s| s.count) else {
        return Err(MergeError::WholeBatch {
            file: first_path.clone(),
        });
    };
    if let Some(s) = first.shard {
        // shards read by `read_shards` are checked; this guards the allocation below
        s.validate().map_err(|cause| MergeError::ShardOutOfRange {
            file: first_path.clone(),
            cause,
        })?;
    }
    let mut seen = vec![None::<&Path>; count];
    let mut rows = Vec::new();
    for (path, r) in shards {
        let Some(s) = r.shard else {
            return Err(MergeError::WholeBatch { file: path.clone() });
        };
        let mismatch = || {
            Box::new(Mismatch {
                file: path.clone(),
                batch: r.batch.clone(),
                index: s.index,
                count: s.count,
                cases: r.cases_total,
                digest: r.cases_digest.clone(),
                first: first_path.clone(),
                first_batch: first.batch.clone(),
                first_count: count,
                first_cases: first.cases_total,
                first_digest: first.cases_digest.clone(),
            })
        };
        if r.batch != first.batch
            || r.cases_total != first.cases_total
            || r.columns != first.columns
            || s.count != count
        {
            return Err(MergeError::OtherBatch(mismatch()));
        }
        s.validate().map_err(|cause| MergeError::ShardOutOfRange {
            file: path.clone(),
            cause,
        })?;
        if r.cases_digest != first.cases_digest {
            return Err(MergeError::OtherCases(mismatch()));
        }
        if let Some(prev) = seen[s.index] {
            return Err(MergeError::Twice {
                index: s.index,
                count,
                first: prev.to_path_buf(),
                second: path.clone(),
            });
        }
        seen[s.index] = Some(path);
        rows.extend(r.results.iter().cloned());
    }
    let missing: Vec<usize> = (0..count).filter(|&i| seen[i].is_none()).collect();
    if !missing.is_empty() {
        return Err(MergeError::Missing {
            missing,
            count,
            batch: first.batch.clone(),
        });
    }
    rows.sort_by_key(|r| r.index);
    if rows.len() != first.cases_total || rows.iter().enumerate().any(|(i, r)| r.index != i) {
        return Err(MergeError::RowCount {
            batch: first.batch.clone(),
            rows: rows.len(),
            cases: first.cases_total,
        });
    }
    let mut by_name = std::collections::HashMap::new();
    for r in &rows {
        let key = qcar_core::formats::file_name::collision_key(&r.case);
        if let Some(first_row) = by_name.insert(key, r.index) {
            return Err(MergeError::DuplicateCase {
                batch: first.batch.clone(),
                case: r.case.clone(),
                first: first_row,
                second: r.index,
            });
        }
    }
    Ok(Results {
        batch: first.batch.clone(),
        description: first.description.clone(),
        columns: first.columns.clone(),
        cases_total: first.cases_total,
        shard: None,
        cases_digest: None,
        results: rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::results::{Ordered, Row};
    use crate::batch::spec::Shard;
    use proptest::prelude::*;
    use qcar_core::formats::atomic;
    use qcar_core::session::Outcome;

    /// Numbers whose shortest round-trip form needs all 17 significant digits (or is at an
    /// edge of the range), where a parser one ulp off changes the text written again.
    fn awkward() -> Vec<f64> {
        let next = |v: f64| f64::from_bits(v.to_bits() + 1);
        vec![
            1.078819622819383e-11,
            next(1.078819622819383e-11),
            next(next(1.078819622819383e-11)),
            0.1 + 0.2,
            1.9905267977484862,
            -0.0012974961804138945,
            9007199254740993.0,
            2.2250738585072014e-308,
            5e-324,
            f64::MAX,
            -f64::MIN_POSITIVE,
            next(1.0),
        ]
    }

    /// A batch of `n` rows whose metrics take the values `v` (cycled), as one whole run.
    fn whole(v: &[f64], n: usize) -> Results {
        let mut rows = Vec::new();
        for i in 0..n {
            let mut m: Outcome = Outcome::example();
            let mut k = i;
            let mut take = || {
                k += 1;
                v[k % v.len()]
            };
            // an RMS and a dose are never negative (`merge` refuses one below zero): their
            // magnitudes; the signed values go into the metrics that have a sign
            m.comfort.accel_rms_m_s2 = take().abs();
            m.comfort.vdv_m_s1_75 = take().abs();
            m.road_holding.travel_mean_m = take();
            m.road_holding.damper_energy_j = take();
            m.road_holding.pressure_min_pa = Some(take());
            // the plotted pair stays in a range a chart can show
            m.comfort.accel_wk_rms_m_s2 = 1.078819622819383 + i as f64 * 1e-15;
            m.road_holding.tyre_load_rms_ratio = 0.30000000000000004 + i as f64 * 1e-16;
            m.warning = (i == 1).then(|| "cavitation".into());
            rows.push(Row {
                index: i,
                case: format!("c{i}"),
                label: format!("c {i}"),
                group: String::new(),
                variant: format!("c{i}"),
                params: Ordered(vec![("damper.c_n_s_m".into(), format!("{}", take()))]),
                error: None,
                metrics: Some(m),
            });
        }
        Results {
            batch: "b".into(),
            description: String::new(),
            columns: vec!["damper.c_n_s_m".into()],
            cases_total: n,
            shard: None,
            cases_digest: None,
            results: rows,
        }
    }

    /// Writes `res` as `count` shard files into `dir` (as `qcar batch --shard` does) and
    /// merges them back (as `qcar merge` does).
    fn through_shards(res: &Results, count: usize, dir: &Path) -> Results {
        for index in 0..count {
            let s = Shard { index, count };
            let shard = Results {
                shard: Some(s),
                cases_digest: Some("fnv1a64:0000000000000001".into()),
                results: (res.results.iter())
                    .filter(|r| r.index % count == index)
                    .cloned()
                    .collect(),
                ..res.clone()
            };
            let path = dir.join(crate::batch::results::shard_file_name(s));
            atomic::write_json(&Files::new(), &path, &shard).unwrap();
        }
        let paths = shard_files(&[dir.to_path_buf()]).unwrap();
        merge_results(&read_shards(&Files::new(), &paths).unwrap()).unwrap()
    }

    /// Shard `index` of `count` of `res`, as `qcar batch --shard` writes it.
    fn shard(res: &Results, index: usize, count: usize) -> Results {
        Results {
            shard: Some(Shard { index, count }),
            results: (res.results.iter())
                .filter(|r| r.index % count == index)
                .cloned()
                .collect(),
            ..res.clone()
        }
    }

    #[test]
    fn shards_that_do_not_make_the_batch_are_refused_by_kind() {
        let res = whole(&[1.0, 2.0], 6);
        let p = |s: &str| PathBuf::from(s);
        assert!(matches!(
            merge_results(&[]),
            Err(MergeError::NothingToMerge)
        ));
        assert!(matches!(
            merge_results(&[(p("w.json"), res.clone())]),
            Err(MergeError::WholeBatch { file }) if file == p("w.json")
        ));
        let s0 = (p("s0.json"), shard(&res, 0, 3));
        match merge_results(&[s0.clone(), s0.clone()]) {
            Err(MergeError::Twice {
                index: 0, count: 3, ..
            }) => {}
            other => panic!("expected shard 0 twice, got {other:?}"),
        }
        let e = merge_results(std::slice::from_ref(&s0)).unwrap_err();
        assert!(
            matches!(&e, MergeError::Missing { missing, count: 3, .. } if missing == &[1, 2]),
            "{e:?}"
        );
        assert!(
            e.to_string()
                .starts_with("shards 1/3, 2/3 of batch `b` are missing"),
            "{e}"
        );
        let mut other = shard(&res, 1, 3);
        other.batch = "other".into();
        assert!(matches!(
            merge_results(&[s0.clone(), (p("o.json"), other)]),
            Err(MergeError::OtherBatch(m)) if m.index == 1 && m.first_count == 3
        ));
        // every shard there: the merge is the whole batch
        let all: Vec<_> = (0..3)
            .map(|i| (p(&format!("s{i}.json")), shard(&res, i, 3)))
            .collect();
        assert_eq!(merge_results(&all).unwrap().results, res.results);
    }

    #[test]
    fn merged_shards_write_the_bytes_of_the_whole_batch() {
        let res = whole(&awkward(), 5);
        let dir = tempfile::tempdir().unwrap();
        let (shards, a, b) = (
            dir.path().join("s"),
            dir.path().join("a"),
            dir.path().join("b"),
        );
        for d in [&shards, &a, &b] {
            std::fs::create_dir(d).unwrap();
        }
        let merged = through_shards(&res, 2, &shards);
        assert_eq!(merged, res);
        crate::batch::write_outputs(&Files::new(), &a, &res).unwrap();
        crate::batch::write_outputs(&Files::new(), &b, &merged).unwrap();
        for f in [
            "results.json",
            "results.csv",
            "summary.md",
            "tradeoff.svg",
            "tradeoff.png",
        ] {
            let (x, y) = (
                std::fs::read(a.join(f)).unwrap(),
                std::fs::read(b.join(f)).unwrap(),
            );
            assert!(x == y, "{f} differs after shard → merge");
        }
        let json = std::fs::read_to_string(a.join("results.json")).unwrap();
        assert!(
            json.contains("0.30000000000000004"),
            "17 digits are written"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn any_finite_metric_survives_shard_and_merge(
            bits in proptest::collection::vec(any::<u64>(), 8),
        ) {
            let v: Vec<f64> = bits
                .iter()
                .map(|b| f64::from_bits(*b))
                .map(|x| if x.is_finite() { x } else { 1.0 })
                .collect();
            let res = whole(&v, 3);
            let dir = tempfile::tempdir().unwrap();
            let merged = through_shards(&res, 3, dir.path());
            prop_assert_eq!(
                serde_json::to_string_pretty(&merged).unwrap(),
                serde_json::to_string_pretty(&res).unwrap()
            );
        }
    }
}
