//! Metrics computed from the sample stream with constant memory: ISO 2631-1 comfort,
//! road holding, packaging and damper loads, the EUSAMA test, the obstacle path's hub load.
//!
//! Every metric is a [`SampleSink`] with no I/O; [`RunMetrics`] is all of them for one run,
//! as [`crate::session::run_scenario`] drives them; [`record`] holds what a run measured. A
//! new metric is a sink here and a field of [`RunMetrics`]; a new key of the results is a
//! field of [`record::Outcome`] and a line of [`keys::Metric`].

pub mod body_control;
pub mod comfort;
pub mod eusama;
pub mod keys;
pub mod map_range;
pub mod record;
pub mod road_holding;
pub mod wk_filter;

use vehicle::{RunEnd, RunInfo, Sample, SampleSink};

use comfort::{Comfort, ComfortAccumulator};
use eusama::{Eusama, EusamaAccumulator};
use map_range::MapRangeAccumulator;
use road_holding::{RoadHolding, RoadHoldingAccumulator};

use crate::scenario::Scenario;

/// The most negative longitudinal tyre force on the hub [N] (≤ 0): the kerb-strike load of
/// the obstacle path ([`Sample::tyre_force_x_n`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HubForceAccumulator {
    min_n: f64,
}

impl HubForceAccumulator {
    /// The most negative longitudinal hub force so far [N] (0 before any braking force).
    pub fn min_n(&self) -> f64 {
        self.min_n
    }
}

impl SampleSink for HubForceAccumulator {
    fn push(&mut self, s: &Sample) -> Result<(), vehicle::SinkError> {
        self.min_n = self.min_n.min(s.tyre_force_x_n);
        Ok(())
    }
}

/// Every metric of one run, fed from the sample stream.
#[derive(Debug, Clone)]
pub struct RunMetrics {
    /// ISO 2631-1 comfort of the body acceleration.
    pub comfort: ComfortAccumulator,
    /// Road holding, packaging and damper loads.
    pub holding: RoadHoldingAccumulator,
    /// The EUSAMA test (runs on the plate only).
    pub eusama: Option<EusamaAccumulator>,
    /// The longitudinal hub force (obstacle courses only).
    pub hub_force: Option<HubForceAccumulator>,
    /// The damper velocities against the table of a damper given by data (map dampers only).
    pub map_range: Option<MapRangeAccumulator>,
    samples: u64,
}

impl RunMetrics {
    /// The metrics of a run of `s`: its sample rate, car and input.
    pub fn new(s: &Scenario) -> crate::Result<Self> {
        let eusama = match &s.input {
            vehicle::Input::Plate(p) if !s.on_course() => {
                Some(EusamaAccumulator::new(&s.vehicle, p))
            }
            _ => None,
        };
        Ok(Self {
            comfort: ComfortAccumulator::new(s.sample_rate_hz)?,
            holding: RoadHoldingAccumulator::new(s.sample_rate_hz, s.vehicle.static_wheel_load()),
            eusama,
            hub_force: s.on_course().then(HubForceAccumulator::default),
            map_range: s.damper.velocity_range().map(MapRangeAccumulator::new),
            samples: 0,
        })
    }

    /// Samples seen so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The metrics so far: comfort, road holding, and the EUSAMA result on the plate.
    pub fn finish(&self) -> (Comfort, RoadHolding, Option<Eusama>) {
        (
            self.comfort.finish(),
            self.holding.finish(),
            self.eusama.as_ref().map(EusamaAccumulator::finish),
        )
    }
}

impl SampleSink for RunMetrics {
    fn begin(&mut self, info: &RunInfo<'_>) -> Result<(), vehicle::SinkError> {
        self.comfort.begin(info)?;
        self.holding.begin(info)?;
        self.eusama.begin(info)?;
        self.hub_force.begin(info)?;
        self.map_range.begin(info)
    }

    fn push(&mut self, s: &Sample) -> Result<(), vehicle::SinkError> {
        self.samples += 1;
        self.comfort.push(s)?;
        self.holding.push(s)?;
        self.eusama.push(s)?;
        self.hub_force.push(s)?;
        self.map_range.push(s)
    }

    fn finish(&mut self, end: &RunEnd) -> Result<(), vehicle::SinkError> {
        SampleSink::finish(&mut self.comfort, end)?;
        SampleSink::finish(&mut self.holding, end)?;
        self.eusama.finish(end)?;
        self.hub_force.finish(end)?;
        self.map_range.finish(end)
    }
}
