//! What a simulation produces: a stream of [`Sample`]s handed to a [`SampleSink`].
//!
//! Both paths — the ODE quarter car ([`crate::simulate`]) and the rapier obstacle path
//! (`crate::obstacle::simulate_obstacles`) — drive the same sink through the same three
//! calls, as ripgrep's searcher drives any printer through its `Sink`:
//!
//! 1. [`SampleSink::begin`] once, with the run's [`RunInfo`];
//! 2. [`SampleSink::push`] for every output sample (one `Sample` reused, so memory does not
//!    grow with the duration); an error stops the run;
//! 3. [`SampleSink::finish`] once, with the [`RunEnd`], whether the run completed or stopped
//!    on an error (a sink then finishes its outputs for the part simulated).
//!
//! A new output is a new sink; the model never changes for it. Sinks compose: `&mut S`,
//! `Box<S>`, `Option<S>` (absent: nothing) and tuples of sinks are sinks.
//!
//! ```
//! use vehicle::{RunEnd, RunInfo, Sample, SampleSink, SinkError};
//!
//! /// The largest tyre force of a run [N].
//! #[derive(Default)]
//! struct PeakTyreForce(f64);
//!
//! impl SampleSink for PeakTyreForce {
//!     fn push(&mut self, s: &Sample) -> Result<(), SinkError> {
//!         self.0 = self.0.max(s.tyre_force_n);
//!         Ok(())
//!     }
//! }
//!
//! let mut peak = PeakTyreForce::default();
//! let mut both = (&mut peak, None::<PeakTyreForce>);
//! let sample = Sample { tyre_force_n: 3500.0, ..Sample::default() };
//! both.push(&sample).unwrap();
//! assert_eq!(peak.0, 3500.0);
//! ```

use damper::Damper;
use damper::ode::SolverStats;

use crate::params::QuarterCarParams;
use crate::suspension::SuspensionForces;

/// One output sample of the quarter car. Positions are from static equilibrium, positive up.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sample {
    /// Time [s].
    pub t: f64,
    /// Distance along the road [m].
    pub distance_m: f64,
    /// Ground (road or plate) height under the tyre [m].
    pub road_height_m: f64,
    /// Body (sprung mass) position [m].
    pub body_z_m: f64,
    /// Body velocity [m/s].
    pub body_v_m_s: f64,
    /// Body acceleration [m/s²] (gravity excluded: zero at rest).
    pub body_a_m_s2: f64,
    /// Wheel (unsprung mass) position [m].
    pub wheel_z_m: f64,
    /// Wheel velocity [m/s].
    pub wheel_v_m_s: f64,
    /// Wheel acceleration [m/s²].
    pub wheel_a_m_s2: f64,
    /// Suspension travel `z_s − z_u` [m], positive in extension.
    pub suspension_travel_m: f64,
    /// Damper stroke [m], positive in extension.
    pub damper_stroke_m: f64,
    /// Damper stroke velocity [m/s].
    pub damper_velocity_m_s: f64,
    /// Damper force [N], positive in rebound.
    pub damper_force_n: f64,
    /// Spring force at the wheel, preload included, pushing body and wheel apart [N].
    pub spring_force_n: f64,
    /// Stop force at the wheel [N]: positive from the bump stop (pushing apart), negative
    /// from the rebound stop.
    pub stop_force_n: f64,
    /// Tyre radial (vertical) force on the wheel [N] (≥ 0).
    pub tyre_force_n: f64,
    /// Longitudinal tyre force on the hub [N], positive forward (an edge pushes it
    /// backwards: negative). Only the obstacle path's wheel meets an edge along its arc; the
    /// ODE path's point-follower tyre acts vertically only, so there it is 0.
    pub tyre_force_x_n: f64,
    /// Whether the tyre touches the ground.
    pub contact: bool,
    /// The damper's internal states ([`Damper::state_names`]).
    pub damper_states: Vec<f64>,
    /// The damper's diagnostics ([`Damper::diagnostic_names`]); empty unless a sink asked
    /// for them ([`SampleSink::wants_diagnostics`]).
    pub damper_diagnostics: Vec<f64>,
}

/// The mechanical quantities of one sample, as both simulation paths compute them.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Mechanics {
    pub t: f64,
    pub distance_m: f64,
    pub road_height_m: f64,
    /// Body position [m], velocity [m/s], acceleration [m/s²].
    pub body: [f64; 3],
    /// Wheel position [m], velocity [m/s], acceleration [m/s²].
    pub wheel: [f64; 3],
    pub travel_m: f64,
    pub stroke_m: f64,
    pub stroke_velocity_m_s: f64,
    pub damper_force_n: f64,
    pub suspension: SuspensionForces,
    pub tyre_force_n: f64,
    pub tyre_force_x_n: f64,
    pub contact: bool,
}

impl Sample {
    /// Fills the sample from `m` and the damper's `states`; the damper's diagnostics (at
    /// the sample's stroke, velocity and states) only if `diagnostics`, else they are left
    /// empty.
    pub(crate) fn fill(
        &mut self,
        m: &Mechanics,
        damper: &dyn Damper,
        states: &[f64],
        diagnostics: bool,
    ) {
        self.t = m.t;
        self.distance_m = m.distance_m;
        self.road_height_m = m.road_height_m;
        [self.body_z_m, self.body_v_m_s, self.body_a_m_s2] = m.body;
        [self.wheel_z_m, self.wheel_v_m_s, self.wheel_a_m_s2] = m.wheel;
        self.suspension_travel_m = m.travel_m;
        self.damper_stroke_m = m.stroke_m;
        self.damper_velocity_m_s = m.stroke_velocity_m_s;
        self.damper_force_n = m.damper_force_n;
        self.spring_force_n = m.suspension.spring;
        self.stop_force_n = m.suspension.stop;
        self.tyre_force_n = m.tyre_force_n;
        self.tyre_force_x_n = m.tyre_force_x_n;
        self.contact = m.contact;
        self.damper_states.clear();
        self.damper_states.extend_from_slice(states);
        self.damper_diagnostics.clear();
        if diagnostics {
            self.damper_diagnostics
                .resize(damper.diagnostic_names().len(), 0.0);
            damper.diagnostics(
                m.stroke_m,
                m.stroke_velocity_m_s,
                states,
                &mut self.damper_diagnostics,
            );
        }
    }
}

/// Which simulation produces the samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimPath {
    /// The ODE quarter car on a road or the EUSAMA plate, adaptive stiff integration.
    Ode,
    /// The rapier obstacle path: fixed physics steps, the damper co-simulated.
    Obstacle,
}

/// What a sink learns before the first sample.
#[derive(Clone, Copy)]
pub struct RunInfo<'a> {
    /// The simulation path.
    pub path: SimPath,
    /// The car.
    pub params: &'a QuarterCarParams,
    /// The damper (its state and diagnostic names, which states are pressures).
    pub damper: &'a dyn Damper,
    /// Output sample rate [Hz].
    pub sample_rate_hz: f64,
    /// Simulated time asked for [s].
    pub duration_s: f64,
}

impl std::fmt::Debug for RunInfo<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunInfo")
            .field("path", &self.path)
            .field("sample_rate_hz", &self.sample_rate_hz)
            .field("duration_s", &self.duration_s)
            .finish_non_exhaustive()
    }
}

/// How a run ended, for [`SampleSink::finish`].
#[derive(Debug, Clone, PartialEq)]
pub struct RunEnd {
    /// Samples pushed.
    pub samples: u64,
    /// Time of the last sample pushed [s] (0 if none).
    pub t_reached_s: f64,
    /// Whether the run reached its duration (false: it stopped on an error, a sink's
    /// included).
    pub completed: bool,
    /// Integrator counts of the ODE path (steps, evaluations, …); the obstacle path reports
    /// its physics steps as `steps` and its damper Newton iterations as `rhs_evals`.
    pub stats: SolverStats,
}

/// Why a sink stopped a run: the sink's own error, with its type, which the run's error
/// carries ([`damper::SimError::Sink`]); defined in the damper crate beside [`damper::SimError`].
pub use damper::SinkError;

/// A consumer of the sample stream (see the module documentation).
pub trait SampleSink {
    /// Called once before the first sample.
    fn begin(&mut self, _info: &RunInfo<'_>) -> Result<(), SinkError> {
        Ok(())
    }

    /// One output sample; an error stops the run with that message.
    fn push(&mut self, sample: &Sample) -> Result<(), SinkError>;

    /// Called once after the last sample, also when the run stopped on an error.
    fn finish(&mut self, _end: &RunEnd) -> Result<(), SinkError> {
        Ok(())
    }

    /// Whether this sink reads [`Sample::damper_diagnostics`] (flows, valve openings).
    /// The ODE path computes them only if a sink does: at loose tolerances they are about an
    /// eighth of a run (1 kHz samples, a step every 5 ms).
    fn wants_diagnostics(&self) -> bool {
        false
    }
}

impl<S: SampleSink + ?Sized> SampleSink for &mut S {
    fn begin(&mut self, info: &RunInfo<'_>) -> Result<(), SinkError> {
        (**self).begin(info)
    }
    fn push(&mut self, sample: &Sample) -> Result<(), SinkError> {
        (**self).push(sample)
    }
    fn finish(&mut self, end: &RunEnd) -> Result<(), SinkError> {
        (**self).finish(end)
    }
    fn wants_diagnostics(&self) -> bool {
        (**self).wants_diagnostics()
    }
}

impl<S: SampleSink + ?Sized> SampleSink for Box<S> {
    fn begin(&mut self, info: &RunInfo<'_>) -> Result<(), SinkError> {
        (**self).begin(info)
    }
    fn push(&mut self, sample: &Sample) -> Result<(), SinkError> {
        (**self).push(sample)
    }
    fn finish(&mut self, end: &RunEnd) -> Result<(), SinkError> {
        (**self).finish(end)
    }
    fn wants_diagnostics(&self) -> bool {
        (**self).wants_diagnostics()
    }
}

/// No sink: every sample is dropped.
impl SampleSink for () {
    fn push(&mut self, _sample: &Sample) -> Result<(), SinkError> {
        Ok(())
    }
}

/// An absent sink receives nothing.
impl<S: SampleSink> SampleSink for Option<S> {
    fn begin(&mut self, info: &RunInfo<'_>) -> Result<(), SinkError> {
        self.as_mut().map_or(Ok(()), |s| s.begin(info))
    }
    fn push(&mut self, sample: &Sample) -> Result<(), SinkError> {
        self.as_mut().map_or(Ok(()), |s| s.push(sample))
    }
    fn finish(&mut self, end: &RunEnd) -> Result<(), SinkError> {
        self.as_mut().map_or(Ok(()), |s| s.finish(end))
    }
    fn wants_diagnostics(&self) -> bool {
        self.as_ref().is_some_and(|s| s.wants_diagnostics())
    }
}

/// Tuples fan the stream out, in order; `finish` reaches every member even if one fails
/// (the first error is returned), so that no output is left unfinished.
macro_rules! tuple_sink {
    ($($name:ident . $i:tt),+) => {
        impl<$($name: SampleSink),+> SampleSink for ($($name,)+) {
            fn begin(&mut self, info: &RunInfo<'_>) -> Result<(), SinkError> {
                $(self.$i.begin(info)?;)+
                Ok(())
            }
            fn push(&mut self, sample: &Sample) -> Result<(), SinkError> {
                $(self.$i.push(sample)?;)+
                Ok(())
            }
            fn finish(&mut self, end: &RunEnd) -> Result<(), SinkError> {
                let mut result = Ok(());
                $(
                    let r = self.$i.finish(end);
                    if result.is_ok() {
                        result = r;
                    }
                )+
                result
            }
            fn wants_diagnostics(&self) -> bool {
                false $(|| self.$i.wants_diagnostics())+
            }
        }
    };
}

tuple_sink!(A.0, B.1);
tuple_sink!(A.0, B.1, C.2);
tuple_sink!(A.0, B.1, C.2, D.3);

/// A sink from a closure over each sample: for tests, examples and one-off reductions.
pub struct FnSink<F> {
    push: F,
    diagnostics: bool,
}

impl<F: FnMut(&Sample) -> Result<(), SinkError>> FnSink<F> {
    /// Calls `push` with every sample; no damper diagnostics.
    pub fn new(push: F) -> Self {
        Self {
            push,
            diagnostics: false,
        }
    }

    /// Calls `push` with every sample, the damper's diagnostics filled in.
    pub fn with_diagnostics(push: F) -> Self {
        Self {
            push,
            diagnostics: true,
        }
    }
}

impl<F: FnMut(&Sample) -> Result<(), SinkError>> SampleSink for FnSink<F> {
    fn push(&mut self, sample: &Sample) -> Result<(), SinkError> {
        (self.push)(sample)
    }
    fn wants_diagnostics(&self) -> bool {
        self.diagnostics
    }
}

/// Every sample kept in memory, with the damper's diagnostics: for tests and short runs
/// only (memory grows with the duration).
#[derive(Debug, Default, Clone)]
pub struct Collect(pub Vec<Sample>);

impl SampleSink for Collect {
    fn push(&mut self, sample: &Sample) -> Result<(), SinkError> {
        self.0.push(sample.clone());
        Ok(())
    }
    fn wants_diagnostics(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default)]
    struct Count {
        begun: bool,
        pushed: u32,
        finished: bool,
        fail_finish: bool,
        diagnostics: bool,
    }

    impl SampleSink for Count {
        fn begin(&mut self, _: &RunInfo<'_>) -> Result<(), SinkError> {
            self.begun = true;
            Ok(())
        }
        fn push(&mut self, _: &Sample) -> Result<(), SinkError> {
            self.pushed += 1;
            Ok(())
        }
        fn finish(&mut self, _: &RunEnd) -> Result<(), SinkError> {
            self.finished = true;
            if self.fail_finish {
                Err("full disk".into())
            } else {
                Ok(())
            }
        }
        fn wants_diagnostics(&self) -> bool {
            self.diagnostics
        }
    }

    #[test]
    fn tuples_fan_out_and_finish_every_member() {
        let mut a = Count {
            fail_finish: true,
            ..Count::default()
        };
        let mut b = Count::default();
        let end = RunEnd {
            samples: 1,
            t_reached_s: 0.0,
            completed: true,
            stats: SolverStats::default(),
        };
        {
            let mut both = (&mut a, Box::new(&mut b));
            assert!(!both.wants_diagnostics());
            both.push(&Sample::default()).unwrap();
            assert_eq!(both.finish(&end), Err(SinkError::from("full disk")));
        }
        assert_eq!((a.pushed, b.pushed), (1, 1));
        assert!(
            a.finished && b.finished,
            "the second member is finished too"
        );
        assert!(!a.begun);
    }

    #[test]
    fn diagnostics_are_wanted_if_any_member_wants_them() {
        let a = Count::default();
        let b = Count {
            diagnostics: true,
            ..Count::default()
        };
        assert!((a, Some(b)).wants_diagnostics());
        assert!(!(Count::default(), None::<Count>).wants_diagnostics());
    }
}
