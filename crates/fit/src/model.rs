//! The fit's model of the data: a twin-tube parameter set (the starting damper with the free
//! parameters set) simulated on the rig for every data set, and the weighted residuals
//! `w (F_model − F_measured)`.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};
use damper::error::SimError;
use damper::ode::SolverOptions;
use damper::rig::{self, RigSettings};
use damper::{CAVITATION_PA, Cancel, Damper, OrificeLaw, TwinTube, TwinTubeParams};
use rayon::prelude::*;

use crate::data::{DataSet, PeakData, RunData};
use crate::spec::{FreeParam, GasForce};

/// What the model predicts for one data set.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Predicted values in residual order [N] (forces of a run; rebound and compression
    /// peak of each row of a table).
    pub values: Vec<f64>,
    /// Lowest chamber pressure at the run's points or over the table's analysed cycles [Pa,
    /// absolute].
    pub p_min: f64,
}

/// The parameters, model and data of a fit.
pub struct Model {
    /// The starting damper; the parameters that are not free keep its values.
    pub base: TwinTubeParams,
    /// The free parameters.
    pub free: Vec<FreeParam>,
    /// Orifice law.
    pub law: OrificeLaw,
    /// Relative tolerance of the rig's integrator.
    pub rtol: f64,
    /// Warm-up cycles of a peak-table row.
    pub warmup: u32,
    /// The interruption flag handed to every solve.
    pub cancel: Cancel,
    /// Rig simulations run so far.
    pub simulations: AtomicU64,
}

impl Model {
    /// The parameter set with the free parameters at `values` (SI), `delta2 = 1 − delta1`
    /// (or the reverse) when one of them is free.
    pub fn params(&self, values: &[f64]) -> TwinTubeParams {
        let mut p = self.base.clone();
        for (f, &v) in self.free.iter().zip(values) {
            p.set(&f.name, v);
            match f.name.as_str() {
                "delta1" => p.delta2 = 1.0 - v,
                "delta2" => p.delta1 = 1.0 - v,
                _ => {}
            }
        }
        p
    }

    /// The starting values of the free parameters.
    pub fn start(&self) -> Vec<f64> {
        self.free
            .iter()
            .map(|f| self.base.get(&f.name).unwrap_or(f64::NAN))
            .collect()
    }

    /// The twin-tube of `values`, validated.
    pub fn damper(&self, values: &[f64]) -> Result<TwinTube> {
        Ok(TwinTube::new(self.params(values), self.law)?)
    }

    fn solver(&self, duration: f64) -> SolverOptions {
        SolverOptions {
            rtol: self.rtol,
            max_steps: rig::step_budget(duration),
            cancel: self.cancel.clone(),
            ..SolverOptions::default()
        }
    }

    /// The predictions of `values` for every set of `data`, in parallel, in data order.
    pub fn predict(&self, values: &[f64], data: &[DataSet]) -> Result<Vec<Prediction>> {
        let damper = self.damper(values)?;
        data.par_iter()
            .map(|set| match set {
                DataSet::Run(r) => self.predict_run(&damper, r),
                DataSet::Peaks(p) => self.predict_peaks(&damper, p),
            })
            .collect()
    }

    /// The weighted residuals of `values` over `data`, in data order.
    pub fn residuals(&self, values: &[f64], data: &[DataSet]) -> Result<Vec<f64>> {
        let predictions = self.predict(values, data)?;
        let mut r = Vec::with_capacity(data.iter().map(DataSet::len).sum());
        for (set, p) in data.iter().zip(&predictions) {
            let w = set.weight();
            r.extend(
                p.values
                    .iter()
                    .zip(set.measured())
                    .map(|(model, measured)| w * (model - measured)),
            );
        }
        Ok(r)
    }

    /// The force the dyno reads for the model's force `f` of `damper`.
    fn dyno_force(damper: &TwinTube, gas: GasForce, f: f64) -> f64 {
        match gas {
            GasForce::Compensated => f,
            GasForce::Included => {
                let p = damper.params();
                f - (p.p0 - p.pa) * (p.a2 - p.a1)
            }
        }
    }

    fn predict_run(&self, damper: &TwinTube, run: &RunData) -> Result<Prediction> {
        self.simulations.fetch_add(1, Ordering::Relaxed);
        let settings = RigSettings {
            excitation: run.excitation.clone(),
            duration: run.duration,
            sample_dt: run.duration,
            window_start: 0.0,
            solver: self.solver(run.duration),
        };
        let mut values = Vec::with_capacity(run.sim_times.len());
        let mut p_min = f64::INFINITY;
        rig::integrate_at(damper, &settings, &run.sim_times, |_, x, v, y| {
            values.push(Self::dyno_force(damper, run.gas, damper.force(x, v, y)));
            p_min = y.iter().copied().fold(p_min, f64::min);
        })
        .map_err(|e| sim_error(e, &run.name))?;
        Ok(Prediction { values, p_min })
    }

    fn predict_peaks(&self, damper: &TwinTube, table: &PeakData) -> Result<Prediction> {
        let mut values = Vec::with_capacity(2 * table.rows.len());
        let mut p_min = f64::INFINITY;
        for row in &table.rows {
            self.simulations.fetch_add(1, Ordering::Relaxed);
            let f = row[0] / (std::f64::consts::TAU * table.amplitude);
            let mut settings = RigSettings::sine(table.amplitude, f, self.warmup + 1);
            settings.solver = self.solver(settings.duration);
            // the force at the rig's samples of the analysed (last) cycle, as `rig::run`
            // samples it, without the diagnostics no peak needs
            let first = settings.n_samples() - settings.window_samples();
            let times: Vec<f64> = (first..settings.n_samples())
                .map(|k| settings.sample_time(k))
                .collect();
            let (mut hi, mut lo) = (f64::NEG_INFINITY, f64::INFINITY);
            rig::integrate_at(damper, &settings, &times, |_, x, v, y| {
                let force = damper.force(x, v, y);
                hi = hi.max(force);
                lo = lo.min(force);
                p_min = y.iter().copied().fold(p_min, f64::min);
            })
            .map_err(|e| sim_error(e, &table.name))?;
            values.push(Self::dyno_force(damper, table.gas, hi));
            values.push(Self::dyno_force(damper, table.gas, lo));
        }
        Ok(Prediction { values, p_min })
    }
}

/// A simulation's error, naming the data set.
fn sim_error(cause: SimError, set: &str) -> Error {
    Error::Simulation {
        set: set.into(),
        cause,
    }
}

/// Whether `p_min` [Pa] is below the cavitation limit.
pub fn cavitates(p_min: f64) -> bool {
    p_min < CAVITATION_PA
}
