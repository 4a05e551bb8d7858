//! The linear quarter car (MathWorks preset, c = 1000 N s/m, c_t = 50 N s/m) on a 1 mm sine
//! road at 20 m/s: simulated body and wheel amplitude ratios against the analytic frequency
//! response, at frequencies around both resonances.
//!
//! `cargo run --release -p qcar-vehicle --example transmissibility`
use damper::Linear;
use damper::integrator::SolverOptions;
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
            .build()?,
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
        let stats = simulate(&car, &settings, |s| {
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
        })?;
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

/// |Z_s/Z_r| and |Z_u/Z_r| of the linear two-mass model.
fn analytic(p: &vehicle::QuarterCarParams, c: f64, f: f64) -> (f64, f64) {
    let w = std::f64::consts::TAU * f;
    let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let abs = |a: (f64, f64)| a.0.hypot(a.1);
    let susp = (p.spring_rate_n_m, c * w);
    let tyre = (p.tyre_stiffness_n_m, p.tyre_damping_n_s_m * w);
    let a11 = (susp.0 - p.sprung_mass_kg * w * w, susp.1);
    let a22 = (
        susp.0 + tyre.0 - p.unsprung_mass_kg * w * w,
        susp.1 + tyre.1,
    );
    let d1 = mul(a11, a22);
    let d2 = mul(susp, susp);
    let det = (d1.0 - d2.0, d1.1 - d2.1);
    (
        abs(mul(susp, tyre)) / abs(det),
        abs(mul(a11, tyre)) / abs(det),
    )
}
