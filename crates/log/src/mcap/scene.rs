//! The 3D scene of the log: the body box, the wheel and the road trail in every `/scene`
//! update, and the obstacle course once on its own topic ([`COURSE_TOPIC`]).

use super::*;

impl McapSink {
    /// The road line of `/scene` at distance `d` [m]: the trail behind (samples, one per
    /// update) up to [`ROAD_NEAR_M`] behind the wheel, then the road itself every
    /// [`ROAD_STEP_M`] from there to [`Self::road_ahead_m`] ahead, so that the road under and
    /// ahead of the wheel is drawn until the next update and after a seek (the trail alone
    /// ended at the wheel: at 20 m/s up to 2 m behind it between updates).
    pub(super) fn road_points(&self, d: f64) -> Vec<Point3> {
        let Some((road, _)) = &self.setup.road_ahead else {
            return self
                .trail
                .iter()
                .map(|&(x, z)| Point3 { x, y: 0.0, z })
                .collect();
        };
        let from = d - ROAD_NEAR_M;
        let mut points: Vec<Point3> = self
            .trail
            .iter()
            .filter(|&&(x, _)| x < from)
            .map(|&(x, z)| Point3 { x, y: 0.0, z })
            .collect();
        let n = ((ROAD_NEAR_M + self.road_ahead_m()) / ROAD_STEP_M).ceil() as usize;
        points.extend((0..=n).map(|i| {
            let x = from + i as f64 * ROAD_STEP_M;
            Point3 {
                x,
                y: 0.0,
                z: road.profile(x).0,
            }
        }));
        points
    }

    /// How far ahead of the wheel `/scene` draws the road [m]: what the wheel drives until two
    /// updates later, plus [`ROAD_VIEW_M`] (the 3D view's half-width and more).
    pub(super) fn road_ahead_m(&self) -> f64 {
        let speed = self.setup.road_ahead.as_ref().map_or(0.0, |r| r.1);
        2.0 * speed / METRICS_RATE_HZ.min(self.setup.sample_rate_hz) + ROAD_VIEW_M
    }

    pub(super) fn log_scene(&self, t: f64, (d, height): (f64, f64), ns: u64) {
        let r = self.setup.wheel_radius_m;
        let grey = Color {
            r: 0.5,
            g: 0.5,
            b: 0.5,
            a: 1.0,
        };
        let entity = |id: &str, frame: &str| SceneEntity {
            timestamp: Some(stamp(t)),
            frame_id: frame.into(),
            id: id.into(),
            frame_locked: true,
            ..SceneEntity::default()
        };
        let body = SceneEntity {
            cubes: vec![CubePrimitive {
                pose: Some(Pose {
                    position: Some(v3(0.0, 0.0, 0.0)),
                    orientation: Some(identity()),
                }),
                size: Some(v3(BODY_SIZE_M[0], BODY_SIZE_M[1], BODY_SIZE_M[2])),
                color: Some(Color {
                    r: 0.2,
                    g: 0.4,
                    b: 0.8,
                    a: 0.9,
                }),
            }],
            ..entity("body", "body")
        };
        // A cylinder's axis is its z axis: turned 90° about x, it is the wheel's axle (y).
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let wheel = SceneEntity {
            cylinders: vec![CylinderPrimitive {
                pose: Some(Pose {
                    position: Some(v3(0.0, 0.0, 0.0)),
                    orientation: Some(Quaternion {
                        x: h,
                        y: 0.0,
                        z: 0.0,
                        w: h,
                    }),
                }),
                size: Some(v3(2.0 * r, 2.0 * r, self.setup.wheel_width_m)),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(Color {
                    r: 0.1,
                    g: 0.1,
                    b: 0.1,
                    a: 1.0,
                }),
            }],
            ..entity("wheel", "wheel")
        };
        let road = SceneEntity {
            lines: vec![LinePrimitive {
                r#type: foxglove::messages::line_primitive::Type::LineStrip as i32,
                pose: Some(Pose {
                    position: Some(v3(0.0, 0.0, 0.0)),
                    orientation: Some(identity()),
                }),
                thickness: 0.02,
                scale_invariant: false,
                points: self.road_points(d),
                color: Some(grey),
                ..LinePrimitive::default()
            }],
            ..entity("road", "road")
        };
        // the EUSAMA plate (no road, no course): a plate under the wheel at its height
        let ground = if self.setup.road_ahead.is_none() && self.setup.course_profile.is_empty() {
            SceneEntity {
                cubes: vec![CubePrimitive {
                    pose: Some(Pose {
                        position: Some(v3(d, 0.0, height - 0.5 * PLATE_SIZE_M[2])),
                        orientation: Some(identity()),
                    }),
                    size: Some(v3(PLATE_SIZE_M[0], PLATE_SIZE_M[1], PLATE_SIZE_M[2])),
                    color: Some(Color {
                        r: 0.55,
                        g: 0.55,
                        b: 0.6,
                        a: 1.0,
                    }),
                }],
                ..entity("plate", "road")
            }
        } else {
            road
        };
        self.scene.log_with_time(
            &SceneUpdate {
                deletions: Vec::new(),
                entities: vec![body, wheel, ground],
            },
            ns,
        );
    }

    /// The obstacle course on [`COURSE_TOPIC`], once at the first sample: no lifetime, so it
    /// stays until deleted, and its message is the latest on the topic at any later time, the
    /// one Foxglove replays after a seek.
    pub(super) fn log_course(&self, t: f64, ns: u64) {
        let Some(channel) = &self.course else {
            return;
        };
        let course = SceneEntity {
            timestamp: Some(stamp(t)),
            frame_id: "road".into(),
            id: "course".into(),
            // locked to its frame: drawn with the current road → wheel transform, not the one
            // at its timestamp (t = 0), which the 3D panel may have dropped from its history
            // on a long log (the course vanished after a play once in six)
            frame_locked: true,
            lines: vec![LinePrimitive {
                r#type: foxglove::messages::line_primitive::Type::LineStrip as i32,
                pose: Some(Pose {
                    position: Some(v3(0.0, 0.0, 0.0)),
                    orientation: Some(identity()),
                }),
                thickness: 0.03,
                scale_invariant: false,
                points: (self.setup.course_profile.iter())
                    .map(|&(x, z)| Point3 { x, y: 0.0, z })
                    .collect(),
                color: Some(Color {
                    r: 0.9,
                    g: 0.6,
                    b: 0.1,
                    a: 1.0,
                }),
                ..LinePrimitive::default()
            }],
            ..SceneEntity::default()
        };
        channel.log_with_time(
            &SceneUpdate {
                deletions: Vec::new(),
                entities: vec![course],
            },
            ns,
        );
    }
}
