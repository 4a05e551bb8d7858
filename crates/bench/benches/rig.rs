//! The paper's rig case (a = 5 cm, f = 2 Hz, 4 cycles, 2000 samples per cycle, rtol 1e-6;
//! `damper::reference::paper_case`) with both orifice laws and the default method, and the
//! stiff reference problem of `damper::reference` through the integrator alone.

use criterion::{Criterion, criterion_group, criterion_main};
use damper::ode::{Ivp, SolverOptions, solve};
use damper::reference::{ProtheroRobinson, paper_case};
use damper::rig::run;
use damper::{OrificeLaw, TwinTube, TwinTubeParams};

fn rig(c: &mut Criterion) {
    let mut group = c.benchmark_group("rig_paper_case");
    group.sample_size(30);
    for (name, law) in [
        ("regularized", OrificeLaw::default()),
        ("exact", OrificeLaw::Exact),
    ] {
        let model = TwinTube::new(TwinTubeParams::paper(), law).expect("paper parameters");
        let settings = paper_case(4, 1e-6);
        group.bench_function(name, |b| {
            b.iter(|| run(&model, &settings, |_| {}).expect("the paper's case runs"))
        });
    }
    group.finish();
}

fn reference(c: &mut Criterion) {
    let mut group = c.benchmark_group("reference");
    let pr = ProtheroRobinson(1e5);
    let options = SolverOptions::default();
    group.bench_function("prothero_robinson_1e5", |b| {
        b.iter(|| {
            solve(
                &Ivp {
                    system: &pr,
                    t0: 0.0,
                    y0: &[1.0],
                    t_end: 1.0,
                    atol: &[1e-6],
                },
                (1..=100).map(|k| f64::from(k) * 0.01),
                &options,
                &mut |_, _| Ok(()),
            )
            .expect("the reference problem solves")
        })
    });
    group.finish();
}

criterion_group!(benches, rig, reference);
criterion_main!(benches);
