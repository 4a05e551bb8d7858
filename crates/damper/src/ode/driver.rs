//! The one output loop of every integration method: a [`Stepper`] takes accepted steps,
//! [`drive`] checks each ([`OdeSystem::check_step`]) and hands the requested outputs, from the
//! stepper's dense output, to the [`Sink`] (as diffsol writes `solve` once over its
//! `OdeSolverMethod::{step, interpolate}`).
//!
//! What a method controls itself stays in the method: its step size, the end of the
//! integration (a stepper never steps past `t_end`, and reaches it exactly) and `max_step`
//! (natively for the Rosenbrock methods, by a stop grid for diffsol's); the driver tells the
//! stepper the next output time it still has to emit, which the Rosenbrock methods use to
//! control the error of their dense output when an output lies inside a step.

use std::iter::Peekable;

use crate::cancel::Cancel;
use crate::error::SimError;
use crate::ode::Ivp;
use crate::ode::stats::SolverStats;
#[cfg(doc)]
use crate::ode::system::OdeSystem;

/// Receives each output `(t, y)`; an error stops the integration.
pub type Sink<'a> = dyn FnMut(f64, &[f64]) -> Result<(), SimError> + 'a;

/// One integration method at work on one problem, from `t0` to `t_end`, as [`drive`] uses it.
pub trait Stepper {
    /// Time of the current state [s]: `t0` before the first step, then the end of the last
    /// accepted step.
    fn t(&self) -> f64;

    /// The current state (at [`Stepper::t`]).
    fn y(&self) -> &[f64];

    /// Takes one accepted step (rejected attempts stay inside); never past `t_end`, and the
    /// last step ends on `t_end` exactly. `next_output` is the earliest output time [`drive`]
    /// has still to emit, if any: a method may control the accuracy of its dense output when
    /// that time falls inside the step.
    fn step(&mut self, next_output: Option<f64>) -> Result<(), SimError>;

    /// The state at `t` in `[t_prev, t]` of the last accepted step from the method's dense
    /// output, written into `y`.
    fn interpolate(&mut self, t: f64, y: &mut [f64]) -> Result<(), SimError>;

    /// The counts so far.
    fn stats(&self) -> SolverStats;
}

/// Steps `stepper` from the start `(t0, y0)` of `ivp` (the stepper's own, set up on the same
/// problem) to `t_end`, calls [`OdeSystem::check_step`] of its system after every accepted
/// step and `sink(t, y)` at every time of `outputs` (increasing, within `[t0, t_end]`): `y0`
/// itself for the outputs at or before `t0`, the stepper's dense output of the step that
/// contains it for the others (the integrator does not stop at them).
/// Returns the stepper's statistics. `cancel` is polled after every accepted step (and its
/// outputs): once raised, the loop stops with [`SimError::Cancelled`] and the statistics so
/// far, however small the steps.
pub fn drive<St, I>(
    stepper: &mut St,
    ivp: &Ivp<'_>,
    outputs: &mut Peekable<I>,
    sink: &mut Sink<'_>,
    cancel: &Cancel,
) -> Result<SolverStats, SimError>
where
    St: Stepper + ?Sized,
    I: Iterator<Item = f64>,
{
    let Ivp {
        system, y0, t_end, ..
    } = *ivp;
    let t0 = stepper.t();
    while let Some(&to) = outputs.peek() {
        if to > t0 {
            break;
        }
        sink(to, y0)?;
        outputs.next();
    }
    let mut out = vec![0.0; y0.len()];
    while stepper.t() < t_end {
        stepper.step(outputs.peek().copied())?;
        let t = stepper.t();
        system.check_step(t, stepper.y())?;
        while let Some(&to) = outputs.peek() {
            if to > t {
                break;
            }
            stepper.interpolate(to, &mut out)?;
            sink(to, &out)?;
            outputs.next();
        }
        if cancel.is_cancelled() {
            return Err(SimError::Cancelled {
                time: t,
                stats: stepper.stats(),
            });
        }
    }
    Ok(stepper.stats())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::system::OdeSystem;
    use crate::reference::Exponential;

    /// `y' = λ y` from `y(0) = 1` to `t = 1`.
    fn ivp(system: &Exponential) -> Ivp<'_> {
        Ivp {
            system,
            t0: 0.0,
            y0: &[1.0],
            t_end: 1.0,
            atol: &[1e-9],
        }
    }

    /// Explicit Euler with a fixed step and linear interpolation: the smallest stepper.
    struct Euler<'a> {
        system: &'a Exponential,
        t: f64,
        t_prev: f64,
        y: [f64; 1],
        y_prev: [f64; 1],
        h: f64,
        t_end: f64,
        steps: u64,
    }

    impl Stepper for Euler<'_> {
        fn t(&self) -> f64 {
            self.t
        }
        fn y(&self) -> &[f64] {
            &self.y
        }
        fn step(&mut self, _next_output: Option<f64>) -> Result<(), SimError> {
            // the last step stretched to the end
            let left = self.t_end - self.t;
            let last = left < 1.5 * self.h;
            let h = if last { left } else { self.h };
            let mut f = [0.0];
            self.system.rhs(self.t, &self.y, &mut f);
            self.t_prev = self.t;
            self.y_prev = self.y;
            self.y[0] += h * f[0];
            self.t = if last { self.t_end } else { self.t + h };
            self.steps += 1;
            Ok(())
        }
        fn interpolate(&mut self, t: f64, y: &mut [f64]) -> Result<(), SimError> {
            let th = (t - self.t_prev) / (self.t - self.t_prev);
            y[0] = self.y_prev[0] + th * (self.y[0] - self.y_prev[0]);
            Ok(())
        }
        fn stats(&self) -> SolverStats {
            SolverStats {
                steps: self.steps,
                rhs_evals: self.steps,
                ..SolverStats::default()
            }
        }
    }

    #[test]
    fn the_driver_emits_every_output_once_in_order_from_the_steps() {
        let system = Exponential { lambda: -1.0 };
        let mut euler = Euler {
            system: &system,
            t: 0.0,
            t_prev: 0.0,
            y: [1.0],
            y_prev: [1.0],
            h: 0.1,
            t_end: 1.0,
            steps: 0,
        };
        let mut seen = Vec::new();
        let times = [0.0, 0.0, 0.05, 0.1, 0.55, 1.0];
        let st = drive(
            &mut euler,
            &ivp(&system),
            &mut times.into_iter().peekable(),
            &mut |t, y| {
                seen.push((t, y[0]));
                Ok(())
            },
            &Cancel::never(),
        )
        .unwrap();
        assert_eq!(st.steps, 10);
        let t: Vec<f64> = seen.iter().map(|s| s.0).collect();
        assert_eq!(t, times);
        assert_eq!(seen[0].1, 1.0);
        assert_eq!(seen[1].1, 1.0);
        assert_eq!(seen[2].1, 0.95, "half of the first Euler step");
        assert!((seen[3].1 - 0.9).abs() < 1e-15);
        assert!((seen[5].1 - 0.9f64.powi(10)).abs() < 1e-12);
    }

    #[test]
    fn the_driver_stops_on_an_error_of_the_sink() {
        let system = Exponential { lambda: -1.0 };
        let mut euler = Euler {
            system: &system,
            t: 0.0,
            t_prev: 0.0,
            y: [1.0],
            y_prev: [1.0],
            h: 0.1,
            t_end: 1.0,
            steps: 0,
        };
        let e = drive(
            &mut euler,
            &ivp(&system),
            &mut [0.0, 0.3, 0.6].into_iter().peekable(),
            &mut |t, _| {
                if t > 0.5 {
                    Err(SimError::Sink("enough".into()))
                } else {
                    Ok(())
                }
            },
            &Cancel::never(),
        )
        .unwrap_err();
        assert_eq!(e, SimError::Sink("enough".into()));
        assert!(
            euler.t >= 0.6 && euler.t < 0.7,
            "no step after the failing output: {}",
            euler.t
        );
    }

    #[test]
    fn a_raised_cancel_stops_after_the_step_with_the_counts_so_far() {
        let system = Exponential { lambda: -1.0 };
        let mut euler = Euler {
            system: &system,
            t: 0.0,
            t_prev: 0.0,
            y: [1.0],
            y_prev: [1.0],
            h: 1e-3,
            t_end: 1.0,
            steps: 0,
        };
        let cancel = Cancel::new();
        let flag = cancel.clone();
        // outputs only at the ends: the cancellation is seen between outputs, per step
        let e = drive(
            &mut euler,
            &ivp(&system),
            &mut [0.0, 1.0].into_iter().peekable(),
            &mut |_, _| {
                flag.cancel();
                Ok(())
            },
            &cancel,
        )
        .unwrap_err();
        match e {
            SimError::Cancelled { time, stats } => {
                assert_eq!(stats.steps, 1, "stopped after the first step");
                assert_eq!(stats.rhs_evals, 1);
                assert_eq!(time, euler.t);
            }
            other => panic!("not cancelled: {other:?}"),
        }
    }
}
