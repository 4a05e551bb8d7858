//! `qcar tune` on a real Slurm cluster: a small study run locally and run again through
//! `--ask`, a Slurm array job of `qcar batch --shard I/2`, `qcar merge` and `--tell` gives the
//! same evaluations and the same front bit for bit. Skipped (with the reason) where Slurm and
//! munge are not installed or we are not root; CI installs them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::util::{qcar_err, qcar_ok};

/// Generations of the study (so generation folders g0000 ..= g0002).
const GENERATIONS: u64 = 2;
/// Shards of each generation: the tasks of the array job.
const SHARDS: usize = 2;

fn cluster_sh(args: &[&Path]) -> Output {
    Command::new("bash")
        .arg(
            qcar_testkit::repo_path("tests/slurm/cluster.sh")
                .canonicalize()
                .unwrap(),
        )
        .args(args)
        .output()
        .expect("bash runs")
}

/// A running single-node cluster (`tests/slurm/cluster.sh`), stopped on drop so that a
/// failing assertion still stops the daemons.
struct Cluster {
    dir: PathBuf,
    conf: String,
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        let mut cluster = Cluster {
            dir: dir.to_path_buf(),
            conf: String::new(),
        };
        let out = cluster_sh(&[Path::new("start"), dir]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "cluster.sh start failed:\n{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let last = stdout.lines().last().unwrap_or_default();
        cluster.conf = last
            .strip_prefix("export SLURM_CONF=")
            .unwrap_or_else(|| panic!("cluster.sh start: last line `{last}`"))
            .to_string();
        assert!(Path::new(&cluster.conf).is_file(), "{}", cluster.conf);
        cluster
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let out = cluster_sh(&[Path::new("stop"), &self.dir]);
        if !out.status.success() {
            eprintln!(
                "cluster.sh stop {}: {}",
                self.dir.display(),
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
}

/// The study: two valve scales of the soft twin-tube on a 2 s speed bump and a short
/// EUSAMA rig, comfort against road holding, an EUSAMA constraint, `hard` as reference;
/// 8 candidates × 3 generations.
fn write_study(dir: &Path) {
    for d in ["hard.json", "soft.json"] {
        std::fs::copy(
            qcar_testkit::repo_path("scenarios/dampers")
                .canonicalize()
                .unwrap()
                .join(d),
            dir.join(d),
        )
        .unwrap();
    }
    let study = r#"{
      "name": "tune_slurm",
      "description": "A small study run locally and on Slurm (tests/tune_slurm.rs).",
      "base_damper": "soft.json",
      "variables": [
        {"name": "rebound_valve", "params": ["a_max_ab", "a_const_ab"], "mode": "scale",
         "min": 0.5, "max": 2},
        {"name": "base_valve", "params": ["a_max_bc", "a_const_bc"], "mode": "scale",
         "min": 0.5, "max": 2}
      ],
      "scenarios": [
        {"label": "bump", "scenario": {"vehicle": {"preset": "golden_car"},
          "road": {"type": "cosine_bump", "height_m": 0.07, "length_m": 3.0, "position_m": 5},
          "speed_m_s": 10, "duration_s": 2}},
        {"label": "eusama", "scenario": {"vehicle": {"preset": "golden_car"},
          "eusama": {"amplitude_m": 0.003, "f_start_hz": 25, "f_end_hz": 2, "duration_s": 4},
          "sample_rate_hz": 1000}}
      ],
      "objectives": [
        {"name": "comfort", "metric": "accel_wk_rms_m_s2", "scenarios": ["bump"]},
        {"name": "road_holding", "metric": "tyre_load_rms_ratio", "scenarios": ["bump"]}
      ],
      "constraints": [
        {"name": "eusama", "metric": "eusama_percent", "min": 20, "scenarios": ["eusama"]}
      ],
      "references": [{"label": "hard", "damper": "hard.json"}],
      "optimiser": {"population": 8, "generations": 2, "seed": 3}
    }"#;
    std::fs::write(dir.join("study.json"), study).unwrap();
}

/// `'text'` for bash.
fn quoted(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

/// Runs the batch of generation folder `gdir` as a Slurm array job of `SHARDS` tasks, each
/// `qcar batch --shard $SLURM_ARRAY_TASK_ID/SHARDS`, and checks that every task ran under
/// Slurm and wrote its shard.
fn run_array_job(cluster: &Cluster, dir: &Path, gdir: &Path) {
    let job = gdir.join("job.sh");
    std::fs::write(
        &job,
        format!(
            "#!/bin/bash\nset -eu\n\
             echo \"$SLURM_ARRAY_JOB_ID $SLURM_ARRAY_TASK_ID $SLURM_JOB_ID\" \
             > {gdir}/slurm-task-$SLURM_ARRAY_TASK_ID.txt\n\
             exec {qcar} batch {batch} --out {gdir} --shard $SLURM_ARRAY_TASK_ID/{SHARDS}\n",
            gdir = quoted(gdir),
            qcar = quoted(Path::new(env!("CARGO_BIN_EXE_qcar"))),
            batch = quoted(&gdir.join("batch.json")),
        ),
    )
    .unwrap();
    // `timeout`: a wedged cluster fails the test instead of hanging it (the guard cancels
    // the job)
    let out = Command::new("timeout")
        .arg("300")
        .arg("sbatch")
        .arg("--wait")
        .arg(format!("--array=0-{}", SHARDS - 1))
        .arg(format!("--output={}/job-%a.out", gdir.display()))
        .arg(&job)
        .env("SLURM_CONF", &cluster.conf)
        .current_dir(dir)
        .output()
        .expect("sbatch runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let job_outputs = || {
        (0..SHARDS)
            .map(|i| {
                let f = gdir.join(format!("job-{i}.out"));
                format!(
                    "----- {}\n{}",
                    f.display(),
                    std::fs::read_to_string(&f).unwrap_or_else(|e| e.to_string())
                )
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert!(
        out.status.success(),
        "sbatch --wait of {} failed ({}):\n{stdout}\n{}\n{}",
        job.display(),
        out.status,
        String::from_utf8_lossy(&out.stderr),
        job_outputs()
    );
    let job_id: u64 = stdout
        .trim()
        .strip_prefix("Submitted batch job ")
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("sbatch printed: {stdout}"));
    // `sbatch --wait` can return 0 when the job record was purged: check every task's files
    for i in 0..SHARDS {
        let shard = gdir.join(format!("results.shard-{i}-of-{SHARDS}.json"));
        assert!(
            shard.is_file(),
            "array task {i} of job {job_id} wrote no {}:\n{}",
            shard.display(),
            job_outputs()
        );
        let marker = gdir.join(format!("slurm-task-{i}.txt"));
        let text = std::fs::read_to_string(&marker)
            .unwrap_or_else(|e| panic!("{}: {e}\n{}", marker.display(), job_outputs()));
        let ids: Vec<u64> = text
            .split_whitespace()
            .map(|w| w.parse().unwrap_or_else(|_| panic!("{marker:?}: `{text}`")))
            .collect();
        assert_eq!(ids.len(), 3, "{marker:?}: `{text}`");
        assert_eq!(
            (ids[0], ids[1]),
            (job_id, i as u64),
            "{marker:?}: task {i} did not run in array job {job_id}: `{text}`"
        );
    }
}

/// The names of the entries of `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn assert_same_file(a: &Path, b: &Path) {
    let (ta, tb) = (std::fs::read(a), std::fs::read(b));
    let ta = ta.unwrap_or_else(|e| panic!("{}: {e}", a.display()));
    let tb = tb.unwrap_or_else(|e| panic!("{}: {e}", b.display()));
    assert!(
        ta == tb,
        "{} and {} differ:\n----- local\n{}\n----- cluster\n{}",
        a.display(),
        b.display(),
        String::from_utf8_lossy(&ta),
        String::from_utf8_lossy(&tb)
    );
}

/// The claim of `crates/qcar/src/tune/mod.rs`: the local run and the ask/tell run on a real
/// Slurm cluster (each generation an array job of two `qcar batch --shard` tasks, merged)
/// give the same `evaluations.csv`, `pareto.csv`, `pareto.json`, `summary.md`, Pareto
/// damper files, checkpoint and plots byte for byte, with a non-empty front; a finished
/// study refuses one more `--ask` (it is complete), and `--tell` of a generation already
/// told is refused.
#[test]
fn tune_on_slurm_gives_the_local_front_bit_for_bit() {
    let available = cluster_sh(&[Path::new("available")]);
    if !available.status.success() {
        eprintln!(
            "SKIP: tune on Slurm: {}; as root: apt-get install slurmctld slurmd slurm-client \
             munge",
            String::from_utf8_lossy(&available.stderr).trim()
        );
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().canonicalize().unwrap();
    write_study(&dir);

    qcar_ok(&dir, &["tune", "study.json", "--out", "local"]);

    {
        // dropped (the daemons stopped) before the temporary folder is removed
        let cluster = Cluster::start(&dir.join("slurm"));
        for g in 0..=GENERATIONS {
            let stdout = qcar_ok(&dir, &["tune", "study.json", "--out", "cluster", "--ask"]);
            assert!(
                stdout.contains(&format!("generation {g} of {GENERATIONS}:")),
                "{stdout}"
            );
            let gdir = dir.join("cluster/generations").join(format!("g{g:04}"));
            assert!(gdir.join("batch.json").is_file(), "{stdout}");
            run_array_job(&cluster, &dir, &gdir);
            qcar_ok(&dir, &["merge", gdir.to_str().unwrap()]);
            if g > 0 {
                // the generation before, told already, is not the one the study waits for
                let old = dir
                    .join("cluster/generations")
                    .join(format!("g{:04}", g - 1));
                let err = qcar_err(
                    &dir,
                    &[
                        "tune",
                        "study.json",
                        "--out",
                        "cluster",
                        "--tell",
                        old.to_str().unwrap(),
                    ],
                );
                assert!(
                    err.contains(&format!("the study waits for generation {g}")),
                    "{err}"
                );
            }
            let told = qcar_ok(
                &dir,
                &[
                    "tune",
                    "study.json",
                    "--out",
                    "cluster",
                    "--tell",
                    gdir.to_str().unwrap(),
                ],
            );
            assert!(
                told.contains(&format!("generation {g}/{GENERATIONS}:")),
                "{told}"
            );
        }
    }

    let (local, cluster) = (dir.join("local"), dir.join("cluster"));
    for f in ["evaluations.csv", "pareto.csv", "pareto.json", "summary.md"] {
        assert!(local.join(f).is_file(), "the local run wrote no {f}");
    }
    // every file of the local run, the checkpoint and the plots too; the cluster's folder
    // holds the generations' batches besides
    let files = names(&local);
    let mut cluster_files = names(&cluster);
    cluster_files.retain(|f| f != "generations");
    assert_eq!(files, cluster_files);
    for f in files.iter().filter(|f| *f != "pareto") {
        assert_same_file(&local.join(f), &cluster.join(f));
    }
    let pareto = names(&local.join("pareto"));
    assert!(!pareto.is_empty(), "an empty front");
    assert_eq!(pareto, names(&cluster.join("pareto")));
    for f in &pareto {
        assert_same_file(
            &local.join("pareto").join(f),
            &cluster.join("pareto").join(f),
        );
    }
    // the evaluations: base and hard, then 8 candidates per generation, one header
    let rows = std::fs::read_to_string(local.join("evaluations.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 1 + 2 + 8 * (GENERATIONS as usize + 1));
    let front = std::fs::read_to_string(local.join("pareto.csv")).unwrap();
    assert_eq!(front.lines().count(), 1 + pareto.len(), "{front}");

    let err = qcar_err(&dir, &["tune", "study.json", "--out", "cluster", "--ask"]);
    assert!(err.contains("is complete"), "{err}");
    let last = cluster
        .join("generations")
        .join(format!("g{GENERATIONS:04}"));
    let err = qcar_err(
        &dir,
        &[
            "tune",
            "study.json",
            "--out",
            "cluster",
            "--tell",
            last.to_str().unwrap(),
        ],
    );
    assert!(err.contains("is complete"), "{err}");
    // nothing was asked beyond the last generation
    assert_eq!(
        names(&cluster.join("generations")),
        (0..=GENERATIONS)
            .map(|g| format!("g{g:04}"))
            .collect::<Vec<_>>()
    );
}
