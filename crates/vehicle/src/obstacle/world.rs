//! The rapier world of the obstacle path: the road's colliders and the wheel's body, the
//! wheel's advance over a physics step and the tyre force from the shape queries of its
//! mid-plane section (the module doc of [`super`], "Tyre force" and "Time stepping").

use rapier3d_f64::parry::query;
use rapier3d_f64::prelude::*;

use crate::params::QuarterCarParams;
use crate::road::course::Course;

/// Tyre force of one wheel pose.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct TyreForce {
    /// Longitudinal force on the wheel [N], positive forward.
    pub(super) fx: f64,
    /// Vertical force on the wheel [N], positive up.
    pub(super) fy: f64,
    /// Colliders in contact with a positive force.
    pub(super) contacts: usize,
}

/// The rapier world holding the road and the wheel.
pub(super) struct World {
    pipeline: PhysicsPipeline,
    params: IntegrationParameters,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    pub(super) bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    pub(super) wheel: RigidBodyHandle,
    /// The wheel's mid-plane section, the shape of the contact queries.
    section: Ball,
    road: Vec<(ColliderHandle, Aabb)>,
}

impl World {
    /// The rapier world of the obstacle path: the course's colliders, and the wheel's body
    /// (mass `m_u`, moving in the x–y plane without rotating) with its massless tyre, its hub
    /// at `(x0, hub_y)` [m] moving at `speed_m_s` [m/s]; set up by a zero step.
    pub(super) fn new(
        course: &Course,
        p: &QuarterCarParams,
        x0: f64,
        hub_y: f64,
        speed_m_s: f64,
        dt: f64,
    ) -> Self {
        let radius = p.wheel_radius_m;
        let mu = p.unsprung_mass_kg;
        let mut colliders = ColliderSet::new();
        let road = course.colliders(&mut colliders);
        let mut bodies = RigidBodySet::new();
        let wheel = bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(x0, hub_y, 0.0))
                .linvel(Vector::new(speed_m_s, 0.0, 0.0))
                .enabled_translations(true, true, false)
                .lock_rotations()
                .additional_mass(mu)
                .can_sleep(false)
                .build(),
        );
        // the tyre: axis along Z (rapier's cylinder axis is local Y, turned +90° about X);
        // massless (the body carries m_u); no collision or solver groups: rapier never builds a
        // contact for it
        colliders.insert_with_parent(
            ColliderBuilder::cylinder(0.5 * p.wheel_width_m, radius)
                .rotation(Vector::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0))
                .density(0.0)
                .collision_groups(InteractionGroups::none())
                .solver_groups(InteractionGroups::none())
                .build(),
            wheel,
            &mut bodies,
        );
        let params_rapier = IntegrationParameters {
            dt,
            // no constraint to solve: one substep makes the force integration plain
            // semi-implicit Euler, like the sprung mass's
            num_solver_iterations: 1,
            ..IntegrationParameters::default()
        };
        let mut world = World {
            pipeline: PhysicsPipeline::new(),
            params: params_rapier,
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            bodies,
            colliders,
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            wheel,
            section: Ball::new(radius),
            road,
        };
        // a zero step applies the set-up (collider poses) without moving anything
        let dt_saved = world.params.dt;
        world.params.dt = 0.0;
        world.step();
        world.params.dt = dt_saved;
        world
    }

    fn step(&mut self) {
        self.pipeline.step(
            Vector::ZERO,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            &(),
        );
    }

    /// One step `dt` [s] of the wheel at vertical acceleration `a_u` [m/s²] and forward
    /// speed `speed_m_s` [m/s]: what rapier's step does for this body (no contact pair, no
    /// joint, no gravity, rotations and Z locked, one solver iteration), `v += a Δt;
    /// x += v Δt`, without running the whole pipeline (broad and narrow phase, islands,
    /// solver set-up) for one free body: that was a quarter of the step's cost.
    pub(super) fn advance_wheel(&mut self, a_u: f64, speed_m_s: f64, dt: f64) {
        let body = &mut self.bodies[self.wheel];
        let vy = body.linvel().y + a_u * dt;
        let at = body.translation();
        body.set_linvel(Vector::new(speed_m_s, vy, 0.0), false);
        body.set_translation(
            Vector::new(at.x + speed_m_s * dt, at.y + vy * dt, 0.0),
            false,
        );
    }

    /// Tyre force at the wheel's current pose and velocity ([`super`]'s module doc, "Tyre force").
    pub(super) fn tyre_force(&self, kt: f64, ct: f64) -> TyreForce {
        let body = &self.bodies[self.wheel];
        let hub = body.translation();
        let vel = body.linvel();
        let mut out = TyreForce::default();
        for (h, road_aabb) in &self.road {
            let Some((depth, n)) =
                section_contact(&self.section, hub, &self.colliders[*h], road_aabb)
            else {
                continue;
            };
            let rate = -vel.dot(n);
            let f = (kt * depth + ct * rate).max(0.0);
            if f > 0.0 {
                out.contacts += 1;
                out.fx += f * n.x;
                out.fy += f * n.y;
            }
        }
        out
    }
}

/// Penetration depth [m] (> 0) and unit normal (from the road into the wheel) of the
/// wheel's mid-plane section — `section`, a ball of the wheel's radius centred on the hub
/// at `hub` — against the road collider `road` (bounding box `road_aabb`), if they overlap
/// ([`super`]'s module doc, "Contact query").
fn section_contact(
    section: &Ball,
    hub: Vector,
    road: &Collider,
    road_aabb: &Aabb,
) -> Option<(f64, Vector)> {
    let pose = Pose::from_translation(hub);
    if !section.compute_aabb(&pose).intersects(road_aabb) {
        return None;
    }
    let c = query::contact(&pose, section, road.position(), road.shape(), 0.0).ok()??;
    // normal1 points out of the wheel towards the road: the road pushes along −normal1
    (c.dist < 0.0).then(|| (-c.dist, -c.normal1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::course::ObstacleSpec;

    /// The ball section gives the cylinder's contact: over every obstacle kind, hub
    /// positions every 5 mm along the course at three tyre deflections, the depth and the
    /// normal of the two queries agree ([`super`]'s module doc, "Contact query").
    #[test]
    fn mid_plane_ball_contact_equals_the_cylinder_contact() {
        let (radius, width) = (0.3, 0.2);
        let course = Course::new(
            26.0,
            vec![
                ObstacleSpec::KerbUp {
                    position_m: 3.0,
                    height_m: 0.05,
                },
                ObstacleSpec::TrapezoidBump {
                    position_m: 6.0,
                    length_m: 2.0,
                    height_m: 0.06,
                    ramp_length_m: 0.5,
                },
                ObstacleSpec::Pothole {
                    position_m: 10.0,
                    length_m: 0.5,
                    depth_m: 0.05,
                },
                ObstacleSpec::Cleat {
                    position_m: 13.0,
                    length_m: 0.05,
                    height_m: 0.02,
                },
                // narrower than the tyre
                ObstacleSpec::Block {
                    position_m: 16.0,
                    length_m: 0.3,
                    width_m: 0.1,
                    height_m: 0.03,
                },
                ObstacleSpec::CosineBump {
                    position_m: 19.0,
                    length_m: 1.0,
                    height_m: 0.05,
                },
                ObstacleSpec::KerbDown {
                    position_m: 22.0,
                    height_m: 0.05,
                },
            ],
        );
        let mut set = ColliderSet::new();
        let road = course.colliders(&mut set);
        let ball = Ball::new(radius);
        let cylinder = Cylinder::new(0.5 * width, radius);
        let turn = Pose::rotation(Vector::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0));
        let (mut compared, mut worst_depth, mut worst_angle) = (0, 0.0_f64, 0.0_f64);
        for k in 0..=4600 {
            let x = 1.0 + 0.005 * f64::from(k);
            // the hub above the highest surface near x, pressed in by 5, 20 and 40 mm
            let top = (-50..=50)
                .map(|j| course.profile(x + f64::from(j) * 0.006).0)
                .fold(f64::MIN, f64::max);
            for deflection in [0.005, 0.02, 0.04] {
                let hub = Vector::new(x, top + radius - deflection, 0.0);
                let pose = Pose::from_translation(hub) * turn;
                for (h, aabb) in &road {
                    let c = &set[*h];
                    let from_ball = section_contact(&ball, hub, c, aabb);
                    let from_cylinder =
                        query::contact(&pose, &cylinder, c.position(), c.shape(), 0.0)
                            .unwrap()
                            .filter(|c| c.dist < 0.0)
                            .map(|c| (-c.dist, -c.normal1));
                    match (from_ball, from_cylinder) {
                        (Some((db, nb)), Some((dc, nc))) => {
                            compared += 1;
                            worst_depth = worst_depth.max((db - dc).abs());
                            worst_angle = worst_angle.max(nb.angle_between(nc));
                        }
                        (None, None) => {}
                        (b, c) => panic!("x = {x}, deflection {deflection}: {b:?} vs {c:?}"),
                    }
                }
            }
        }
        assert!(compared > 10_000, "{compared} contacts compared");
        assert!(worst_depth < 1e-9, "depths differ by {worst_depth} m");
        // the cylinder's EPA normal is converged to about 5e-5 rad at an edge; the ball's
        // is exact (below)
        assert!(worst_angle < 2e-4, "normals differ by {worst_angle} rad");

        // at the kerb corner (3.0 m, 0.05 m) the exact contact is radial from the corner
        let corner = Vector::new(3.0, 0.05, 0.0);
        let probe = corner + Vector::new(-0.1, 0.25, 0.0);
        let (h, aabb) = road
            .iter()
            .find(|(h, aabb)| {
                section_contact(&ball, probe, &set[*h], aabb).is_some_and(|(_, n)| n.x < -0.1)
            })
            .expect("the kerb's collider");
        for k in 1..40 {
            let a = 0.5 + 0.025 * f64::from(k); // direction from the corner, [rad] from −X
            let dist = radius - 0.001 * f64::from(k % 7 + 1);
            let hub = corner + Vector::new(-a.cos(), a.sin(), 0.0) * dist;
            let (depth, n) = section_contact(&ball, hub, &set[*h], aabb).expect("a contact");
            let exact = (hub - corner) / dist;
            assert!(
                (depth - (radius - dist)).abs() < 1e-12,
                "{depth} vs {}",
                radius - dist
            );
            assert!(n.angle_between(exact) < 1e-12, "{n:?} vs {exact:?}");
        }
    }
}
