//! How far a body's points can move during part of a straight joint-space motion, relative to
//! what it is checked against: the two bounds of [`super::motion`], per mover (a body and the
//! joints that move it relative to the other member of a pair).
//!
//! Per motion, [`EdgeBounds`] holds what does not depend on the pose: `|dq|`, the global
//! sweep `S` and the lever growth `B` of each mover. Per examined pose, [`Snapshot`] holds the
//! link poses, the joint axes and, computed only for the bodies that are looked at, the body's
//! sphere centre and its lever on every joint; a mover's rate `A` is then a sum of six terms.

use nalgebra::Isometry3;
use parry3d_f64::glamx::DVec3;
use parry3d_f64::math::Pose;

use super::{Body, CollisionWorld, MAX_BODIES, MAX_LINKS};
use crate::cell::shape::{Aabb, Obb, pose_from_iso};
use crate::kinematics::JointVector;

/// The pose-independent terms of one motion.
pub(super) struct EdgeBounds {
    /// `|q1_j - q0_j|`, rad.
    pub dq: [f64; 6],
    /// Per mover, `S`: how far its body can move over the whole motion (t from 0 to 1).
    sweep: Vec<f64>,
    /// Per mover, `B`: how fast its levers can grow, per unit of the motion parameter.
    growth: Vec<f64>,
}

impl EdgeBounds {
    pub fn new(world: &CollisionWorld, q0: &JointVector, q1: &JointVector) -> EdgeBounds {
        let dq: [f64; 6] = std::array::from_fn(|j| (q1[j] - q0[j]).abs());
        let movers = &world.pairs.movers;
        let mut sweep = Vec::with_capacity(movers.len());
        let mut growth = Vec::with_capacity(movers.len());
        for m in movers {
            let body = &world.bodies[usize::from(m.body)];
            let (s, b) = sweep_and_growth(body, m.joints, &dq);
            sweep.push(s);
            growth.push(b);
        }
        EdgeBounds { dq, sweep, growth }
    }

    /// Whether mover `m` does not move at all in this motion.
    pub fn still(&self, m: usize) -> bool {
        self.sweep[m] <= 0.0
    }

    /// How far mover `m`'s body can move during a step `tau` of the motion parameter from a
    /// pose where its rate is `rate`: the better of the two bounds.
    pub fn movement(&self, m: usize, rate: f64, tau: f64) -> f64 {
        (self.sweep[m] * tau).min(tau * (rate + 0.5 * self.growth[m] * tau))
    }

    /// The longest step from a pose where mover `m` has rate `rate` during which it moves no
    /// more than `room` (the inverse of [`Self::movement`]).
    pub fn step(&self, m: usize, rate: f64, room: f64) -> f64 {
        let global = room / self.sweep[m];
        let (a, b) = (rate, self.growth[m]);
        let local = 2.0 * room / (a + (a * a + 2.0 * b * room).sqrt());
        global.max(local)
    }
}

/// `S` and `B` of `body` moved by the joints in `joints`.
fn sweep_and_growth(body: &Body, joints: u8, dq: &[f64; 6]) -> (f64, f64) {
    // the lever of joint j grows as the later joints move the body relative to its axis:
    // B = sum_j dq_j sum_{k > j} reach_k dq_k, summed from the last joint back
    let (mut later, mut growth) = (0.0, 0.0);
    for j in (0..6).rev().filter(|j| joints & (1 << j) != 0) {
        growth += dq[j] * later;
        later += body.reach_m_per_rad[j] * dq[j];
    }
    (later, growth)
}

/// A mover at one examined pose: what every examination of its pairs there needs.
#[derive(Debug, Clone, Copy)]
pub(super) struct MoverNow {
    /// `A`, metres per unit of the motion parameter.
    pub rate: f64,
    /// How far it can move before the end of the motion: a pair with this much room is done.
    pub to_finish: f64,
    /// How far it can move during a step of `cheap_step`.
    pub in_cheap_step: f64,
}

/// The arm at one configuration of the motion: link poses and joint axes, and per body, on
/// demand, its sphere centre, levers and bounding boxes. Reused from pose to pose (only the
/// "computed" bits are cleared), so an examined pose costs one FK and the bodies looked at.
pub(super) struct Snapshot {
    links: [Pose; MAX_LINKS],
    /// Each joint's axis in the cell frame: a point on it and its unit direction.
    axes: [(DVec3, DVec3); 6],
    /// Bit `i`: `centre[i]` and `moment[i]` are computed for this pose.
    levers_ready: u32,
    /// Bit `i`: `obb[i]` and `aabb[i]` are computed for this pose.
    boxes_ready: u32,
    centre: [DVec3; MAX_BODIES],
    /// Per joint, the body's lever on it times `|dq_j|` (metres per unit of the motion).
    moment: [[f64; 6]; MAX_BODIES],
    obb: [Obb; MAX_BODIES],
    aabb: [Aabb; MAX_BODIES],
    /// The motion parameter of this pose.
    t: f64,
    /// Per mover, its terms and the pose count when they were computed.
    movers: Vec<(MoverNow, u32)>,
    /// Poses set so far (1 for the first).
    stamp: u32,
    cheap_step: f64,
}

impl Snapshot {
    /// A snapshot for the movers of `world`; `cheap_step` as in [`MoverNow::in_cheap_step`].
    pub fn new(world: &CollisionWorld, cheap_step: f64) -> Box<Snapshot> {
        let empty_obb = Obb {
            centre: DVec3::ZERO,
            axes: parry3d_f64::glamx::DMat3::IDENTITY,
            half: DVec3::ZERO,
        };
        Box::new(Snapshot {
            links: [Pose::IDENTITY; MAX_LINKS],
            axes: [(DVec3::ZERO, DVec3::Z); 6],
            levers_ready: 0,
            boxes_ready: 0,
            centre: [DVec3::ZERO; MAX_BODIES],
            moment: [[0.0; 6]; MAX_BODIES],
            obb: [empty_obb; MAX_BODIES],
            aabb: [Aabb::of_obb(&empty_obb); MAX_BODIES],
            t: 0.0,
            movers: vec![
                (
                    MoverNow {
                        rate: 0.0,
                        to_finish: 0.0,
                        in_cheap_step: 0.0,
                    },
                    0
                );
                world.pairs.movers.len()
            ],
            stamp: 0,
            cheap_step,
        })
    }

    /// Moves the snapshot to configuration `q` of `world`, at parameter `t` of the motion.
    pub fn set(&mut self, world: &CollisionWorld, q: &JointVector, t: f64) {
        self.t = t;
        self.stamp += 1;
        let mut frames = [Isometry3::identity(); MAX_LINKS];
        let n = world.chain.link_names().len().min(MAX_LINKS);
        world.chain.fk_links(q, &mut frames[..n]);
        for (pose, frame) in self.links.iter_mut().zip(&frames[..n]) {
            *pose = pose_from_iso(frame);
        }
        for (axis, &(link, point, dir)) in self.axes.iter_mut().zip(&world.joint_axes) {
            let pose = &self.links[link];
            *axis = (pose.transform_point(point), pose.rotation * dir);
        }
        self.levers_ready = 0;
        self.boxes_ready = 0;
    }

    /// `T_base_body` of body `b`.
    pub fn pose(&self, world: &CollisionWorld, b: usize) -> &Pose {
        &self.links[world.bodies[b].link]
    }

    /// Body `b`'s bounding sphere centre in the cell frame.
    pub fn centre(&mut self, world: &CollisionWorld, edge: &EdgeBounds, b: usize) -> DVec3 {
        self.levers(world, edge, b);
        self.centre[b]
    }

    /// Mover `m` at this pose; `A` is its levers times `|dq|`, summed over its joints.
    pub fn mover(&mut self, world: &CollisionWorld, edge: &EdgeBounds, m: usize) -> MoverNow {
        let (now, stamp) = self.movers[m];
        if stamp == self.stamp {
            return now;
        }
        let mover = world.pairs.movers[m];
        let b = usize::from(mover.body);
        self.levers(world, edge, b);
        let rate = (0..6)
            .filter(|j| mover.joints & (1 << j) != 0)
            .map(|j| self.moment[b][j])
            .sum();
        let now = MoverNow {
            rate,
            to_finish: edge.movement(m, rate, 1.0 - self.t),
            in_cheap_step: edge.movement(m, rate, self.cheap_step),
        };
        self.movers[m] = (now, self.stamp);
        now
    }

    fn levers(&mut self, world: &CollisionWorld, edge: &EdgeBounds, b: usize) {
        if self.levers_ready & (1 << b) != 0 {
            return;
        }
        self.levers_ready |= 1 << b;
        let body = &world.bodies[b];
        let centre = self.links[body.link].transform_point(body.sphere_centre);
        self.centre[b] = centre;
        for j in 0..6 {
            self.moment[b][j] = if world.joint_links[j] <= body.link {
                let (point, dir) = self.axes[j];
                let off = centre - point;
                ((off - dir * off.dot(dir)).length() + body.sphere_radius_m) * edge.dq[j]
            } else {
                0.0
            };
        }
    }

    /// Body `b`'s oriented and axis-aligned bounding boxes in the cell frame.
    pub fn boxes(&mut self, world: &CollisionWorld, b: usize) -> (&Obb, &Aabb) {
        if self.boxes_ready & (1 << b) == 0 {
            self.boxes_ready |= 1 << b;
            let body = &world.bodies[b];
            self.obb[b] = Obb::of_box(&self.links[body.link], &body.local_box);
            self.aabb[b] = Aabb::of_obb(&self.obb[b]);
        }
        (&self.obb[b], &self.aabb[b])
    }
}
