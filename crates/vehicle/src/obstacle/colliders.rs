//! The course's road as rapier colliders, for the obstacle path: each stretch of ground
//! between sharp edges one compound collider with the bumps on it, kerb faces, pothole edges,
//! cleats and blocks colliders of their own (the module doc of [`super`], "Tyre force").

use rapier3d_f64::prelude::*;

use crate::road::course::{Course, ObstacleSpec};

/// Width of a cosine-bump slice at most [m]: each slice's top is a chord of the cosine,
/// sagging by `κ Δx² / 8` (below 2 µm for a 2 cm × 4 m bump).
const MAX_SLICE_M: f64 = 0.02;

impl Course {
    /// Ground height without bumps, cleats and blocks (level and potholes) at `x` [m].
    fn profile_ground(&self, x: f64) -> f64 {
        let mut h = self.level(x);
        for o in &self.obstacles {
            if let ObstacleSpec::Pothole {
                position_m,
                length_m,
                depth_m,
            } = *o
                && x >= position_m
                && x < position_m + length_m
            {
                h -= depth_m;
            }
        }
        h
    }

    /// Lowest ground level of the course [m].
    fn min_level(&self) -> f64 {
        let mut xs: Vec<f64> = vec![0.0];
        for o in &self.obstacles {
            xs.push(o.position_m());
        }
        xs.iter()
            .map(|&x| self.profile_ground(x))
            .fold(0.0, f64::min)
    }

    /// Builds the road colliders (how they are split: [`super`]'s module doc, "Tyre force").
    pub(super) fn colliders(&self, set: &mut ColliderSet) -> Vec<(ColliderHandle, Aabb)> {
        let hz = 0.5 * self.width_m;
        let min_level = self.min_level();
        // thick enough that no wheel reaches its bottom
        let bottom = min_level - 2.0;
        let mut out = Vec::new();
        let mut add = |set: &mut ColliderSet, c: Collider| {
            let aabb = c.compute_aabb();
            out.push((set.insert(c), aabb));
        };
        // ground stretches between sharp level changes (kerbs, pothole edges); a margin of
        // ground before X = 0 and after the end keeps the wheel on the ground there
        let mut cuts: Vec<f64> = vec![-2.0, self.length_m + 2.0];
        for o in &self.obstacles {
            match o {
                ObstacleSpec::KerbUp { .. } | ObstacleSpec::KerbDown { .. } => {
                    cuts.push(o.position_m())
                }
                ObstacleSpec::Pothole { .. } => {
                    cuts.push(o.position_m());
                    cuts.push(o.position_m() + o.length_m());
                }
                _ => {}
            }
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        for w in cuts.windows(2) {
            let (x0, x1) = (w[0], w[1]);
            if x1 <= x0 {
                continue;
            }
            let mid = 0.5 * (x0 + x1);
            let top = self.profile_ground(mid);
            // the stretch's flat parts and the bumps on it, as one compound
            let mut parts: Vec<(Pose, SharedShape)> = Vec::new();
            let mut flat_from = x0;
            let mut bumps: Vec<&ObstacleSpec> = self
                .obstacles
                .iter()
                .filter(|o| {
                    matches!(
                        o,
                        ObstacleSpec::CosineBump { .. } | ObstacleSpec::TrapezoidBump { .. }
                    ) && o.position_m() >= x0
                        && o.position_m() < x1
                })
                .collect();
            bumps.sort_by(|a, b| a.position_m().total_cmp(&b.position_m()));
            let cuboid = |a: f64, b: f64, top: f64| {
                (
                    Pose::translation(0.5 * (a + b), 0.5 * (top + bottom), 0.0),
                    SharedShape::cuboid(0.5 * (b - a), 0.5 * (top - bottom), hz),
                )
            };
            for bump in bumps {
                let (b0, b1) = (bump.position_m(), bump.position_m() + bump.length_m());
                if b0 > flat_from {
                    parts.push(cuboid(flat_from, b0, top));
                }
                // slices between breakpoints, each a convex prism from the bottom to the
                // chord of the profile
                let mut xs = Vec::new();
                match *bump {
                    ObstacleSpec::TrapezoidBump { ramp_length_m, .. } => {
                        xs.extend([b0, b0 + ramp_length_m, b1 - ramp_length_m, b1]);
                        xs.dedup();
                    }
                    _ => {
                        let n = (bump.length_m() / MAX_SLICE_M).ceil().max(8.0) as usize;
                        xs.extend((0..=n).map(|k| b0 + bump.length_m() * k as f64 / n as f64));
                    }
                }
                for w in xs.windows(2) {
                    let (xa, xb) = (w[0], w[1]);
                    let ha = top + bump.height_at(xa - b0).0;
                    let hb = top + bump.height_at((xb - b0).min(bump.length_m())).0;
                    let hb = if xb >= b1 { top } else { hb };
                    let ha = if xa <= b0 { top } else { ha };
                    let pts: Vec<Vector> = [-hz, hz]
                        .iter()
                        .flat_map(|&z| {
                            [
                                Vector::new(xa, bottom, z),
                                Vector::new(xb, bottom, z),
                                Vector::new(xb, hb, z),
                                Vector::new(xa, ha, z),
                            ]
                        })
                        .collect();
                    if let Some(s) = SharedShape::convex_hull(&pts) {
                        parts.push((Pose::IDENTITY, s));
                    }
                }
                flat_from = b1;
            }
            if x1 > flat_from {
                parts.push(cuboid(flat_from, x1, top));
            }
            let c = if parts.len() == 1 {
                let (pose, shape) = parts.pop().expect("one part");
                ColliderBuilder::new(shape).position(pose).build()
            } else {
                ColliderBuilder::new(SharedShape::compound(parts)).build()
            };
            add(set, c);
        }
        // cleats and blocks: separate cuboids standing on the ground
        for o in &self.obstacles {
            let (len, width, height) = match *o {
                ObstacleSpec::Cleat {
                    length_m, height_m, ..
                } => (length_m, self.width_m, height_m),
                ObstacleSpec::Block {
                    length_m,
                    width_m,
                    height_m,
                    ..
                } => (length_m, width_m, height_m),
                _ => continue,
            };
            let x0 = o.position_m();
            let base = self.level(x0);
            let c = ColliderBuilder::cuboid(0.5 * len, 0.5 * height, 0.5 * width)
                .translation(Vector::new(x0 + 0.5 * len, base + 0.5 * height, 0.0))
                .build();
            add(set, c);
        }
        out
    }
}
