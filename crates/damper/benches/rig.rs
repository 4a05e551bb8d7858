//! The paper's rig case (a = 5 cm, f = 2 Hz, 4 cycles, 2000 samples per cycle, rtol 1e-6)
//! with both orifice laws and the default BDF method.

use criterion::{Criterion, criterion_group, criterion_main};
use damper::rig::{RigSettings, run};
use damper::{OrificeLaw, TwinTube, TwinTubeParams};

fn rig(c: &mut Criterion) {
    let mut group = c.benchmark_group("rig_paper_case");
    group.sample_size(30);
    for (name, law) in [
        ("regularized", OrificeLaw::default()),
        ("exact", OrificeLaw::Exact),
    ] {
        let model = TwinTube::new(TwinTubeParams::paper(), law).expect("paper parameters");
        let settings = RigSettings::sine(0.05, 2.0, 4);
        group.bench_function(name, |b| {
            b.iter(|| run(&model, &settings, |_| {}).expect("the paper's case runs"))
        });
    }
    group.finish();
}

criterion_group!(benches, rig);
criterion_main!(benches);
