//! Joining the shard results of a batch (`qcar batch --shard I/N`, then `qcar merge`) into
//! the results of the whole batch.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};

use super::results::Results;

/// The shard result files among `inputs`: each folder contributes its
/// `results.shard-*-of-*.json` (sorted), each file itself.
pub fn shard_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(input)
                .with_context(|| format!("cannot read folder {}", input.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.starts_with("results.shard-") && n.ends_with(".json"))
                })
                .collect();
            if found.is_empty() {
                bail!(
                    "no shard results (results.shard-I-of-N.json) in {}",
                    input.display()
                );
            }
            found.sort();
            files.extend(found);
        } else {
            files.push(input.clone());
        }
    }
    Ok(files)
}

/// Reads the shard results in `files`.
pub fn read_shards(files: &[PathBuf]) -> Result<Vec<(PathBuf, Results)>> {
    let mut shards = Vec::new();
    for f in files {
        let text = crate::formats::input::read_json_text(f, "shard results")?;
        // straight from the text: a `Value` would sort the metric keys
        let r: Results =
            serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(&text))
                .map_err(|e| {
                    let path = e.path().to_string();
                    anyhow!("at `{path}`: {}", e.into_inner())
                })
                .with_context(|| format!("invalid shard results {}", f.display()))?;
        if let Some(s) = r.shard {
            s.validate()
                .map_err(|e| anyhow!("invalid shard results {}: at `shard`: {e}", f.display()))?;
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
        bail!("no shard results to merge");
    };
    let Some(count) = first.shard.map(|s| s.count) else {
        bail!(
            "{} holds the results of a whole batch, not of a shard",
            first_path.display()
        );
    };
    if let Some(s) = first.shard {
        // shards read by `read_shards` are checked; this guards the allocation below
        s.validate()
            .map_err(|e| anyhow!("{}: at `shard`: {e}", first_path.display()))?;
    }
    let mut seen = vec![None::<&Path>; count];
    let mut rows = Vec::new();
    for (path, r) in shards {
        let Some(s) = r.shard else {
            bail!(
                "{} holds the results of a whole batch, not of a shard",
                path.display()
            );
        };
        if r.batch != first.batch
            || r.cases_total != first.cases_total
            || r.columns != first.columns
            || s.count != count
        {
            bail!(
                "{} (batch `{}`, shard {}/{}, {} cases) does not belong with {} (batch `{}`, \
                 {count} shards, {} cases)",
                path.display(),
                r.batch,
                s.index,
                s.count,
                r.cases_total,
                first_path.display(),
                first.batch,
                first.cases_total
            );
        }
        s.validate()
            .map_err(|e| anyhow!("{}: at `shard`: {e}", path.display()))?;
        if let Some(prev) = seen[s.index] {
            bail!(
                "shard {}/{count} is given twice: {} and {}",
                s.index,
                prev.display(),
                path.display()
            );
        }
        seen[s.index] = Some(path);
        rows.extend(r.results.iter().cloned());
    }
    let missing: Vec<String> = (0..count)
        .filter(|&i| seen[i].is_none())
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        bail!(
            "shards {} of batch `{}` are missing (run `qcar batch FILE --shard I/{count}` for them)",
            missing.join(", "),
            first.batch
        );
    }
    rows.sort_by_key(|r| r.index);
    if rows.len() != first.cases_total || rows.iter().enumerate().any(|(i, r)| r.index != i) {
        bail!(
            "the shards of batch `{}` hold {} rows, not its {} cases once each",
            first.batch,
            rows.len(),
            first.cases_total
        );
    }
    Ok(Results {
        batch: first.batch.clone(),
        description: first.description.clone(),
        columns: first.columns.clone(),
        cases_total: first.cases_total,
        shard: None,
        results: rows,
    })
}
