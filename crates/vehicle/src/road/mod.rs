//! Road profiles: the height under the tyre against distance along the road.
//!
//! A scenario file describes the road as a [`RoadSpec`]; [`RoadSpec::build`] validates it and
//! returns a [`Road`] that the quarter-car model samples at the tyre's distance `s` [m].
//!
//! Conventions, the same for every profile:
//! - distance `s` [m] along the road, from the start of the road at `s = 0`;
//! - height `h` [m] positive up, relative to the level road at `s = 0`;
//! - slope `dh/ds` [–] (m per m), the derivative of the height that the model turns into the
//!   road's vertical velocity `ż_road = v · dh/ds` at speed `v` [m/s];
//! - a NaN distance gives a NaN height and slope (never a panic).
//!
//! # Continuity
//!
//! Every profile given by a formula is C¹ (height and slope continuous) except where this says
//! otherwise:
//! - a [`RoadSpec::Ramp`] has a kink (slope jump) at its start and end;
//! - a sharp [`RoadSpec::Step`] or [`RoadSpec::Pothole`] (`edge_m = 0`) has a height jump. Its
//!   slope is reported as 0 at and around the jump, so the point-follower tyre of the
//!   quarter-car model sees a pure height jump (an impulse that the integrator must resolve with
//!   a small step). The real edge geometry, a tyre rolling over a kerb, is left to a later
//!   contact model (rapier path); give `edge_m > 0` for a smooth half-cosine transition instead;
//! - a [`RoadSpec::Measured`] profile is C¹ between its first and last point; outside them it
//!   holds the end height with slope 0, so the slope may jump at the first and last point.

use std::f64::consts::TAU;

use damper::{Cancel, InvalidValue};
use serde::{Deserialize, Serialize};

use crate::error::{
    check_at_most, check_finite, check_non_negative, check_non_zero, check_positive,
};
use features::{CosineBumpRoad, FlatRoad, PotholeRoad, RampRoad, SequenceRoad, SineRoad, StepRoad};
use iso8608::{Iso8608Road, Iso8608Spec};
use measured::MeasuredRoad;
pub(crate) use measured::hermite;

pub mod course;
mod features;
pub mod iso8608;
mod measured;

/// A road profile: height and slope against distance along the road.
pub trait Road: Send + Sync + std::fmt::Debug {
    /// Height h [m] (positive up) and slope dh/ds [–] at distance s [m].
    fn profile(&self, s: f64) -> (f64, f64);

    /// Length [m] of the shortest feature of the profile that an integrator could step over
    /// without noticing it: a bump or a pothole (the road returns to its level after it), the
    /// shortest wavelength of a continuing profile (sine, ISO 8608), twice the typical point
    /// spacing of a measured profile. `None` (the default) when there is none: a flat road, and
    /// a step or a ramp, whose change of level persists and so cannot be missed.
    ///
    /// [`simulate`](crate::simulate) limits the integration step to half of this length at
    /// the driving speed, so that the end of some step falls inside every feature; the
    /// solver's error control then resolves it. This replaces a limit tied to the output
    /// interval, which made the step count grow with the sample rate.
    fn shortest_feature_m(&self) -> Option<f64> {
        None
    }
}

/// The span of a road where its profile is data ([`RoadSpec::data_span`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DataSpan {
    /// The field that sets the span, as a path in the road's description (`length_m`,
    /// `sections[0].length_m`, `points`).
    pub field: String,
    /// Start of the span [m].
    pub start_m: f64,
    /// End of the span [m].
    pub end_m: f64,
}

/// Two features closer than this [m] count as touching, not overlapping (absorbs the rounding
/// of `position_m + length_m`).
const TOUCH_TOLERANCE_M: f64 = 1e-9;

/// Description of a road, as read from a scenario file.
///
/// Keys carry their unit (`height_m`), the kind of road is chosen by `"type"`, unknown keys are
/// rejected. Example (JSON):
///
/// ```json
/// { "type": "sequence", "sections": [
///     { "type": "cosine_bump", "height_m": 0.05, "length_m": 0.5, "position_m": 10.0 },
///     { "type": "step", "height_m": 0.1, "position_m": 20.0, "edge_m": 0.02 } ] }
/// ```
///
/// All positions are absolute distances along the road [m], also inside nested sequences.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum RoadSpec {
    /// A level road: h = 0 everywhere.
    Flat,
    /// A sinusoidal road h = amplitude · sin(2π s / wavelength), starting at h = 0 at s = 0
    /// and defined for every s.
    Sine {
        /// Amplitude (half the peak-to-peak height) [m], finite and > 0.
        #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_FEATURE_HEIGHT_M))]
        amplitude_m: f64,
        /// Wavelength [m], finite and > 0.
        #[schemars(range(min = MIN_FEATURE_LENGTH_M, max = MAX_DISTANCE_M))]
        wavelength_m: f64,
    },
    /// A single cosine bump, C¹: h = height/2 · (1 − cos(2π (s − position)/length)) for
    /// s in [position, position + length], 0 elsewhere. The peak, `height_m`, is at the middle.
    CosineBump {
        /// Peak height [m], finite and non-zero; negative makes a dip of that depth.
        #[schemars(range(min = -MAX_FEATURE_HEIGHT_M, max = MAX_FEATURE_HEIGHT_M))]
        height_m: f64,
        /// Length along the road [m], finite and > 0.
        #[schemars(range(min = MIN_FEATURE_LENGTH_M, max = MAX_DISTANCE_M))]
        length_m: f64,
        /// Distance of the start of the bump [m], finite and >= 0.
        #[schemars(range(min = 0.0, max = MAX_DISTANCE_M))]
        position_m: f64,
    },
    /// A pothole of depth `depth_m` over [position, position + length].
    ///
    /// With `edge_m = 0` the edges are sharp (height jumps, slope reported 0; see the module
    /// docs). With `edge_m > 0` each edge is a half-cosine transition of that length inside the
    /// pothole, C¹, and the flat bottom is `length_m − 2 edge_m` long.
    Pothole {
        /// Depth of the bottom below the road [m], finite and > 0 (the bottom is at −depth).
        #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_FEATURE_HEIGHT_M))]
        depth_m: f64,
        /// Length along the road, edges included [m], finite and > 0.
        #[schemars(range(min = MIN_FEATURE_LENGTH_M, max = MAX_DISTANCE_M))]
        length_m: f64,
        /// Distance of the start of the pothole [m], finite and >= 0.
        #[schemars(range(min = 0.0, max = MAX_DISTANCE_M))]
        position_m: f64,
        /// Length of each edge transition [m] (default 0 = sharp), finite, >= 0 and
        /// 2 · edge_m <= length_m.
        #[serde(default)]
        #[schemars(range(min = 0.0, max = MAX_DISTANCE_M))]
        edge_m: f64,
    },
    /// A kerb: the road rises (height > 0) or drops (height < 0) by `height_m` at `position_m`
    /// and stays there.
    ///
    /// With `edge_m = 0` the step is sharp (height jump, slope reported 0; see the module docs).
    /// With `edge_m > 0` it is a half-cosine transition over [position, position + edge], C¹.
    Step {
        /// Height change [m], finite and non-zero (either sign).
        #[schemars(range(min = -MAX_FEATURE_HEIGHT_M, max = MAX_FEATURE_HEIGHT_M))]
        height_m: f64,
        /// Distance of the start of the step [m], finite and >= 0.
        #[schemars(range(min = 0.0, max = MAX_DISTANCE_M))]
        position_m: f64,
        /// Length of the transition [m] (default 0 = sharp), finite and >= 0.
        #[serde(default)]
        #[schemars(range(min = 0.0, max = MAX_DISTANCE_M))]
        edge_m: f64,
    },
    /// A linear rise by `height_m` over [position, position + length], staying at that height
    /// afterwards. The slope jumps (a kink) at both ends; at exactly `position_m` the ramp's
    /// slope is reported, at exactly `position_m + length_m` zero.
    Ramp {
        /// Distance of the foot of the ramp [m], finite and >= 0.
        #[schemars(range(min = 0.0, max = MAX_DISTANCE_M))]
        position_m: f64,
        /// Length of the ramp along the road [m], finite and > 0.
        #[schemars(range(min = MIN_FEATURE_LENGTH_M, max = MAX_DISTANCE_M))]
        length_m: f64,
        /// Height gained over the ramp [m], finite and non-zero (negative = falling ramp).
        #[schemars(range(min = -MAX_HEIGHT_M, max = MAX_HEIGHT_M))]
        height_m: f64,
    },
    /// Several roads laid on top of each other: heights (and slopes) add up.
    ///
    /// The localised features — [`CosineBump`](RoadSpec::CosineBump),
    /// [`Pothole`](RoadSpec::Pothole) and [`Ramp`](RoadSpec::Ramp) over
    /// [position, position + length], [`Step`](RoadSpec::Step) over its transition
    /// [position, position + edge] — must not overlap (touching is fine), wherever they sit in
    /// nested sequences; two sharp steps at the same distance count as overlapping. `Flat`,
    /// `Sine`, `Iso8608` and `Measured` cover the whole road and may be combined with anything.
    /// Nested sequences are allowed (they only group sections; positions stay absolute). An
    /// empty sequence is rejected as a likely mistake.
    Sequence {
        /// The sections, at least one.
        sections: Vec<RoadSpec>,
    },
    /// A random road of an ISO 8608 roughness class, see [`Iso8608Spec`].
    Iso8608(Iso8608Spec),
    /// A measured profile, interpolated by the shape-preserving monotone cubic of Fritsch &
    /// Carlson (1980) (PCHIP, `damper::pchip`): C¹, and between two points the height stays
    /// within their two heights (no overshoot; linear with only two points). Before the first
    /// and after the last point the end height is held with slope 0.
    Measured {
        /// Rows `(distance [m], height [m])`, already parsed by the caller (e.g. from CSV):
        /// at least 2 and at most [`MAX_MEASURED_POINTS`], distances strictly increasing by
        /// at least [`MIN_POINT_SPACING_M`] within ±[`MAX_DISTANCE_M`], heights within
        /// ±[`MAX_HEIGHT_M`]. Errors name the row as `points[i]` (0-based).
        points: Vec<(f64, f64)>,
    },
}

impl RoadSpec {
    /// Validates the description and builds the road it describes.
    ///
    /// # Errors
    ///
    /// A [`InvalidValue`] naming the first invalid field (as a path such as
    /// `sections[2].height_m`), its value and what is allowed.
    pub fn build(&self) -> Result<Box<dyn Road>, InvalidValue> {
        self.build_cancellable(&Cancel::never())?
            .ok_or_else(|| InvalidValue::new("road", "cancelled", "a road built to the end"))
    }

    /// [`RoadSpec::build`] that polls `cancel` while it synthesises an ISO 8608 road (the
    /// one road whose construction takes long: seconds for tens of kilometres) and returns
    /// `Ok(None)` once it is raised.
    ///
    /// # Errors
    ///
    /// As [`RoadSpec::build`].
    pub fn build_cancellable(
        &self,
        cancel: &Cancel,
    ) -> Result<Option<Box<dyn Road>>, InvalidValue> {
        self.validate()?;
        self.construct(cancel)
    }

    /// Where the profile is data rather than a held end value: `[0, length_m]` of an ISO 8608
    /// road, the first to the last point of a measured profile, and for a sequence the
    /// narrowest such span of its sections. `None` for roads defined everywhere (formulas).
    /// A drive outside the span would run on a flat continuation of the profile, which a
    /// caller should refuse rather than report as a drive on this road.
    pub fn data_span(&self) -> Option<DataSpan> {
        match self {
            RoadSpec::Iso8608(spec) => Some(DataSpan {
                field: "length_m".into(),
                start_m: 0.0,
                end_m: spec.length_m,
            }),
            RoadSpec::Measured { points } => Some(DataSpan {
                field: "points".into(),
                start_m: points.first().map_or(0.0, |p| p.0),
                end_m: points.last().map_or(0.0, |p| p.0),
            }),
            RoadSpec::Sequence { sections } => sections
                .iter()
                .enumerate()
                .filter_map(|(i, s)| {
                    s.data_span().map(|d| DataSpan {
                        field: format!("sections[{i}].{}", d.field),
                        ..d
                    })
                })
                .min_by(|a, b| a.end_m.total_cmp(&b.end_m)),
            _ => None,
        }
    }

    /// The field that sets the road's shortest feature ([`Road::shortest_feature_m`], which
    /// bounds the integrator's step) and that length [m]: a sine's `wavelength_m`, a bump's
    /// or pothole's `length_m`, an ISO 8608 road's `n_max_per_m` (its shortest wavelength
    /// 1/n_max), a measured profile's `points` (twice their median spacing), nested ones as
    /// `sections[i].…`. `None` when no feature bounds the step (flat, steps, ramps).
    pub fn shortest_feature(&self) -> Option<(String, f64)> {
        match self {
            RoadSpec::Sine { wavelength_m, .. } => Some(("wavelength_m".into(), *wavelength_m)),
            RoadSpec::CosineBump { length_m, .. } | RoadSpec::Pothole { length_m, .. } => {
                Some(("length_m".into(), *length_m))
            }
            RoadSpec::Iso8608(spec) => Some(("n_max_per_m".into(), 1.0 / spec.n_max_per_m)),
            RoadSpec::Measured { points } => {
                let mut widths: Vec<f64> = points.windows(2).map(|w| w[1].0 - w[0].0).collect();
                if widths.is_empty() {
                    return None;
                }
                let mid = widths.len() / 2;
                let (_, median, _) = widths.select_nth_unstable_by(mid, f64::total_cmp);
                Some(("points".into(), 2.0 * *median))
            }
            RoadSpec::Sequence { sections } => sections
                .iter()
                .enumerate()
                .filter_map(|(i, s)| {
                    s.shortest_feature()
                        .map(|(field, m)| (format!("sections[{i}].{field}"), m))
                })
                .min_by(|a, b| a.1.total_cmp(&b.1)),
            RoadSpec::Flat | RoadSpec::Step { .. } | RoadSpec::Ramp { .. } => None,
        }
    }

    /// The field of the shortest sine's wavelength and that wavelength [m] (nested sines as
    /// `sections[i].wavelength_m`); `None` without a sine.
    pub fn shortest_sine(&self) -> Option<(String, f64)> {
        match self {
            RoadSpec::Sine { wavelength_m, .. } => Some(("wavelength_m".into(), *wavelength_m)),
            RoadSpec::Sequence { sections } => sections
                .iter()
                .enumerate()
                .filter_map(|(i, s)| {
                    s.shortest_sine()
                        .map(|(field, m)| (format!("sections[{i}].{field}"), m))
                })
                .min_by(|a, b| a.1.total_cmp(&b.1)),
            _ => None,
        }
    }

    /// Where each localised feature (bump, pothole, step, ramp, nested ones included)
    /// starts: the field path of its `position_m` and the distance [m].
    pub fn feature_starts(&self) -> Vec<DataSpan> {
        let mut intervals = Vec::new();
        self.collect_intervals("", &mut intervals);
        intervals
            .into_iter()
            .map(|(label, start, end)| DataSpan {
                field: if label.is_empty() {
                    "position_m".into()
                } else {
                    format!("{label}.position_m")
                },
                start_m: start,
                end_m: end,
            })
            .collect()
    }

    /// Checks the description without building it (cheap: an ISO 8608 road is not
    /// synthesised). [`RoadSpec::build`] runs the same checks.
    ///
    /// # Errors
    ///
    /// As [`RoadSpec::build`].
    pub fn validate(&self) -> Result<(), InvalidValue> {
        let sections = self.count_sections();
        if sections > MAX_SECTIONS {
            return Err(InvalidValue::new(
                "sections",
                format!("{sections} sections (nested ones included)"),
                format!("at most {MAX_SECTIONS} sections (their overlaps are checked pairwise)"),
            ));
        }
        self.validate_section()?;
        if matches!(self, RoadSpec::Sequence { .. }) {
            let mut intervals = Vec::new();
            self.collect_intervals("", &mut intervals);
            check_overlaps(&intervals)?;
        }
        Ok(())
    }

    /// Number of roads in this description, nested sections included (1 for a single road).
    fn count_sections(&self) -> usize {
        match self {
            RoadSpec::Sequence { sections } => sections
                .iter()
                .map(RoadSpec::count_sections)
                .fold(1, usize::saturating_add),
            _ => 1,
        }
    }

    /// Field checks of this description and, recursively, of its sections (not the overlaps).
    fn validate_section(&self) -> Result<(), InvalidValue> {
        match self {
            RoadSpec::Flat => Ok(()),
            RoadSpec::Sine {
                amplitude_m,
                wavelength_m,
            } => {
                check_positive("amplitude_m", *amplitude_m, "[m]")?;
                check_at_most(
                    "amplitude_m",
                    *amplitude_m,
                    MAX_FEATURE_HEIGHT_M,
                    FEATURE_HEIGHT,
                )?;
                check_positive("wavelength_m", *wavelength_m, "[m]")?;
                check_feature_length("wavelength_m", *wavelength_m)
            }
            RoadSpec::CosineBump {
                height_m,
                length_m,
                position_m,
            } => {
                check_non_zero("height_m", *height_m, "[m]")?;
                check_at_most("height_m", *height_m, MAX_FEATURE_HEIGHT_M, FEATURE_HEIGHT)?;
                check_positive("length_m", *length_m, "[m]")?;
                check_feature_length("length_m", *length_m)?;
                check_distance("position_m", *position_m)
            }
            RoadSpec::Pothole {
                depth_m,
                length_m,
                position_m,
                edge_m,
            } => {
                check_positive("depth_m", *depth_m, "[m]")?;
                check_at_most("depth_m", *depth_m, MAX_FEATURE_HEIGHT_M, FEATURE_HEIGHT)?;
                check_positive("length_m", *length_m, "[m]")?;
                check_feature_length("length_m", *length_m)?;
                check_distance("position_m", *position_m)?;
                check_distance("edge_m", *edge_m)?;
                if 2.0 * edge_m > *length_m {
                    return Err(InvalidValue::new(
                        "edge_m",
                        edge_m,
                        format!(
                            "<= length_m / 2 = {} [m] (both edges lie inside the pothole)",
                            length_m / 2.0
                        ),
                    ));
                }
                Ok(())
            }
            RoadSpec::Step {
                height_m,
                position_m,
                edge_m,
            } => {
                check_non_zero("height_m", *height_m, "[m]")?;
                check_at_most("height_m", *height_m, MAX_FEATURE_HEIGHT_M, FEATURE_HEIGHT)?;
                check_distance("position_m", *position_m)?;
                check_distance("edge_m", *edge_m)
            }
            RoadSpec::Ramp {
                position_m,
                length_m,
                height_m,
            } => {
                check_distance("position_m", *position_m)?;
                check_positive("length_m", *length_m, "[m]")?;
                check_feature_length("length_m", *length_m)?;
                check_non_zero("height_m", *height_m, "[m]")?;
                check_at_most(
                    "height_m",
                    *height_m,
                    MAX_HEIGHT_M,
                    "a ramp height [m] (a hill, as a measured profile's heights)",
                )
            }
            RoadSpec::Sequence { sections } => {
                if sections.is_empty() {
                    return Err(InvalidValue::new(
                        "sections",
                        "[] (no sections)",
                        "at least one section",
                    ));
                }
                for (i, section) in sections.iter().enumerate() {
                    section
                        .validate_section()
                        .map_err(|e| e.within(&format!("sections[{i}]")))?;
                }
                Ok(())
            }
            RoadSpec::Iso8608(spec) => spec.validate(),
            RoadSpec::Measured { points } => validate_points(points),
        }
    }

    /// The stretch [start, end] [m] that a localised feature occupies, `None` for the
    /// profiles that cover the whole road (and for sequences, see `collect_intervals`).
    fn occupied(&self) -> Option<(f64, f64)> {
        match self {
            RoadSpec::CosineBump {
                length_m,
                position_m,
                ..
            }
            | RoadSpec::Pothole {
                length_m,
                position_m,
                ..
            }
            | RoadSpec::Ramp {
                length_m,
                position_m,
                ..
            } => Some((*position_m, position_m + length_m)),
            RoadSpec::Step {
                position_m, edge_m, ..
            } => Some((*position_m, position_m + edge_m)),
            RoadSpec::Flat
            | RoadSpec::Sine { .. }
            | RoadSpec::Sequence { .. }
            | RoadSpec::Iso8608(_)
            | RoadSpec::Measured { .. } => None,
        }
    }

    /// Appends the occupied intervals of this road, labelled by their path below `label`.
    fn collect_intervals(&self, label: &str, out: &mut Vec<(String, f64, f64)>) {
        if let RoadSpec::Sequence { sections } = self {
            for (i, section) in sections.iter().enumerate() {
                let child = if label.is_empty() {
                    format!("sections[{i}]")
                } else {
                    format!("{label}.sections[{i}]")
                };
                section.collect_intervals(&child, out);
            }
        } else if let Some((start, end)) = self.occupied() {
            out.push((label.to_string(), start, end));
        }
    }

    /// Builds a validated description (`None`: `cancel` was raised).
    fn construct(&self, cancel: &Cancel) -> Result<Option<Box<dyn Road>>, InvalidValue> {
        Ok(Some(match self {
            RoadSpec::Flat => Box::new(FlatRoad),
            RoadSpec::Sine {
                amplitude_m,
                wavelength_m,
            } => Box::new(SineRoad {
                amplitude: *amplitude_m,
                wavenumber: TAU / wavelength_m,
            }),
            RoadSpec::CosineBump {
                height_m,
                length_m,
                position_m,
            } => Box::new(CosineBumpRoad {
                height: *height_m,
                length: *length_m,
                position: *position_m,
            }),
            RoadSpec::Pothole {
                depth_m,
                length_m,
                position_m,
                edge_m,
            } => Box::new(PotholeRoad {
                depth: *depth_m,
                length: *length_m,
                position: *position_m,
                edge: *edge_m,
            }),
            RoadSpec::Step {
                height_m,
                position_m,
                edge_m,
            } => Box::new(StepRoad {
                height: *height_m,
                position: *position_m,
                edge: *edge_m,
            }),
            RoadSpec::Ramp {
                position_m,
                length_m,
                height_m,
            } => Box::new(RampRoad {
                position: *position_m,
                length: *length_m,
                height: *height_m,
            }),
            RoadSpec::Sequence { sections } => {
                let mut roads = Vec::with_capacity(sections.len());
                for (i, section) in sections.iter().enumerate() {
                    match section
                        .construct(cancel)
                        .map_err(|e| e.within(&format!("sections[{i}]")))?
                    {
                        Some(road) => roads.push(road),
                        None => return Ok(None),
                    }
                }
                Box::new(SequenceRoad { sections: roads })
            }
            RoadSpec::Iso8608(spec) => match Iso8608Road::new_cancellable(spec, cancel)? {
                Some(road) => Box::new(road),
                None => return Ok(None),
            },
            RoadSpec::Measured { points } => Box::new(MeasuredRoad::new(points)),
        }))
    }
}

/// Whether two occupied intervals overlap. A zero-length interval (a sharp step) overlaps an
/// interval that holds it strictly inside, or another zero-length one at the same distance.
fn overlaps(a: (f64, f64), b: (f64, f64)) -> bool {
    let tol = TOUCH_TOLERANCE_M;
    match (a.1 - a.0 <= tol, b.1 - b.0 <= tol) {
        (false, false) => a.0.max(b.0) < a.1.min(b.1) - tol,
        (true, true) => (a.0 - b.0).abs() <= tol,
        (true, false) => b.0 + tol < a.0 && a.0 < b.1 - tol,
        (false, true) => a.0 + tol < b.0 && b.0 < a.1 - tol,
    }
}

/// Rejects the first pair (in section order) of overlapping intervals.
fn check_overlaps(intervals: &[(String, f64, f64)]) -> Result<(), InvalidValue> {
    for (j, (label_j, start_j, end_j)) in intervals.iter().enumerate() {
        for (label_i, start_i, end_i) in &intervals[..j] {
            if overlaps((*start_i, *end_i), (*start_j, *end_j)) {
                return Err(InvalidValue::new(
                    label_j.clone(),
                    format!("a feature occupying [{start_j} m, {end_j} m]"),
                    format!(
                        "no overlap with {label_i}, which occupies [{start_i} m, {end_i} m] \
                         (features in a sequence must not overlap; touching is fine)"
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Most sections of a road, nested ones included (10 000 features; the overlap check is
/// pairwise).
pub const MAX_SECTIONS: usize = 10_000;

/// Most rows of a measured profile (2 million: 20 km at 1 cm spacing; a scenario file holds
/// them inline, and is at most 64 MiB).
pub const MAX_MEASURED_POINTS: usize = 2_000_000;

/// Largest distance of a measured profile's row from the road's origin [m] (10 000 km).
pub const MAX_DISTANCE_M: f64 = 1e7;

/// Largest height of a measured profile's row [m]: a road profile relative to its start
/// (a mountain pass rises some 2 km); bounds the secants of the interpolant.
pub const MAX_HEIGHT_M: f64 = 1e4;

/// Largest height of a bump, depth of a pothole, height of a kerb (step) or amplitude of a
/// sine road [m]: ten times a 1 m wall, beyond which a quarter car's point tyre means
/// nothing (a 1e9 m bump failed inside the integrator without naming the field).
pub const MAX_FEATURE_HEIGHT_M: f64 = 10.0;

/// Shortest length of a bump, pothole or ramp, or wavelength of a sine road [m]: 1 mm.
pub const MIN_FEATURE_LENGTH_M: f64 = 1e-3;

/// A length of a road feature must be at least [`MIN_FEATURE_LENGTH_M`]: a bump
/// of 1e-12 m or a sine of 1e-9 m wavelength (checked only as > 0) ran for up to two minutes
/// into the step limit, naming no field.
fn check_feature_length(field: &str, value: f64) -> Result<(), InvalidValue> {
    let min = MIN_FEATURE_LENGTH_M;
    let max = MAX_DISTANCE_M;
    if value > max {
        return Err(InvalidValue::new(
            field,
            damper::error::positive_value(value),
            format!("a length of at most {max:e} m (10 000 km, beyond any drive)"),
        ));
    }
    if value >= min {
        Ok(())
    } else {
        Err(InvalidValue::new(
            field,
            damper::error::positive_value(value),
            format!(
                "a length of at least {min} m (1 mm: a road feature far shorter than a tyre's \
                 contact patch, which the point-follower tyre cannot represent)"
            ),
        ))
    }
}

/// `value` must be a distance along the road: finite, >= 0 and at most
/// [`MAX_DISTANCE_M`] (10 000 km, beyond any drive).
fn check_distance(field: &str, value: f64) -> Result<(), InvalidValue> {
    check_non_negative(field, value, "[m]")?;
    let max = MAX_DISTANCE_M;
    if value <= max {
        Ok(())
    } else {
        Err(InvalidValue::new(
            field,
            damper::error::positive_value(value),
            format!("a distance from 0 to {max:e} m (10 000 km, beyond any drive)"),
        ))
    }
}

/// What [`MAX_FEATURE_HEIGHT_M`] bounds, for the messages.
const FEATURE_HEIGHT: &str =
    "a feature height [m] (a quarter car's point tyre meets nothing taller than a wall)";

/// Smallest spacing of a measured profile's rows [m] (1 µm, far below a profilometer's
/// sampling; with [`MAX_HEIGHT_M`] it keeps every secant finite).
pub const MIN_POINT_SPACING_M: f64 = 1e-6;

/// Checks the rows of a measured profile; errors name the row `points[i]`.
fn validate_points(points: &[(f64, f64)]) -> Result<(), InvalidValue> {
    if points.len() < 2 || points.len() > MAX_MEASURED_POINTS {
        return Err(InvalidValue::new(
            "points",
            format!("{} point(s)", points.len()),
            format!(
                "at least 2 points (distance [m], height [m]) and at most {MAX_MEASURED_POINTS}"
            ),
        ));
    }
    let mut previous: Option<f64> = None;
    for (i, &(distance, height)) in points.iter().enumerate() {
        check_finite(&format!("points[{i}].distance_m"), distance, "[m]")?;
        check_finite(&format!("points[{i}].height_m"), height, "[m]")?;
        if distance.abs() > MAX_DISTANCE_M {
            return Err(InvalidValue::new(
                format!("points[{i}].distance_m"),
                distance,
                format!("within ±{MAX_DISTANCE_M} [m]"),
            ));
        }
        if height.abs() > MAX_HEIGHT_M {
            return Err(InvalidValue::new(
                format!("points[{i}].height_m"),
                height,
                format!("within ±{MAX_HEIGHT_M} [m]"),
            ));
        }
        if let Some(prev) = previous
            && distance < prev + MIN_POINT_SPACING_M
        {
            return Err(InvalidValue::new(
                format!("points[{i}].distance_m"),
                distance,
                format!(
                    "> points[{}].distance_m = {prev} [m] (distances strictly increasing), at \
                     least 1e-6 m apart",
                    i - 1
                ),
            ));
        }
        previous = Some(distance);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_reproduces_a_cubic_exactly() {
        // p(x) = x³ − 2x² + 0.5x + 1 on [1, 1.5].
        let p = |x: f64| x * x * x - 2.0 * x * x + 0.5 * x + 1.0;
        let dp = |x: f64| 3.0 * x * x - 4.0 * x + 0.5;
        let (x0, x1) = (1.0, 1.5);
        for k in 0..=10 {
            let t = f64::from(k) / 10.0;
            let x = x0 + t * (x1 - x0);
            let (h, d) = hermite(p(x0), dp(x0), p(x1), dp(x1), x1 - x0, t);
            assert!((h - p(x)).abs() < 1e-14, "t = {t}");
            assert!((d - dp(x)).abs() < 1e-13, "t = {t}");
        }
    }

    #[test]
    fn a_measured_step_stays_a_step() {
        // issue 11: the three-point cubic made this 1 cm step a 22.5 m hill
        let points = [(0.0, 0.0), (10.0, 0.0), (10.01, 0.01), (100.0, 0.01)];
        let road = RoadSpec::Measured {
            points: points.to_vec(),
        }
        .build()
        .unwrap();
        for k in 0..=200_000 {
            let s = 110.0 * f64::from(k) / 200_000.0 - 5.0;
            let (h, _) = road.profile(s);
            assert!((0.0..=0.01 + 1e-17).contains(&h), "h({s}) = {h}");
        }
        // the slope is the derivative of the height
        for s in [5.0, 10.002, 10.005, 10.0099, 50.0] {
            let d = 1e-7;
            let fd = (road.profile(s + d).0 - road.profile(s - d).0) / (2.0 * d);
            let slope = road.profile(s).1;
            assert!(
                (fd - slope).abs() < 1e-5 * (1.0 + slope.abs()),
                "s = {s}: {fd} vs {slope}"
            );
        }
    }

    #[test]
    fn measured_rows_are_bounded() {
        let bad = |points: Vec<(f64, f64)>| RoadSpec::Measured { points }.build().unwrap_err();
        assert_eq!(
            bad(vec![(0.0, 0.0), (1.0, 2e4)]).field,
            "points[1].height_m"
        );
        assert_eq!(
            bad(vec![(0.0, 0.0), (2e7, 0.0)]).field,
            "points[1].distance_m"
        );
        let e = bad(vec![(0.0, 0.0), (1e-9, 0.0)]);
        assert!(
            e.field == "points[1].distance_m" && e.allowed.contains("1e-6 m apart"),
            "{e}"
        );
    }

    #[test]
    fn overlap_rules() {
        assert!(overlaps((0.0, 2.0), (1.0, 3.0)));
        assert!(!overlaps((0.0, 2.0), (2.0, 3.0)), "touching is fine");
        assert!(overlaps((1.0, 1.0), (0.0, 2.0)), "sharp step inside a bump");
        assert!(!overlaps((2.0, 2.0), (0.0, 2.0)), "sharp step at the end");
        assert!(
            overlaps((1.0, 1.0), (1.0, 1.0)),
            "two sharp steps at one place"
        );
        assert!(!overlaps((1.0, 1.0), (1.5, 1.5)));
    }
}
