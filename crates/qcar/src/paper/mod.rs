//! The paper (`qcar paper`): Figs. 2a, 2b, 3, 4a and 4b of Ferdek & Łuczko (2012) as plots
//! and CSV, and a report that checks each of the paper's claims with a number from the
//! simulation.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use damper::rig::{self, RigSample, RigSettings, RigSummary};
use damper::{Cancel, OrificeLaw, TwinTube, TwinTubeParams};

use qcar_core::Env;
use qcar_core::formats::atomic;

pub mod claims;
pub mod figures;
pub mod measures;
pub mod report;

pub use claims::{Claim, claims};
pub use measures::{BranchShape, FvCurve, branch_shape, crossings, fv_curve, harmonic_distortion};

/// Cycles simulated per case; the last one is the steady state.
pub const CYCLES: u32 = 4;

/// One simulated case: its steady-state cycle and summary.
#[derive(Debug, Clone)]
pub struct Case {
    /// Legend label.
    pub label: String,
    /// The varied parameter's value, in the CSV's `param` column.
    pub param: f64,
    /// Amplitude [m].
    pub amplitude: f64,
    /// Frequency [Hz].
    pub frequency: f64,
    /// Samples of the last cycle, the first and last at the same phase.
    pub cycle: Vec<RigSample>,
    /// Summary over the last cycle.
    pub summary: RigSummary,
}

/// How the paper's cases are simulated: the orifice law, the tolerance, and the flag that
/// stops them (a signal).
#[derive(Debug, Clone, Default)]
pub struct PaperRun {
    /// The orifice law of every case (validated by [`generate`]).
    pub law: OrificeLaw,
    /// Relative tolerance of the integrator [–].
    pub rtol: f64,
    /// Stops a running case within one integration step.
    pub cancel: Cancel,
}

impl PaperRun {
    /// Cases with `law` at `rtol`, never stopped.
    pub fn new(law: OrificeLaw, rtol: f64) -> Self {
        Self {
            law,
            rtol,
            cancel: Cancel::never(),
        }
    }

    /// Runs the paper's case `amplitude` [m], `frequency` [Hz] with `params`; keeps the last
    /// cycle.
    pub fn case(
        &self,
        label: String,
        param: f64,
        params: TwinTubeParams,
        amplitude: f64,
        frequency: f64,
    ) -> Result<Case> {
        let model = TwinTube::new(params, self.law)?;
        let mut settings = RigSettings::sine(amplitude, frequency, CYCLES);
        settings.solver.rtol = self.rtol;
        settings.solver.cancel = self.cancel.clone();
        let start = settings.window_start - 1e-9 * settings.sample_dt;
        let mut cycle = Vec::new();
        let summary = rig::run(&model, &settings, |s| {
            if s.t >= start {
                cycle.push(s.clone());
            }
        })
        .map_err(|e| Error::PaperCase {
            case: label.clone(),
            cause: Box::new(e.into()),
        })?;
        Ok(Case {
            label,
            param,
            amplitude,
            frequency,
            cycle,
            summary,
        })
    }
}

/// The five figures' cases.
pub struct Figures {
    /// Fig. 2a: f = 2 Hz, a = 1…5 cm, pk = 2 bar.
    pub fig2a: Vec<Case>,
    /// Fig. 2b: a = 2 cm, f = 1…5 Hz, pk = 2 bar (the same ωa values as Fig. 2a).
    pub fig2b: Vec<Case>,
    /// Fig. 3 and the base case: a = 5 cm, f = 2 Hz, pk = 2 bar.
    pub fig3: Case,
    /// Fig. 4a: a = 5 cm, f = 2 Hz, δ0 = 0.1, pk = 0, 1, 2, 4 bar.
    pub fig4a: Vec<Case>,
    /// Fig. 4b: a = 5 cm, f = 2 Hz, pk = 2 bar, δ0 = 0.05, 0.1, 0.2, 0.3.
    pub fig4b: Vec<Case>,
}

/// Amplitudes of Fig. 2a [m].
pub const FIG2A_AMPLITUDES: [f64; 5] = [0.01, 0.02, 0.03, 0.04, 0.05];
/// Frequencies of Fig. 2b [Hz].
pub const FIG2B_FREQUENCIES: [f64; 5] = [1.0, 2.0, 3.0, 4.0, 5.0];
/// Critical pressures of Fig. 4a [Pa].
pub const FIG4A_PK: [f64; 4] = [0.0, 1e5, 2e5, 4e5];
/// Leakage fractions of Fig. 4b [–].
pub const FIG4B_DELTA0: [f64; 4] = [0.05, 0.1, 0.2, 0.3];

/// Simulates every case of the five figures as `run` says.
pub fn simulate(run: &PaperRun) -> Result<Figures> {
    let paper = TwinTubeParams::paper;
    let mut fig2a = Vec::new();
    for a in FIG2A_AMPLITUDES {
        let label = format!("a = {:.0} cm", a * 100.0);
        fig2a.push(run.case(label, a, paper(), a, 2.0)?);
    }
    let mut fig2b = Vec::new();
    for f in FIG2B_FREQUENCIES {
        fig2b.push(run.case(format!("f = {f} Hz"), f, paper(), 0.02, f)?);
    }
    let fig3 = run.case("a = 5 cm, f = 2 Hz".into(), 0.0, paper(), 0.05, 2.0)?;
    let mut fig4a = Vec::new();
    for pk in FIG4A_PK {
        let p = TwinTubeParams { pk, ..paper() };
        fig4a.push(run.case(format!("pk = {} bar", pk / 1e5), pk, p, 0.05, 2.0)?);
    }
    let mut fig4b = Vec::new();
    for delta0 in FIG4B_DELTA0 {
        let p = TwinTubeParams { delta0, ..paper() };
        fig4b.push(run.case(format!("δ0 = {delta0}"), delta0, p, 0.05, 2.0)?);
    }
    Ok(Figures {
        fig2a,
        fig2b,
        fig3,
        fig4a,
        fig4b,
    })
}

/// What [`generate`] wrote.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The claims report, as written to `report.md`.
    pub report: String,
    /// The files written: the figures (SVG, PNG, CSV), then `report.md`.
    pub files: Vec<PathBuf>,
}

/// Simulates every case with `law` (validated) and `rtol`, stopped by `env.cancel`, and
/// writes the figures, `report.md` and `report.json` (the claims) to `out`, which is created
/// if missing.
pub fn generate(env: &Env, out: &Path, law: OrificeLaw, rtol: f64) -> Result<Generated> {
    std::fs::create_dir_all(out).map_err(|e| Error::io("create output folder", out, e))?;
    law.validate()?;
    let start = std::time::Instant::now();
    let figs = simulate(&PaperRun {
        law,
        rtol,
        cancel: env.cancel.clone(),
    })?;
    let elapsed = start.elapsed().as_secs_f64();
    let mut files = figures::write_all(&env.files, out, &figs)?;
    let claims = claims(&figs);
    let report = report::report_markdown(&figs, &claims, law, rtol, elapsed);
    let md = out.join("report.md");
    atomic::write_text(&env.files, &md, &report)?;
    atomic::write_json(&env.files, &out.join("report.json"), &claims)?;
    files.push(md);
    Ok(Generated { report, files })
}
