//! A small batch: 8 cases of 1 s on ISO 8608 class C roads at 20 m/s (the MathWorks car with
//! the paper's twin-tube damper, eight road seeds), run by `qcar batch`'s `run_cases` on all
//! cores (or `RAYON_NUM_THREADS`). The whole batch is one iteration: parsing and validating
//! each case, synthesising its road, simulating and computing the metrics.

use std::path::Path;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use qcar::batch::{self, Case};

/// The batch file: a cross over eight road seeds.
fn batch_text(cases: usize) -> String {
    let seeds: Vec<String> = (0..cases).map(|i| i.to_string()).collect();
    format!(
        r#"{{
  "name": "bench_batch",
  "base": {{
    "name": "iso_c_1s",
    "vehicle": {{ "preset": "mathworks" }},
    "damper": {{ "model": "twin_tube" }},
    "road": {{ "type": "iso8608", "class": "C", "length_m": 30, "seed": 0 }},
    "speed_m_s": 20,
    "duration_s": 1
  }},
  "mode": "cross",
  "variants": [ {{ "path": "road.seed", "values": [{}] }} ]
}}"#,
        seeds.join(", ")
    )
}

fn small_batch(c: &mut Criterion) {
    let b = batch::parse(&qcar_core::Env::default(), &batch_text(8), Path::new("."))
        .expect("valid batch");
    let cases: Vec<&Case> = b.cases.iter().collect();
    let mut group = c.benchmark_group("batch");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(4));
    group.bench_function(
        format!("8_cases_iso_c_1s_{}_threads", rayon::current_num_threads()),
        |bencher| {
            bencher.iter(|| {
                let results = batch::run_cases(&qcar_core::Env::default(), &cases, None, &|| {});
                assert!(results.iter().all(Result::is_ok));
                results
            })
        },
    );
    group.finish();
}

criterion_group!(benches, small_batch);
criterion_main!(benches);
