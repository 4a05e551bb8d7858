//! Road-holding, packaging and damper-load metrics of the quarter car, accumulated from the
//! sample stream in constant memory.

use damper::DissipatedEnergy;
use serde::{Deserialize, Serialize};
use vehicle::{RunInfo, Sample, SampleSink};

/// Accumulates road holding (tyre load), packaging (travel, stops) and damper loads.
#[derive(Debug, Clone)]
pub struct RoadHoldingAccumulator {
    dt: f64,
    static_load: f64,
    n: u64,
    sum_dyn2: f64,
    min_load: f64,
    lift_off_s: f64,
    sum_travel: f64,
    sum_travel2: f64,
    travel_max: f64,
    travel_min: f64,
    bump_stop_s: f64,
    rebound_stop_s: f64,
    force_max: f64,
    force_min: f64,
    energy: DissipatedEnergy,
    pressure_max: f64,
    pressure_min: f64,
    body_control: super::body_control::BodyControl,
    /// Indices of the damper states that are chamber pressures ([`damper::Damper::pressure_states`]).
    pressure_states: &'static [usize],
}

/// The running values of road holding and packaging at the last sample (what the MCAP log's
/// `/metrics` channel shows during a run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunningHolding {
    /// Minimum tyre load so far [N].
    pub tyre_load_min_n: f64,
    /// Time off the ground so far [s].
    pub lift_off_s: f64,
    /// Largest suspension travel so far [m].
    pub travel_max_m: f64,
    /// Smallest suspension travel so far [m].
    pub travel_min_m: f64,
    /// Lowest chamber pressure so far [Pa, absolute] (`None` for dampers without pressures
    /// or before the first sample).
    pub pressure_min_pa: Option<f64>,
}

/// Road holding, packaging and damper metrics (keys carry their units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RoadHolding {
    /// RMS of the dynamic tyre load over the static load [–].
    pub tyre_load_rms_ratio: f64,
    /// Minimum tyre load over the static load [–] (0 when the wheel left the ground).
    pub tyre_load_min_ratio: f64,
    /// Time with the wheel off the ground [s].
    pub lift_off_s: f64,
    /// RMS suspension travel from static ride height [m] (includes `travel_mean_m`).
    pub travel_rms_m: f64,
    /// Mean suspension travel from static ride height [m]: negative when the suspension
    /// packs down (a damper much stiffer in rebound than in compression extends more slowly
    /// than it compresses, so on a rough road the car sinks onto its springs).
    pub travel_mean_m: f64,
    /// RMS of the travel about its mean [m]: the dynamic travel, without the packing.
    pub travel_dynamic_rms_m: f64,
    /// Largest extension from static ride height [m].
    pub travel_max_m: f64,
    /// Largest compression from static ride height (negative) [m].
    pub travel_min_m: f64,
    /// Time on the bump stop [s].
    pub bump_stop_s: f64,
    /// Time on the rebound stop [s].
    pub rebound_stop_s: f64,
    /// Body control: RMS of the body's displacement relative to the road under the tyre,
    /// band-passed 0.5–2 Hz (the primary ride, [`super::body_control`]) [m].
    pub body_control_rms_m: f64,
    /// Peak rebound damper force [N].
    pub damper_force_max_n: f64,
    /// Peak compression damper force (negative) [N].
    pub damper_force_min_n: f64,
    /// Energy dissipated by the damper, `∫ F v dt` [J].
    pub damper_energy_j: f64,
    /// Highest damper chamber pressure [Pa, absolute] (`None` for dampers without pressures).
    pub pressure_max_pa: Option<f64>,
    /// Lowest damper chamber pressure [Pa, absolute]; near zero means cavitation.
    pub pressure_min_pa: Option<f64>,
}

impl RoadHoldingAccumulator {
    /// An accumulator for samples every `1/rate_hz` seconds with static wheel load
    /// `static_load_n` [N].
    pub fn new(rate_hz: f64, static_load_n: f64) -> Self {
        Self {
            dt: 1.0 / rate_hz,
            static_load: static_load_n,
            n: 0,
            sum_dyn2: 0.0,
            min_load: f64::INFINITY,
            lift_off_s: 0.0,
            sum_travel: 0.0,
            sum_travel2: 0.0,
            travel_max: f64::NEG_INFINITY,
            travel_min: f64::INFINITY,
            bump_stop_s: 0.0,
            rebound_stop_s: 0.0,
            force_max: f64::NEG_INFINITY,
            force_min: f64::INFINITY,
            energy: DissipatedEnergy::default(),
            pressure_max: f64::NEG_INFINITY,
            pressure_min: f64::INFINITY,
            body_control: super::body_control::BodyControl::new(rate_hz),
            pressure_states: &[],
        }
    }

    /// The same accumulator reading the chamber pressures at `pressure_states` (indices
    /// into [`Sample::damper_states`]; [`SampleSink::begin`] sets them from the damper).
    pub fn with_pressure_states(mut self, pressure_states: &'static [usize]) -> Self {
        self.pressure_states = pressure_states;
        self
    }

    /// The running values at the last sample.
    pub fn running(&self) -> RunningHolding {
        RunningHolding {
            tyre_load_min_n: self.min_load,
            lift_off_s: self.lift_off_s,
            travel_max_m: self.travel_max,
            travel_min_m: self.travel_min,
            pressure_min_pa: self.pressure_min.is_finite().then_some(self.pressure_min),
        }
    }

    /// Adds one sample.
    fn add(&mut self, s: &Sample) {
        self.n += 1;
        let dyn_load = s.tyre_force_n - self.static_load;
        self.sum_dyn2 += dyn_load * dyn_load;
        self.min_load = self.min_load.min(s.tyre_force_n);
        if !s.contact {
            self.lift_off_s += self.dt;
        }
        let d = s.suspension_travel_m;
        self.sum_travel += d;
        self.sum_travel2 += d * d;
        self.travel_max = self.travel_max.max(d);
        self.travel_min = self.travel_min.min(d);
        if s.stop_force_n > 0.0 {
            self.bump_stop_s += self.dt;
        } else if s.stop_force_n < 0.0 {
            self.rebound_stop_s += self.dt;
        }
        self.body_control.add(s.body_z_m - s.road_height_m);
        self.force_max = self.force_max.max(s.damper_force_n);
        self.force_min = self.force_min.min(s.damper_force_n);
        self.energy
            .add_after(self.dt, s.damper_force_n * s.damper_velocity_m_s);
        for p in self
            .pressure_states
            .iter()
            .filter_map(|&i| s.damper_states.get(i))
        {
            self.pressure_max = self.pressure_max.max(*p);
            self.pressure_min = self.pressure_min.min(*p);
        }
    }

    /// The metrics so far.
    pub fn finish(&self) -> RoadHolding {
        let n = self.n.max(1) as f64;
        let finite = |v: f64| v.is_finite().then_some(v);
        RoadHolding {
            tyre_load_rms_ratio: (self.sum_dyn2 / n).sqrt() / self.static_load,
            tyre_load_min_ratio: self.min_load / self.static_load,
            lift_off_s: self.lift_off_s,
            travel_rms_m: (self.sum_travel2 / n).sqrt(),
            travel_mean_m: self.sum_travel / n,
            travel_dynamic_rms_m: (self.sum_travel2 / n - (self.sum_travel / n).powi(2))
                .max(0.0)
                .sqrt(),
            travel_max_m: self.travel_max,
            travel_min_m: self.travel_min,
            bump_stop_s: self.bump_stop_s,
            rebound_stop_s: self.rebound_stop_s,
            body_control_rms_m: self.body_control.rms(),
            damper_force_max_n: self.force_max,
            damper_force_min_n: self.force_min,
            damper_energy_j: self.energy.joules(),
            pressure_max_pa: finite(self.pressure_max),
            pressure_min_pa: finite(self.pressure_min),
        }
    }
}

/// Road holding, packaging and damper loads; the chamber pressures of the damper that
/// [`RunInfo`] names ([`damper::Damper::pressure_states`]).
impl SampleSink for RoadHoldingAccumulator {
    fn begin(&mut self, info: &RunInfo<'_>) -> Result<(), vehicle::SinkError> {
        self.pressure_states = info.damper.pressure_states();
        Ok(())
    }

    fn push(&mut self, s: &Sample) -> Result<(), vehicle::SinkError> {
        self.add(s);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sinusoidal_tyre_load_gives_its_rms_and_minimum() {
        let (rate, load, amp) = (1000.0, 3500.0, 700.0);
        let mut acc = RoadHoldingAccumulator::new(rate, load);
        for k in 0..10_000 {
            let t = k as f64 / rate;
            let s = Sample {
                t,
                tyre_force_n: load + amp * (std::f64::consts::TAU * 2.0 * t).sin(),
                contact: true,
                ..Sample::default()
            };
            acc.push(&s).unwrap();
        }
        let r = acc.finish();
        assert!((r.tyre_load_rms_ratio - amp / 2f64.sqrt() / load).abs() < 1e-9);
        assert!((r.tyre_load_min_ratio - (load - amp) / load).abs() < 1e-6);
        assert_eq!(r.lift_off_s, 0.0);
        assert_eq!(r.pressure_min_pa, None);
    }
}
