//! Obstacle courses: kerbs, bumps, potholes, cleats and blocks on a level road, as data
//! (`ObstacleSpec`, `Course`), their validation, and the undisturbed road profile at the
//! wheel's mid-plane that the ODE path's point follower reads ([`Road`]). The rapier obstacle
//! path ([`crate::obstacle`]) builds its colliders from the same course.
//!
//! Coordinates: X [m] along the road from the course start, heights [m] positive up from the
//! ground level at X = 0; every obstacle spans the road width (`width_m`, Z) except the block,
//! centred on the wheel's mid-plane.

use damper::InvalidValue;
use serde::{Deserialize, Serialize};

use crate::road::Road;

/// One obstacle on the course. `position_m` is the X [m] of its first edge met by the wheel
/// (for a kerb, its face); every obstacle spans the whole road width except the block, which
/// is centred on the wheel's mid-plane. Heights are from the local ground level (which
/// kerbs raise or lower for the rest of the course).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleSpec {
    /// A step up: the ground is `height_m` higher from `position_m` on.
    KerbUp {
        /// X of the kerb face [m].
        #[schemars(range(min = 0.0, max = MAX_COURSE_M))]
        position_m: f64,
        /// Step height [m] (> 0).
        #[schemars(range(min = OBSTACLE_SIZE_M.0, max = OBSTACLE_SIZE_M.1))]
        height_m: f64,
    },
    /// A step down: the ground is `height_m` lower from `position_m` on.
    KerbDown {
        /// X of the kerb face [m].
        #[schemars(range(min = 0.0, max = MAX_COURSE_M))]
        position_m: f64,
        /// Step height [m] (> 0).
        #[schemars(range(min = OBSTACLE_SIZE_M.0, max = OBSTACLE_SIZE_M.1))]
        height_m: f64,
    },
    /// A speed bump `h(s) = H (1 − cos(2π s / L)) / 2` for `0 ≤ s ≤ L`, `s = x − position_m`.
    CosineBump {
        /// X where the bump starts [m].
        #[schemars(range(min = 0.0, max = MAX_COURSE_M))]
        position_m: f64,
        /// Length along the road, L [m] (> 0).
        #[schemars(range(min = OBSTACLE_LENGTH_M.0, max = OBSTACLE_LENGTH_M.1))]
        length_m: f64,
        /// Height, H [m] (> 0).
        #[schemars(range(min = OBSTACLE_SIZE_M.0, max = OBSTACLE_SIZE_M.1))]
        height_m: f64,
    },
    /// A trapezoidal speed bump: ramp up over `ramp_length_m`, flat top, ramp down.
    TrapezoidBump {
        /// X where the bump starts [m].
        #[schemars(range(min = 0.0, max = MAX_COURSE_M))]
        position_m: f64,
        /// Total length along the road, ramps included [m] (> 0).
        #[schemars(range(min = OBSTACLE_LENGTH_M.0, max = OBSTACLE_LENGTH_M.1))]
        length_m: f64,
        /// Height of the flat top [m] (> 0).
        #[schemars(range(min = OBSTACLE_SIZE_M.0, max = OBSTACLE_SIZE_M.1))]
        height_m: f64,
        /// Length of each ramp along the road [m] (> 0, at most half the length).
        #[schemars(range(min = OBSTACLE_LENGTH_M.0, max = OBSTACLE_LENGTH_M.1))]
        ramp_length_m: f64,
    },
    /// A pothole with vertical edges: the ground is `depth_m` lower over `length_m`.
    Pothole {
        /// X of the leading edge [m].
        #[schemars(range(min = 0.0, max = MAX_COURSE_M))]
        position_m: f64,
        /// Length along the road [m] (> 0).
        #[schemars(range(min = OBSTACLE_LENGTH_M.0, max = OBSTACLE_LENGTH_M.1))]
        length_m: f64,
        /// Depth [m] (> 0).
        #[schemars(range(min = OBSTACLE_SIZE_M.0, max = OBSTACLE_SIZE_M.1))]
        depth_m: f64,
    },
    /// A cleat: a rectangular bar across the road.
    Cleat {
        /// X of its leading face [m].
        #[schemars(range(min = 0.0, max = MAX_COURSE_M))]
        position_m: f64,
        /// Length along the road [m] (> 0).
        #[schemars(range(min = OBSTACLE_LENGTH_M.0, max = OBSTACLE_LENGTH_M.1))]
        length_m: f64,
        /// Height [m] (> 0).
        #[schemars(range(min = OBSTACLE_SIZE_M.0, max = OBSTACLE_SIZE_M.1))]
        height_m: f64,
    },
    /// A rectangular block (length × width × height), centred on the wheel's mid-plane.
    Block {
        /// X of its leading face [m].
        #[schemars(range(min = 0.0, max = MAX_COURSE_M))]
        position_m: f64,
        /// Length along the road [m] (> 0).
        #[schemars(range(min = OBSTACLE_LENGTH_M.0, max = OBSTACLE_LENGTH_M.1))]
        length_m: f64,
        /// Width across the road [m] (> 0, at most the road width).
        #[schemars(range(min = OBSTACLE_LENGTH_M.0, max = OBSTACLE_LENGTH_M.1))]
        width_m: f64,
        /// Height [m] (> 0).
        #[schemars(range(min = OBSTACLE_SIZE_M.0, max = OBSTACLE_SIZE_M.1))]
        height_m: f64,
    },
}

impl ObstacleSpec {
    /// Kind as written in the `type` key.
    pub fn kind(&self) -> &'static str {
        match self {
            ObstacleSpec::KerbUp { .. } => "kerb_up",
            ObstacleSpec::KerbDown { .. } => "kerb_down",
            ObstacleSpec::CosineBump { .. } => "cosine_bump",
            ObstacleSpec::TrapezoidBump { .. } => "trapezoid_bump",
            ObstacleSpec::Pothole { .. } => "pothole",
            ObstacleSpec::Cleat { .. } => "cleat",
            ObstacleSpec::Block { .. } => "block",
        }
    }

    /// X of the first edge [m].
    pub fn position_m(&self) -> f64 {
        match *self {
            ObstacleSpec::KerbUp { position_m, .. }
            | ObstacleSpec::KerbDown { position_m, .. }
            | ObstacleSpec::CosineBump { position_m, .. }
            | ObstacleSpec::TrapezoidBump { position_m, .. }
            | ObstacleSpec::Pothole { position_m, .. }
            | ObstacleSpec::Cleat { position_m, .. }
            | ObstacleSpec::Block { position_m, .. } => position_m,
        }
    }

    /// Length along the road [m] (0 for a kerb).
    pub fn length_m(&self) -> f64 {
        match *self {
            ObstacleSpec::KerbUp { .. } | ObstacleSpec::KerbDown { .. } => 0.0,
            ObstacleSpec::CosineBump { length_m, .. }
            | ObstacleSpec::TrapezoidBump { length_m, .. }
            | ObstacleSpec::Pothole { length_m, .. }
            | ObstacleSpec::Cleat { length_m, .. }
            | ObstacleSpec::Block { length_m, .. } => length_m,
        }
    }

    /// Change of the ground level it leaves behind [m] (kerbs only).
    fn level_step(&self) -> f64 {
        match *self {
            ObstacleSpec::KerbUp { height_m, .. } => height_m,
            ObstacleSpec::KerbDown { height_m, .. } => -height_m,
            _ => 0.0,
        }
    }

    /// Height above the local ground level at `s = x − position_m` inside the obstacle,
    /// `0 ≤ s < length` [m] (kerbs: 0; pothole: negative).
    pub(crate) fn height_at(&self, s: f64) -> (f64, f64) {
        match *self {
            ObstacleSpec::CosineBump {
                length_m, height_m, ..
            } => {
                let k = std::f64::consts::TAU / length_m;
                let (sn, cs) = (k * s).sin_cos();
                (0.5 * height_m * (1.0 - cs), 0.5 * height_m * k * sn)
            }
            ObstacleSpec::TrapezoidBump {
                length_m,
                height_m,
                ramp_length_m,
                ..
            } => {
                let slope = height_m / ramp_length_m;
                if s < ramp_length_m {
                    (slope * s, slope)
                } else if s > length_m - ramp_length_m {
                    (slope * (length_m - s), -slope)
                } else {
                    (height_m, 0.0)
                }
            }
            ObstacleSpec::Pothole { depth_m, .. } => (-depth_m, 0.0),
            ObstacleSpec::Cleat { height_m, .. } | ObstacleSpec::Block { height_m, .. } => {
                (height_m, 0.0)
            }
            ObstacleSpec::KerbUp { .. } | ObstacleSpec::KerbDown { .. } => (0.0, 0.0),
        }
    }

    fn validate(&self, i: usize, road_width_m: f64) -> Result<(), InvalidValue> {
        let f = |name: &str| format!("obstacles[{i}].{name}");
        let position = self.position_m();
        if !(position.is_finite() && position >= 0.0) {
            return Err(InvalidValue::new(
                f("position_m"),
                position,
                "a finite X >= 0 [m] (distance from the course start)",
            ));
        }
        // a size: positive, and at most what a wheel can meet (a kerb of 1e6 m ended in
        // "piston left the cylinder"; 1e-300 stalled the contact)
        let pos = |name: &str, v: f64| -> Result<(), InvalidValue> {
            let (lo, hi) = if matches!(name, "length_m" | "ramp_length_m" | "width_m") {
                OBSTACLE_LENGTH_M
            } else {
                OBSTACLE_SIZE_M
            };
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(InvalidValue::new(
                    f(name),
                    damper::error::positive_value(v),
                    format!("a size from {lo:e} to {hi} m"),
                ))
            }
        };
        match *self {
            ObstacleSpec::KerbUp { height_m, .. } | ObstacleSpec::KerbDown { height_m, .. } => {
                pos("height_m", height_m)
            }
            ObstacleSpec::CosineBump {
                length_m, height_m, ..
            }
            | ObstacleSpec::Cleat {
                length_m, height_m, ..
            } => {
                pos("length_m", length_m)?;
                pos("height_m", height_m)
            }
            ObstacleSpec::TrapezoidBump {
                length_m,
                height_m,
                ramp_length_m,
                ..
            } => {
                pos("length_m", length_m)?;
                pos("height_m", height_m)?;
                pos("ramp_length_m", ramp_length_m)?;
                if ramp_length_m > 0.5 * length_m {
                    return Err(InvalidValue::new(
                        f("ramp_length_m"),
                        ramp_length_m,
                        format!(
                            "a ramp of at most half the bump length, <= {} m",
                            0.5 * length_m
                        ),
                    ));
                }
                Ok(())
            }
            ObstacleSpec::Pothole {
                length_m, depth_m, ..
            } => {
                pos("length_m", length_m)?;
                pos("depth_m", depth_m)
            }
            ObstacleSpec::Block {
                length_m,
                width_m,
                height_m,
                ..
            } => {
                pos("length_m", length_m)?;
                pos("width_m", width_m)?;
                pos("height_m", height_m)?;
                if width_m > road_width_m {
                    return Err(InvalidValue::new(
                        f("width_m"),
                        width_m,
                        format!("a width of at most the road width, <= {road_width_m} m"),
                    ));
                }
                Ok(())
            }
        }
    }
}

fn default_road_width() -> f64 {
    2.0
}

/// A course: flat ground at height 0 from X = 0 to `length_m`, plus obstacles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Course {
    /// Length of the ground along X from the start [m] (> 0). The hub must stay at least a
    /// wheel radius inside it.
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_COURSE_M))]
    pub length_m: f64,
    /// Width of the road across Z [m] (default 2; at least the tyre width).
    #[serde(default = "default_road_width")]
    #[schemars(range(min = COURSE_WIDTH_M.0, max = COURSE_WIDTH_M.1))]
    pub width_m: f64,
    /// The obstacles; they must not overlap along X (touching is fine).
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
}

/// Longest course [m]: 100 km. The rapier world holds the course in absolute coordinates: a
/// kerb strike's metrics move by 1e-13 relative on a 10 km course, 8e-13 on 100 km, 2e-11 on
/// 1000 km, and by 75 % on 1e20 m.
pub const MAX_COURSE_M: f64 = 1e5;

/// The range of a course's road width [m]: 1 cm to 100 m (a lane is 3.5 m).
pub const COURSE_WIDTH_M: (f64, f64) = (0.01, 100.0);

/// The range of an obstacle's height or depth [m]: 1 µm to 2 m (a kerb is 0.1–0.2 m; a
/// wheel of 0.3 m radius climbs nothing near 2 m).
pub const OBSTACLE_SIZE_M: (f64, f64) = (1e-6, 2.0);

/// The range of an obstacle's length along the road, or a block's width across it [m]: 1 µm
/// to 10 km (a block's width is also at most the road's).
pub const OBSTACLE_LENGTH_M: (f64, f64) = (1e-6, 1e4);

/// Most obstacles of a course (10 000; their overlaps are checked pairwise).
pub const MAX_OBSTACLES: usize = 10_000;

impl Course {
    /// Flat ground of `length_m` with the given obstacles and the default width.
    pub fn new(length_m: f64, obstacles: Vec<ObstacleSpec>) -> Self {
        Self {
            length_m,
            width_m: default_road_width(),
            obstacles,
        }
    }

    /// Checks every field: sizes positive, obstacles inside the course and not overlapping
    /// (the error names both indices).
    pub fn validate(&self) -> Result<(), InvalidValue> {
        if !(self.length_m.is_finite() && self.length_m > 0.0 && self.length_m <= MAX_COURSE_M) {
            return Err(InvalidValue::new(
                "length_m",
                damper::error::positive_value(self.length_m),
                format!(
                    "a length > 0 and at most {MAX_COURSE_M:e} m (100 km: the course's \
                     geometry is held in absolute coordinates, and a course of 1e20 m moved \
                     a kerb strike's peaks by 75 %)"
                ),
            ));
        }
        let (lo, hi) = COURSE_WIDTH_M;
        if !(self.width_m.is_finite() && self.width_m >= lo && self.width_m <= hi) {
            return Err(InvalidValue::new(
                "width_m",
                damper::error::positive_value(self.width_m),
                format!("a road width from {lo} to {hi} m"),
            ));
        }
        if self.obstacles.len() > MAX_OBSTACLES {
            return Err(InvalidValue::new(
                "obstacles",
                format!("{} obstacles", self.obstacles.len()),
                format!("at most {MAX_OBSTACLES} obstacles (their overlaps are checked pairwise)"),
            ));
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate(i, self.width_m)?;
            let end = o.position_m() + o.length_m();
            if end > self.length_m {
                return Err(InvalidValue::new(
                    format!("obstacles[{i}].position_m"),
                    o.position_m(),
                    format!(
                        "a position that keeps the {} inside the course: position_m + length_m \
                         <= length_m = {} m",
                        o.kind(),
                        self.length_m
                    ),
                ));
            }
        }
        for j in 0..self.obstacles.len() {
            for i in 0..j {
                let (a, b) = (&self.obstacles[i], &self.obstacles[j]);
                let (a0, a1) = (a.position_m(), a.position_m() + a.length_m());
                let (b0, b1) = (b.position_m(), b.position_m() + b.length_m());
                // open intervals overlap; a kerb (zero length) overlaps what spans it, and
                // two kerbs at one X overlap
                let overlap = if a1 > a0 && b1 > b0 {
                    a0 < b1 && b0 < a1
                } else if a1 > a0 {
                    a0 < b0 && b0 < a1
                } else if b1 > b0 {
                    b0 < a0 && a0 < b1
                } else {
                    a0 == b0
                };
                if overlap {
                    return Err(InvalidValue::new(
                        format!("obstacles[{j}].position_m"),
                        b0,
                        format!(
                            "a {} that does not overlap obstacles[{i}] (a {} from {a0} m to \
                             {a1} m): obstacles[{j}] must end at or before {a0} m or start at \
                             or after {a1} m",
                            b.kind(),
                            a.kind()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Ground level at `x` [m] from the kerbs before it (a kerb at `x` counts).
    pub(crate) fn level(&self, x: f64) -> f64 {
        self.obstacles
            .iter()
            .filter(|o| o.position_m() <= x)
            .map(ObstacleSpec::level_step)
            .sum()
    }

    /// The undisturbed road profile at the wheel's mid-plane: height [m] and slope [–] at
    /// `x` [m]. Steps (kerbs, pothole and cleat edges) are right-continuous and have slope
    /// 0: the point follower of the ODE path sees them as instantaneous jumps.
    pub fn profile(&self, x: f64) -> (f64, f64) {
        let mut h = self.level(x);
        let mut slope = 0.0;
        for o in &self.obstacles {
            let s = x - o.position_m();
            if s >= 0.0 && s < o.length_m() {
                let (dh, ds) = o.height_at(s);
                h += dh;
                slope += ds;
            }
        }
        (h, slope)
    }
}

impl Road for Course {
    /// The undisturbed profile ([`Course::profile`]), for the ODE path's point follower.
    fn profile(&self, s: f64) -> (f64, f64) {
        Course::profile(self, s)
    }

    /// The shortest obstacle the road returns from (a bump, pothole, cleat or block);
    /// kerbs change the level for good.
    fn shortest_feature_m(&self) -> Option<f64> {
        self.obstacles
            .iter()
            .map(ObstacleSpec::length_m)
            .filter(|&l| l > 0.0)
            .reduce(f64::min)
    }
}
