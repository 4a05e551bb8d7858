//! The linear quarter car (MathWorks preset, c = 1000 N s/m, c_t = 50 N s/m) on a 1 mm sine
//! road at 20 m/s: simulated body and wheel amplitude ratios against the analytic frequency
//! response, at frequencies around both resonances.
//!
//! `cargo run --release -p qcar-vehicle --example transmissibility`
use damper::Linear;
use damper::ode::SolverOptions;
use vehicle::road::RoadSpec;
use vehicle::{Input, Preset, QuarterCar, SimSettings, simulate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut p = Preset::Mathworks.params();
    p.tyre_damping_n_s_m = 50.0;
    let c = 1000.0;
    let damper = Linear::new(c)?;
    let (amp, speed) = (1e-3, 20.0);
    println!(
        "| f [Hz] | body sim | body analytic | error | wheel sim | wheel analytic | error | steps |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for f in [0.5_f64, 1.0, 1.12, 2.0, 5.0, 8.0, 9.3, 11.0, 15.0] {
        let input = Input::Road {
            road: RoadSpec::Sine {
                amplitude_m: amp,
                wavelength_m: speed / f,
            }
            .build()?
            .into(),
            speed_m_s: speed,
            start_m: 0.0,
        };
        let car = QuarterCar::new(p.clone(), &damper, &input)?;
        let rate = 400.0 * f.max(1.0);
        let duration = 14.0_f64.max(40.0 / f).ceil();
        let settings = SimSettings {
            duration_s: duration,
            sample_rate_hz: rate,
            solver: SolverOptions::with_rtol(1e-9),
        };
        let t0 = duration - (4.0 * f).ceil() / f;
        let (mut bs, mut bc, mut ws, mut wc, mut n) = (0.0, 0.0, 0.0, 0.0, 0usize);
        let last = settings.n_samples() - 1;
        let mut k = 0u64;
        let stats = simulate(
            &car,
            &settings,
            &mut vehicle::FnSink::new(|s| {
                if s.t >= t0 - 1e-9 && k < last {
                    let ph = std::f64::consts::TAU * f * s.t;
                    bs += s.body_z_m * ph.sin();
                    bc += s.body_z_m * ph.cos();
                    ws += s.wheel_z_m * ph.sin();
                    wc += s.wheel_z_m * ph.cos();
                    n += 1;
                }
                k += 1;
                Ok(())
            }),
        )?;
        let body = 2.0 * bs.hypot(bc) / n as f64 / amp;
        let wheel = 2.0 * ws.hypot(wc) / n as f64 / amp;
        let (hb, hw) = analytic(&p, c, f);
        println!(
            "| {f} | {body:.5} | {hb:.5} | {:+.2e} | {wheel:.5} | {hw:.5} | {:+.2e} | {} |",
            body / hb - 1.0,
            wheel / hw - 1.0,
            stats.steps
        );
    }
    Ok(())
}

/// |Z_s/Z_r| and |Z_u/Z_r| of the linear two-mass model (`vehicle::linear`).
fn analytic(p: &vehicle::QuarterCarParams, c: f64, f: f64) -> (f64, f64) {
    let r = vehicle::linear::response(p, c, std::f64::consts::TAU * f);
    (r.body.abs(), r.wheel.abs())
}
