//! Typed metric keys: each metric of a run's [`Outcome`] once, with its stable JSON/CSV key
//! (the serde field name), its label and unit for tables, whether lower or higher is better,
//! and an accessor reading the struct field. `results.csv` columns, the `summary.md` tables
//! and the batch trade-off plot name metrics by [`Metric`], never by string; a test checks
//! that every key is the serialised one, in the serialised order.

use crate::error::{Error, Result};

use super::record::Outcome;

/// Which way a metric improves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Better {
    /// Lower is better (accelerations, tyre load variation, travel, time on the stops).
    Lower,
    /// Higher is better (the smallest tyre load, the EUSAMA result, the phase shift).
    Higher,
    /// Neither: a property of the run, not a figure of merit.
    Neither,
}

/// The value of a metric in an [`Outcome`], typed as it is serialised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Field<'a> {
    /// A real number (`None`: `null`, the metric is not defined for this run).
    Number(Option<f64>),
    /// A count.
    Count(u64),
    /// A text (`None`: `null`).
    Text(Option<&'a str>),
}

/// Defines [`Metric`] from one line per metric: variant, key, label, unit (with an optional
/// scale from the stored value to that unit), [`Better`], accessor. The lines are in the
/// order of the keys of the serialised [`Outcome`].
macro_rules! metrics {
    ($(
        $(#[doc = $doc:literal])+
        $name:ident: $key:literal, $label:literal, $unit:literal $(* $scale:literal)?,
        $better:ident, |$m:ident| $get:expr;
    )+) => {
        /// A metric of a run: a key of [`Outcome`] (and of `qcar run`'s metrics, a batch row,
        /// a column of `results.csv`).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Metric {
            $($(#[doc = $doc])+ $name,)+
        }

        impl Metric {
            /// Every metric, in the order of the keys of the serialised [`Outcome`].
            pub const ALL: &'static [Metric] = &[$(Metric::$name),+];

            /// The stable JSON/CSV key: the serde field name.
            pub const fn key(self) -> &'static str {
                match self {
                    $(Metric::$name => $key,)+
                }
            }

            /// The label of a table column (`summary.md`), without the unit.
            pub const fn label(self) -> &'static str {
                match self {
                    $(Metric::$name => $label,)+
                }
            }

            /// The unit of the label's values (`""` for none); [`Metric::scale`] converts.
            pub const fn unit(self) -> &'static str {
                match self {
                    $(Metric::$name => $unit,)+
                }
            }

            /// The factor from the stored value (SI, as the key says) to [`Metric::unit`].
            pub const fn scale(self) -> f64 {
                match self {
                    $(Metric::$name => [$($scale,)? 1.0][0],)+
                }
            }

            /// Which way the metric improves.
            pub const fn better(self) -> Better {
                match self {
                    $(Metric::$name => Better::$better,)+
                }
            }

            /// The metric in `m`, as serialised; `None` when `m` has no such key (EUSAMA
            /// metrics off the test plate, obstacle metrics off a course).
            pub fn field(self, m: &Outcome) -> Option<Field<'_>> {
                match self {
                    $(Metric::$name => { let $m = m; $get })+
                }
            }
        }
    };
}

/// A number.
fn num(v: f64) -> Option<Field<'static>> {
    Some(Field::Number(Some(v)))
}

metrics! {
    /// Simulated time [s].
    DurationS: "duration_s", "duration", "s", Neither, |m| num(m.duration_s);
    /// RMS of the unweighted body acceleration [m/s²].
    AccelRms: "accel_rms_m_s2", "a RMS", "m/s²", Lower, |m| num(m.comfort.accel_rms_m_s2);
    /// RMS of the Wk-weighted body acceleration, a_w [m/s²].
    AccelWkRms: "accel_wk_rms_m_s2", "a_w RMS", "m/s²", Lower,
        |m| num(m.comfort.accel_wk_rms_m_s2);
    /// Largest |unweighted body acceleration| [m/s²].
    AccelPeak: "accel_peak_m_s2", "a peak", "m/s²", Lower, |m| num(m.comfort.accel_peak_m_s2);
    /// Largest |weighted body acceleration| [m/s²].
    AccelWkPeak: "accel_wk_peak_m_s2", "a_w peak", "m/s²", Lower,
        |m| num(m.comfort.accel_wk_peak_m_s2);
    /// Crest factor of the weighted acceleration [–].
    CrestFactor: "crest_factor", "crest factor", "", Neither, |m| num(m.comfort.crest_factor);
    /// Maximum transient vibration value [m/s²].
    Mtvv: "mtvv_m_s2", "MTVV", "m/s²", Lower, |m| num(m.comfort.mtvv_m_s2);
    /// Vibration dose value [m/s^1.75].
    Vdv: "vdv_m_s1_75", "VDV", "m/s^1.75", Lower, |m| num(m.comfort.vdv_m_s1_75);
    /// ISO 2631-1 comfort reaction for a_w.
    ComfortReaction: "comfort_reaction", "comfort reaction", "", Neither,
        |m| Some(Field::Text(Some(&m.comfort_reaction)));
    /// RMS of the dynamic tyre load over the static load [–].
    TyreLoadRms: "tyre_load_rms_ratio", "tyre load RMS", "× static", Lower,
        |m| num(m.road_holding.tyre_load_rms_ratio);
    /// Minimum tyre load over the static load [–].
    TyreLoadMin: "tyre_load_min_ratio", "min tyre load", "× static", Higher,
        |m| num(m.road_holding.tyre_load_min_ratio);
    /// Time with the wheel off the ground [s].
    LiftOff: "lift_off_s", "lift-off", "s", Lower, |m| num(m.road_holding.lift_off_s);
    /// RMS suspension travel from static ride height [m].
    TravelRms: "travel_rms_m", "travel RMS", "mm" * 1e3, Lower,
        |m| num(m.road_holding.travel_rms_m);
    /// Mean suspension travel from static ride height [m].
    TravelMean: "travel_mean_m", "mean travel", "mm" * 1e3, Neither,
        |m| num(m.road_holding.travel_mean_m);
    /// RMS of the travel about its mean [m].
    TravelDynamicRms: "travel_dynamic_rms_m", "dynamic travel RMS", "mm" * 1e3, Lower,
        |m| num(m.road_holding.travel_dynamic_rms_m);
    /// Largest extension from static ride height [m].
    TravelMax: "travel_max_m", "max travel", "mm" * 1e3, Neither,
        |m| num(m.road_holding.travel_max_m);
    /// Largest compression from static ride height (negative) [m].
    TravelMin: "travel_min_m", "min travel", "mm" * 1e3, Neither,
        |m| num(m.road_holding.travel_min_m);
    /// Time on the bump stop [s].
    BumpStop: "bump_stop_s", "on bump stop", "s", Lower, |m| num(m.road_holding.bump_stop_s);
    /// Time on the rebound stop [s].
    ReboundStop: "rebound_stop_s", "on rebound stop", "s", Lower,
        |m| num(m.road_holding.rebound_stop_s);
    /// Body control: RMS of the body's displacement relative to the road, 0.5–2 Hz [m].
    BodyControl: "body_control_rms_m", "body control RMS", "mm" * 1e3, Lower,
        |m| num(m.road_holding.body_control_rms_m);
    /// Peak rebound damper force [N].
    DamperForceMax: "damper_force_max_n", "max damper force", "N", Neither,
        |m| num(m.road_holding.damper_force_max_n);
    /// Peak compression damper force (negative) [N].
    DamperForceMin: "damper_force_min_n", "min damper force", "N", Neither,
        |m| num(m.road_holding.damper_force_min_n);
    /// Energy dissipated by the damper [J].
    DamperEnergy: "damper_energy_j", "damper energy", "J", Neither,
        |m| num(m.road_holding.damper_energy_j);
    /// Highest damper chamber pressure [Pa, absolute].
    PressureMax: "pressure_max_pa", "max pressure", "Pa", Neither,
        |m| Some(Field::Number(m.road_holding.pressure_max_pa));
    /// Lowest damper chamber pressure [Pa, absolute].
    PressureMin: "pressure_min_pa", "min pressure", "Pa", Higher,
        |m| Some(Field::Number(m.road_holding.pressure_min_pa));
    /// EUSAMA: minimum tyre–plate force over the static load [%].
    EusamaPercent: "eusama_percent", "EUSAMA", "%", Higher,
        |m| m.eusama.as_ref().and_then(|e| num(e.eusama_percent));
    /// Rating band of the EUSAMA result.
    EusamaRating: "eusama_rating", "EUSAMA rating", "", Neither,
        |m| m.eusama.as_ref().map(|e| Field::Text(Some(&e.eusama_rating)));
    /// Minimum tyre–plate force during the EUSAMA sweep [N].
    EusamaTyreForceMin: "tyre_force_min_n", "min plate force", "N", Higher,
        |m| m.eusama.as_ref().and_then(|e| num(e.tyre_force_min_n));
    /// Plate frequency at the minimum force [Hz].
    FrequencyAtMin: "frequency_at_min_hz", "f at min force", "Hz", Neither,
        |m| m.eusama.as_ref().and_then(|e| num(e.frequency_at_min_hz));
    /// Lowest phase shift between the resonances, φ_min [°].
    PhaseMin: "phase_min_deg", "φ_min", "°", Higher,
        |m| m.eusama.as_ref().map(|e| Field::Number(e.phase_min_deg));
    /// Pass or fail of φ_min.
    PhaseRating: "phase_rating", "φ_min rating", "", Neither,
        |m| m.eusama.as_ref().map(|e| Field::Text(e.phase_rating.as_deref()));
    /// Bin frequency at φ_min [Hz].
    FrequencyAtPhaseMin: "frequency_at_phase_min_hz", "f at φ_min", "Hz", Neither,
        |m| m.eusama.as_ref().map(|e| Field::Number(e.frequency_at_phase_min_hz));
    /// Body resonance bounding the φ_min band [Hz].
    BodyResonance: "body_resonance_hz", "body resonance", "Hz", Neither,
        |m| m.eusama.as_ref().and_then(|e| num(e.body_resonance_hz));
    /// Wheel-hop resonance bounding the φ_min band [Hz].
    WheelResonance: "wheel_resonance_hz", "wheel-hop resonance", "Hz", Neither,
        |m| m.eusama.as_ref().and_then(|e| num(e.wheel_resonance_hz));
    /// Most negative longitudinal hub force on the obstacle path [N].
    HubForceXMin: "hub_force_x_min_n", "min hub force x", "N", Higher,
        |m| m.obstacle.as_ref().and_then(|o| num(o.hub_force_x_min_n));
    /// Most road colliders touching the wheel at once.
    ContactsMax: "contacts_max", "max contacts", "", Neither,
        |m| m.obstacle.as_ref().map(|o| Field::Count(o.contacts_max as u64));
    /// Physics step of the obstacle co-simulation [s].
    PhysicsStep: "physics_step_s", "physics step", "s", Neither,
        |m| m.obstacle.as_ref().and_then(|o| num(o.physics_step_s));
    /// Lowest damper velocity of a map damper's run [m/s].
    DamperVelocityMin: "damper_velocity_min_m_s", "min damper velocity", "m/s", Neither,
        |m| m.map_range.as_ref().and_then(|r| num(r.damper_velocity_min_m_s));
    /// Highest damper velocity of a map damper's run [m/s].
    DamperVelocityMax: "damper_velocity_max_m_s", "max damper velocity", "m/s", Neither,
        |m| m.map_range.as_ref().and_then(|r| num(r.damper_velocity_max_m_s));
    /// Lowest velocity of the map's table [m/s].
    MapVelocityMin: "map_velocity_min_m_s", "map table from", "m/s", Neither,
        |m| m.map_range.as_ref().and_then(|r| num(r.map_velocity_min_m_s));
    /// Highest velocity of the map's table [m/s].
    MapVelocityMax: "map_velocity_max_m_s", "map table to", "m/s", Neither,
        |m| m.map_range.as_ref().and_then(|r| num(r.map_velocity_max_m_s));
    /// The warnings of the run (cavitation, a map damper beyond its table), if any.
    Warning: "warning", "warning", "", Neither, |m| Some(Field::Text(m.warning.as_deref()));
    /// Integrator steps.
    Steps: "steps", "steps", "", Neither, |m| Some(Field::Count(m.steps));
    /// Right-hand-side evaluations.
    RhsEvals: "rhs_evals", "RHS evaluations", "", Neither, |m| Some(Field::Count(m.rhs_evals));
}

impl Metric {
    /// The metric in `m` as a number (a count too); `None` when `m` has no such key, the
    /// value is `null`, or it is a text.
    pub fn value(self, m: &Outcome) -> Option<f64> {
        match self.field(m)? {
            Field::Number(v) => v,
            Field::Count(n) => Some(n as f64),
            Field::Text(_) => None,
        }
    }

    /// The metric in `m` as the JSON value it is serialised as (`null` for `None` and for a
    /// non-finite number, as serde_json writes them); `None` when `m` has no such key.
    pub fn json(self, m: &Outcome) -> Option<serde_json::Value> {
        use serde_json::Value;
        Some(match self.field(m)? {
            Field::Number(v) => v.map_or(Value::Null, Value::from),
            Field::Count(n) => Value::from(n),
            Field::Text(t) => t.map_or(Value::Null, Value::from),
        })
    }

    /// Whether no run can give the metric a negative value: RMS values, peaks, doses, times,
    /// frequencies, the EUSAMA plate's force and rating (its tyre never pulls), φ (0° to
    /// 180°), the largest absolute pressure. Not the smallest tyre load: on the obstacle path
    /// an edge's force on the wheel may point down. A result file that holds one below zero was not written by a run
    /// ([`check_physical`]).
    pub const fn non_negative(self) -> bool {
        use Metric::*;
        matches!(
            self,
            DurationS
                | AccelRms
                | AccelWkRms
                | AccelPeak
                | AccelWkPeak
                | CrestFactor
                | Mtvv
                | Vdv
                | TyreLoadRms
                | LiftOff
                | TravelRms
                | TravelDynamicRms
                | BumpStop
                | ReboundStop
                | BodyControl
                | PressureMax
                | EusamaPercent
                | EusamaTyreForceMin
                | FrequencyAtMin
                | PhaseMin
                | FrequencyAtPhaseMin
                | BodyResonance
                | WheelResonance
                | PhysicsStep
        )
    }

    /// The table header: label and unit, `a_w RMS [m/s²]`.
    pub fn header(self) -> String {
        match self.unit() {
            "" => self.label().to_string(),
            u => format!("{} [{u}]", self.label()),
        }
    }
}

/// Refuses an outcome with a metric that is NaN or infinite: a run's numbers are finite or
/// the run is an error, never a `null` in `metrics.json` or a batch row listed ok. (Inputs
/// are range-checked when loaded; this is the net under every combination of them.)
pub fn check_finite(outcome: &Outcome) -> Result<()> {
    for m in Metric::ALL {
        if let Some(Field::Number(Some(v))) = m.field(outcome)
            && !v.is_finite()
        {
            return Err(Error::NonFiniteMetric {
                key: m.key(),
                label: m.label(),
                nan: v.is_nan(),
            });
        }
    }
    Ok(())
}

/// The first metric of `outcome` below zero that no run gives a negative value
/// ([`Metric::non_negative`]), with its value: a result file read back (a shard, a merged
/// batch told to a study) that holds one was edited or damaged.
pub fn check_physical(outcome: &Outcome) -> std::result::Result<(), (Metric, f64)> {
    for &m in Metric::ALL {
        if let Some(Field::Number(Some(v))) = m.field(outcome)
            && m.non_negative()
            && v < 0.0
        {
            return Err((m, v));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::ordered::Ordered;
    use crate::metrics::road_holding::RoadHolding;

    /// A metric that cannot be negative is refused below zero, naming it; one that can
    /// (a mean travel, a force) is not; a run's own outcome passes.
    #[test]
    fn a_negative_rms_or_time_is_not_physical() {
        assert_eq!(check_physical(&Outcome::example()), Ok(()));
        let mut o = Outcome::example();
        o.road_holding.bump_stop_s = -1.0;
        assert_eq!(check_physical(&o), Err((Metric::BumpStop, -1.0)));
        let mut o = Outcome::example();
        o.road_holding.travel_mean_m = -0.01;
        o.road_holding.damper_force_min_n = -900.0;
        assert_eq!(check_physical(&o), Ok(()));
    }

    /// The serialised keys and values of `m`, in order.
    fn serialised(m: &Outcome) -> Ordered<serde_json::Value> {
        serde_json::from_str(&serde_json::to_string(m).unwrap()).unwrap()
    }

    /// Every key of the serialised outcome is a metric's, in the same order, with the
    /// accessor's value; metrics absent from the outcome are absent from its keys.
    fn check(m: &Outcome) {
        let s = serialised(m);
        let keys: Vec<&str> = s.0.iter().map(|(k, _)| k.as_str()).collect();
        let present: Vec<&str> = Metric::ALL
            .iter()
            .filter(|k| k.field(m).is_some())
            .map(|k| k.key())
            .collect();
        assert_eq!(keys, present);
        for k in Metric::ALL {
            assert_eq!(s.get(k.key()).cloned(), k.json(m), "{}", k.key());
        }
    }

    #[test]
    fn every_key_is_the_serialised_one_with_the_accessors_value() {
        let m = Outcome::example();
        check(&m);
        assert_eq!(Metric::ALL.len(), serialised(&m).0.len());
        let plain = Outcome {
            eusama: None,
            obstacle: None,
            warning: None,
            road_holding: RoadHolding {
                pressure_max_pa: None,
                pressure_min_pa: None,
                ..m.road_holding
            },
            ..m.clone()
        };
        check(&plain);
        assert_eq!(Metric::PressureMax.value(&plain), None);
        assert_eq!(Metric::EusamaPercent.value(&plain), None);
        assert_eq!(Metric::Steps.value(&m), Some(1234.0));
        assert_eq!(Metric::ComfortReaction.value(&m), None);
    }

    #[test]
    fn an_outcome_reads_back_from_its_json() {
        let mut awkward = Outcome::example();
        // 17-digit numbers serde_json's default parser reads one ulp off
        awkward.comfort.accel_rms_m_s2 = 1.9905267977484862;
        awkward.road_holding.travel_mean_m = -0.0012974961804138945;
        for m in [
            awkward,
            Outcome::example(),
            Outcome {
                eusama: None,
                obstacle: None,
                ..Outcome::example()
            },
        ] {
            let back: Outcome = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
            assert_eq!(back, m);
        }
    }

    #[test]
    fn headers_carry_the_unit() {
        assert_eq!(Metric::AccelWkRms.header(), "a_w RMS [m/s²]");
        assert_eq!(Metric::TravelRms.header(), "travel RMS [mm]");
        assert_eq!(Metric::TravelRms.scale(), 1e3);
        assert_eq!(Metric::Vdv.scale(), 1.0);
        assert_eq!(Metric::Steps.header(), "steps");
    }
}
