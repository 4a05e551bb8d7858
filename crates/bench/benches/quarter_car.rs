//! The quarter car: the 7-state car (4 mechanical states, the twin-tube damper's 3
//! pressures) on 10 s of ISO 8608 class C road at 20 m/s (`scenarios/iso_c_20ms.json`'s
//! setup: MathWorks car, the paper's damper, 1 kHz samples, BDF at rtol 1e-6), and with the
//! `rapier` feature the obstacle path on `scenarios/kerb_strike.json`'s setup (8 cm kerb at
//! 5 m/s, Hrovat car, the hard tuning, 1 ms physics step, 2 s).

use criterion::{Criterion, criterion_group, criterion_main};
use damper::ode::SolverOptions;
use damper::{OrificeLaw, TwinTube, TwinTubeParams};
use std::time::Duration;
use vehicle::road::RoadSpec;
use vehicle::road::iso8608::{Iso8608Class, Iso8608Spec};
use vehicle::{FnSink, Input, Preset, QuarterCar, SimSettings, simulate};

fn iso_c(c: &mut Criterion) {
    let damper =
        TwinTube::new(TwinTubeParams::paper(), OrificeLaw::default()).expect("paper parameters");
    let spec = Iso8608Spec {
        seed: 1,
        ..Iso8608Spec::new(Iso8608Class::C, 220.0)
    };
    let input = Input::Road {
        road: RoadSpec::Iso8608(spec).build().expect("valid road").into(),
        speed_m_s: 20.0,
        start_m: 0.0,
    };
    let car = QuarterCar::new(Preset::Mathworks.params(), &damper, &input).expect("valid car");
    let settings = SimSettings {
        duration_s: 10.0,
        sample_rate_hz: 1000.0,
        solver: SolverOptions::default(),
    };
    let mut group = c.benchmark_group("quarter_car");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(4));
    group.bench_function("iso_c_20ms_10s_twin_tube", |b| {
        b.iter(|| {
            simulate(&car, &settings, &mut FnSink::new(|_| Ok(()))).expect("the run succeeds")
        })
    });
    group.finish();
}

fn kerb(c: &mut Criterion) {
    use vehicle::obstacle::{Course, ObstacleSettings, ObstacleSpec, simulate_obstacles};
    // scenarios/dampers/hard.json over the paper's parameters
    let hard = TwinTubeParams {
        a_max_ab: 5.0e-6,
        a_max_ba: 4.0e-5,
        a_max_bc: 3.0e-6,
        a_max_cb: 4.0e-5,
        pk: 3.0e5,
        ..TwinTubeParams::paper()
    };
    let damper = TwinTube::new(hard, OrificeLaw::default()).expect("hard tuning");
    let course = Course::new(
        20.0,
        vec![ObstacleSpec::KerbUp {
            position_m: 3.0,
            height_m: 0.08,
        }],
    );
    let settings = ObstacleSettings::new(2.0);
    let params = Preset::Hrovat.params();
    let mut group = c.benchmark_group("quarter_car");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(3));
    group.bench_function("kerb_strike_rapier_2s", |b| {
        b.iter(|| {
            simulate_obstacles(
                &params,
                &damper,
                &course,
                5.0,
                &settings,
                &mut FnSink::new(|_| Ok(())),
            )
            .expect("the run succeeds")
        })
    });
    group.finish();
}

criterion_group!(benches, iso_c, kerb);
criterion_main!(benches);
