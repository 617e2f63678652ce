//! Parts dropped onto the light table, without rendering: where each one comes to rest and
//! how (see [`Placement`]). An arrangement depends only on the cell, the parameters and the
//! RNG, so its statistics (stable-pose frequencies, the share of each state) can be checked
//! over thousands of drops in well under a second.
//!
//! Not physics, plausibility: a part is placed flat, and when its footprint (the convex
//! outline of its hull seen from above) overlaps an earlier part's, it tips over that part:
//! turned about its far end until its hull clears every earlier hull (exact GJK tests), one
//! end on the table and one on the part below. When it cannot (dropped onto the middle of a
//! part), it is tilted a few degrees and lifted until its lowest point is level with the
//! highest point of every part below it. Hulls never interpenetrate, so neither do meshes.
//! Leaning parts rest with their low end on the table and their high end on an inner wall
//! face; unsettled parts rest on their lowest vertex.

use nalgebra::{Isometry3, Point2, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{SimError, SimParams};
use crate::cell::collision::within;
use crate::cell::shape::pose_from_iso;
use crate::cell::{Cell, ConvexShape};

/// Position attempts for a leaning or unsettled part to land clear of the parts already
/// there (a part does not stay on top of a leaning or tumbling one) before it is stacked.
const CLEAR_ATTEMPTS: usize = 12;
/// Attempts to draw an orientation meeting the constraints of a leaning or unsettled part.
const ORIENTATION_ATTEMPTS: usize = 200;
/// Steepest tip of a part resting across another, degrees (beyond it the part is lifted
/// instead: it would slide off).
const MAX_ACROSS_DEG: f64 = 35.0;
/// Gap kept between the hulls of parts resting on each other, metres (a resting contact,
/// without ever interpenetrating).
const CLEARANCE_M: f64 = 1e-5;

/// One of the four inner wall faces, by the table-frame axis it closes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Wall {
    PlusX,
    MinusX,
    PlusY,
    MinusY,
}

impl Wall {
    pub const ALL: [Wall; 4] = [Wall::PlusX, Wall::MinusX, Wall::PlusY, Wall::MinusY];

    /// Unit normal of the face, pointing into the table (table frame, horizontal).
    pub fn inward(self) -> Vector3<f64> {
        match self {
            Wall::PlusX => -Vector3::x(),
            Wall::MinusX => Vector3::x(),
            Wall::PlusY => -Vector3::y(),
            Wall::MinusY => Vector3::y(),
        }
    }

    /// Distance of the face from the table centre, metres.
    pub fn distance(self, half_inner_m: [f64; 2]) -> f64 {
        match self {
            Wall::PlusX | Wall::MinusX => half_inner_m[0],
            Wall::PlusY | Wall::MinusY => half_inner_m[1],
        }
    }
}

/// How a part came to rest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placement {
    /// Dropped flat: in stable pose `pose` (drawn with the poses' probabilities), exactly as
    /// [`Cell::part_at`] places it when on the table; tipped over the parts it landed on, or
    /// tilted a few degrees and lifted onto them (see [`PlacedPart::rests_on`]).
    Flat { pose: usize },
    /// Low end on the table, high end against `wall`'s inner face.
    Leaning { wall: Wall },
    /// A random orientation away from every stable one, on its lowest vertex.
    Unsettled,
}

/// One part of an arrangement.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedPart {
    /// Table frame (origin at the centre of the backlit surface, z up).
    pub t_table_part: Isometry3<f64>,
    pub placement: Placement,
    /// The earlier parts whose footprint this part overlaps and which it rests on (tipped
    /// over them, or lifted above them); empty when it lies on the table alone.
    pub rests_on: Vec<usize>,
    /// Some hull point lies within the reference database's wall margin of a wall face.
    pub near_wall: bool,
}

/// Parts as they lie after one vibration of the table, in drop order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Arrangement {
    pub parts: Vec<PlacedPart>,
}

impl Arrangement {
    /// Whether part `i` is physically stacked: it rests on another part or another on it.
    pub fn stacked(&self, i: usize) -> bool {
        !self.parts[i].rests_on.is_empty() || self.parts.iter().any(|p| p.rests_on.contains(&i))
    }
}

/// What an arrangement needs of the cell, prepared once.
#[derive(Debug, Clone)]
pub struct Arranger {
    params: SimParams,
    /// Per stable pose: `T_table_part`, resting normal (part frame), cumulative probability.
    poses: Vec<(Isometry3<f64>, Vector3<f64>, f64)>,
    /// Per stable pose: direction (table-frame angle) of the part's longest horizontal extent
    /// at yaw 0, along which it leans against a wall end first.
    long_axis_rad: Vec<f64>,
    /// Convex hull vertices, part frame.
    hull: Vec<Point3<f64>>,
    /// The same hull for exact clearance tests.
    shape: std::sync::Arc<ConvexShape>,
    half_m: [f64; 2],
    wall_height_m: f64,
    wall_margin_m: f64,
}

impl Arranger {
    /// # Errors
    /// [`SimError::NoStablePoses`] for a part without stable poses; [`SimError::Parameter`]
    /// for parameters out of range (see [`SimParams::check`]).
    pub fn new(cell: &Cell, params: &SimParams) -> Result<Arranger, SimError> {
        params.check()?;
        let stable = &cell.part.stable_poses;
        if stable.is_empty() {
            return Err(SimError::NoStablePoses);
        }
        let total: f64 = stable.iter().map(|p| p.probability.max(0.0)).sum();
        let mut acc = 0.0;
        let poses = stable
            .iter()
            .map(|p| {
                acc += if total > 0.0 {
                    p.probability.max(0.0) / total
                } else {
                    1.0 / stable.len() as f64
                };
                (p.t_table_part, p.down_normal_part.normalize(), acc)
            })
            .collect();
        let hull: Vec<Point3<f64>> = cell
            .part
            .hull
            .vertices()
            .iter()
            .map(|v| Point3::new(v.x, v.y, v.z))
            .collect();
        let long_axis_rad = stable
            .iter()
            .map(|p| {
                let pts: Vec<_> = hull.iter().map(|v| p.t_table_part * v).collect();
                let mut best = (0.0, 0.0);
                for (i, a) in pts.iter().enumerate() {
                    for b in &pts[i + 1..] {
                        let d = (b - a).xy();
                        if d.norm_squared() > best.0 {
                            best = (d.norm_squared(), d.y.atan2(d.x));
                        }
                    }
                }
                best.1
            })
            .collect();
        let lt = &cell.file.light_table;
        Ok(Arranger {
            params: params.clone(),
            poses,
            long_axis_rad,
            hull,
            shape: cell.part.hull.clone(),
            half_m: [lt.inner_size_mm[0] * 0.5e-3, lt.inner_size_mm[1] * 0.5e-3],
            wall_height_m: lt.wall_height_mm * 1e-3,
            wall_margin_m: cell.file.reference_db.wall_margin_mm * 1e-3,
        })
    }

    /// The arrangement of image `index` of `seed` (its own RNG stream: any order, same parts).
    pub fn arrangement(&self, seed: u64, index: u64) -> Arrangement {
        self.arrange(&mut super::stream_rng(
            seed,
            index,
            super::Stream::Arrangement,
        ))
    }

    /// `params.parts` parts dropped one after the other.
    pub fn arrange(&self, rng: &mut ChaCha8Rng) -> Arrangement {
        let p = &self.params;
        let mut placed: Vec<Placed> = Vec::with_capacity(p.parts);
        for _ in 0..p.parts {
            let u: f64 = rng.random();
            let part = if u < p.leaning_fraction {
                self.leaning(rng, &placed)
            } else if u < p.leaning_fraction + p.unsettled_fraction {
                self.unsettled(rng, &placed)
            } else {
                None
            };
            let part = part.unwrap_or_else(|| self.flat(rng, &placed));
            placed.push(part);
        }
        Arrangement {
            parts: placed
                .into_iter()
                .map(|q| PlacedPart {
                    near_wall: self.near_wall(&q.points),
                    t_table_part: q.t,
                    placement: q.placement,
                    rests_on: q.rests_on,
                })
                .collect(),
        }
    }

    /// A stable pose index drawn with the poses' probabilities.
    fn draw_pose(&self, rng: &mut ChaCha8Rng) -> usize {
        let u: f64 = rng.random();
        self.poses
            .iter()
            .position(|p| u < p.2)
            .unwrap_or(self.poses.len() - 1)
    }

    fn flat(&self, rng: &mut ChaCha8Rng, placed: &[Placed]) -> Placed {
        let pose = self.draw_pose(rng);
        let yaw = rng.random_range(0.0..std::f64::consts::TAU);
        let oriented = Isometry3::rotation(Vector3::z() * yaw) * self.poses[pose].0;
        let onto = (!placed.is_empty() && rng.random::<f64>() < self.params.drop_on_part_fraction)
            .then(|| rng.random_range(0..placed.len()));
        let (x, y) = match onto {
            Some(j) => {
                // near the middle of the part it is dropped onto
                let c = placed[j].footprint.centre();
                let r = 0.5 * placed[j].footprint.radius(&c);
                let (a, d) = (
                    rng.random_range(0.0..std::f64::consts::TAU),
                    r * rng.random::<f64>().sqrt(),
                );
                let rel = self.relative_centre(&oriented);
                self.clamp_inside(
                    &oriented,
                    c.x + d * a.cos() - rel.x,
                    c.y + d * a.sin() - rel.y,
                )
            }
            None => {
                // a part does not stay on top of a leaning or tumbling one: try elsewhere
                let mut xy = self.uniform_position(rng, &oriented);
                for _ in 1..CLEAR_ATTEMPTS {
                    let fp = self
                        .placed(
                            Isometry3::translation(xy.0, xy.1, 0.0) * oriented,
                            Placement::Flat { pose },
                        )
                        .footprint;
                    if placed.iter().all(|q| {
                        matches!(q.placement, Placement::Flat { .. }) || !q.footprint.overlaps(&fp)
                    }) {
                        break;
                    }
                    xy = self.uniform_position(rng, &oriented);
                }
                xy
            }
        };
        let t = Isometry3::translation(x, y, 0.0) * oriented;
        self.settle(rng, t, Placement::Flat { pose }, placed)
    }

    fn leaning(&self, rng: &mut ChaCha8Rng, placed: &[Placed]) -> Option<Placed> {
        let p = &self.params;
        let min_angle = p.unsettled_min_deg.to_radians();
        for _ in 0..ORIENTATION_ATTEMPTS {
            let pose = self.draw_pose(rng);
            let wall = Wall::ALL[rng.random_range(0..4)];
            let n = wall.inward();
            // the long axis towards the wall (either end), give or take 25 degrees
            let flip = if rng.random::<bool>() {
                std::f64::consts::PI
            } else {
                0.0
            };
            let yaw = (-n.y).atan2(-n.x) - self.long_axis_rad[pose]
                + flip
                + rng.random_range(-25f64..25.0).to_radians();
            let r0 = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
                * self.poses[pose].0.rotation;
            // tilting about z x n lifts the wall side
            let axis = Unit::new_normalize(Vector3::z().cross(&n));
            let tilt = uniform(rng, p.lean_deg).to_radians();
            let rot = UnitQuaternion::from_axis_angle(&axis, tilt) * r0;
            if self.min_stable_angle(&rot) < min_angle {
                continue;
            }
            let rel: Vec<Point3<f64>> = self.hull.iter().map(|v| rot * v).collect();
            let out = |q: &Point3<f64>| -n.dot(&q.coords);
            let (wall_ward, z_min) = rel
                .iter()
                .fold((f64::NEG_INFINITY, f64::INFINITY), |(w, z), q| {
                    (w.max(out(q)), z.min(q.z))
                });
            let contact = rel
                .iter()
                .filter(|q| out(q) > wall_ward - 1e-4)
                .map(|q| q.z - z_min)
                .fold(0.0, f64::max);
            if contact > self.wall_height_m {
                continue;
            }
            let along = n.cross(&Vector3::z());
            let span = rel.iter().map(|q| along.dot(&q.coords));
            let (lo, hi) = span.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                (a.min(s), b.max(s))
            });
            let half_along = match wall {
                Wall::PlusX | Wall::MinusX => self.half_m[1],
                Wall::PlusY | Wall::MinusY => self.half_m[0],
            };
            for _ in 0..CLEAR_ATTEMPTS {
                let s = uniform(rng, [-half_along - lo, half_along - hi]);
                let pos = -n * (wall.distance(self.half_m) - wall_ward) + along * s
                    - Vector3::z() * z_min;
                let t = Isometry3::from_parts(Translation3::from(pos), rot);
                let cand = self.placed(t, Placement::Leaning { wall });
                if placed
                    .iter()
                    .all(|q| !q.footprint.overlaps(&cand.footprint))
                {
                    return Some(cand);
                }
            }
            return None;
        }
        None
    }

    fn unsettled(&self, rng: &mut ChaCha8Rng, placed: &[Placed]) -> Option<Placed> {
        let min_angle = self.params.unsettled_min_deg.to_radians();
        let rot = (0..ORIENTATION_ATTEMPTS)
            .map(|_| random_rotation(rng))
            .find(|r| self.min_stable_angle(r) >= min_angle)?;
        let oriented = Isometry3::from_parts(Translation3::identity(), rot);
        let z_min = self.lowest(&oriented);
        for _ in 0..CLEAR_ATTEMPTS {
            let (x, y) = self.uniform_position(rng, &oriented);
            let cand = self.placed(
                Isometry3::translation(x, y, -z_min) * oriented,
                Placement::Unsettled,
            );
            if placed
                .iter()
                .all(|q| !q.footprint.overlaps(&cand.footprint))
            {
                return Some(cand);
            }
        }
        None
    }

    /// Where a flat part `t` whose footprint overlaps earlier parts comes to rest: on the
    /// table, when its hull clears theirs after all (tucked under an overhang); else resting
    /// across them ([`Self::rest_across`]); else, when no such rest exists (dropped onto the
    /// middle of a part, or its low end would land on a third part), tilted a few degrees
    /// and lifted until its lowest point is level with the highest point of every part
    /// below it.
    fn settle(
        &self,
        rng: &mut ChaCha8Rng,
        t: Isometry3<f64>,
        placement: Placement,
        placed: &[Placed],
    ) -> Placed {
        let cand = self.placed(t, placement);
        let under: Vec<usize> = (0..placed.len())
            .filter(|&j| placed[j].footprint.overlaps(&cand.footprint))
            .collect();
        if under.is_empty() || self.clear(&t, placed) {
            return cand;
        }
        let with = |rests: &Placed| -> Vec<usize> {
            (0..placed.len())
                .filter(|&j| under.contains(&j) || placed[j].footprint.overlaps(&rests.footprint))
                .collect()
        };
        if let Some(across) = self.rest_across(&cand, &under, placed) {
            let mut out = self.placed(across, placement);
            out.rests_on = with(&out);
            return out;
        }
        let c = cand.footprint.centre();
        let a = rng.random_range(0.0..std::f64::consts::TAU);
        let axis = Unit::new_normalize(Vector3::new(a.cos(), a.sin(), 0.0));
        let r = UnitQuaternion::from_axis_angle(
            &axis,
            uniform(rng, self.params.stack_tilt_deg).to_radians(),
        );
        let c = Vector3::new(c.x, c.y, 0.0);
        let t = self.pushed_inside(Isometry3::from_parts(Translation3::from(c - r * c), r) * t);
        let tilted = self.placed(t, placement);
        let rests_on = with(&tilted);
        let top = rests_on
            .iter()
            .map(|&j| placed[j].top_z)
            .fold(0.0, f64::max);
        let mut out = self.placed(
            Isometry3::translation(0.0, 0.0, top - tilted.bottom_z) * t,
            placement,
        );
        out.rests_on = rests_on;
        out
    }

    /// A flat part landing on the edge of others (`under`, by footprint) tips over them:
    /// turned about the horizontal line under one of its ends, lowered onto the table, by the
    /// smallest angle (up to [`MAX_ACROSS_DEG`], to 0.001 deg) at which its hull clears every
    /// earlier part's. So it rests with one end on the table and touches a part below. The
    /// end away from the parts below is tried first, then seven other directions 45 deg
    /// apart; the least tip wins.
    fn rest_across(
        &self,
        cand: &Placed,
        under: &[usize],
        placed: &[Placed],
    ) -> Option<Isometry3<f64>> {
        let below = under
            .iter()
            .map(|&j| placed[j].footprint.centre().coords)
            .sum::<nalgebra::Vector2<f64>>()
            / under.len() as f64;
        let d2 = below - cand.footprint.centre().coords;
        let a0 = if d2.norm() < 1e-6 {
            0.0
        } else {
            d2.y.atan2(d2.x)
        };
        let tip = |a: f64, deg: f64| {
            // turning about d x z lifts the side towards d; the pivot is the far end
            let d = Vector3::new(a.cos(), a.sin(), 0.0);
            let far = cand
                .points
                .iter()
                .map(|p| d.dot(&p.coords))
                .fold(f64::INFINITY, f64::min);
            let pivot = d * far;
            let r = UnitQuaternion::from_axis_angle(
                &Unit::new_normalize(d.cross(&Vector3::z())),
                deg.to_radians(),
            );
            let t = Isometry3::from_parts(Translation3::from(pivot - r * pivot), r) * cand.t;
            Isometry3::translation(0.0, 0.0, -self.lowest(&t)) * t
        };
        let (a, mut hi) = [0.0, 1.0, -1.0, 2.0, -2.0, 3.0, -3.0, 4.0]
            .iter()
            .map(|k| a0 + k * std::f64::consts::FRAC_PI_4)
            .filter_map(|a| {
                (1..=MAX_ACROSS_DEG as usize)
                    .map(|k| k as f64)
                    .find(|&deg| self.clear(&tip(a, deg), placed))
                    .map(|deg| (a, deg))
            })
            .min_by(|x, y| x.1.total_cmp(&y.1))?;
        let mut lo = hi - 1.0;
        while hi - lo > 1e-3 {
            let mid = 0.5 * (lo + hi);
            if self.clear(&tip(a, mid), placed) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let t = tip(a, hi);
        let (lo, hi) = self.extent(&t);
        let inside = lo.x >= -self.half_m[0]
            && hi.x <= self.half_m[0]
            && lo.y >= -self.half_m[1]
            && hi.y <= self.half_m[1];
        inside.then_some(t)
    }

    /// Whether the part's hull at `t` keeps [`CLEARANCE_M`] from every earlier part's.
    fn clear(&self, t: &Isometry3<f64>, placed: &[Placed]) -> bool {
        let me = pose_from_iso(t);
        let hull = self.shape.support_map();
        placed
            .iter()
            .all(|q| !within(&me, hull, &pose_from_iso(&q.t), hull, CLEARANCE_M))
    }

    /// `t` shifted the least to bring its footprint inside the inner walls.
    fn pushed_inside(&self, t: Isometry3<f64>) -> Isometry3<f64> {
        let (lo, hi) = self.extent(&t);
        let back = |lo: f64, hi: f64, half: f64| (-half - lo).max(0.0) - (hi - half).max(0.0);
        Isometry3::translation(
            back(lo.x, hi.x, self.half_m[0]),
            back(lo.y, hi.y, self.half_m[1]),
            0.0,
        ) * t
    }

    fn placed(&self, t: Isometry3<f64>, placement: Placement) -> Placed {
        let points: Vec<Point3<f64>> = self.hull.iter().map(|v| t * v).collect();
        let (bottom_z, top_z) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.z), b.max(p.z))
            });
        Placed {
            footprint: Footprint::of(&points),
            points,
            bottom_z,
            top_z,
            t,
            placement,
            rests_on: Vec::new(),
        }
    }

    /// A frame position, uniform over the places where the part's footprint (oriented as in
    /// `oriented`, frame at the origin) lies inside the inner walls.
    fn uniform_position(&self, rng: &mut ChaCha8Rng, oriented: &Isometry3<f64>) -> (f64, f64) {
        let (lo, hi) = self.extent(oriented);
        (
            uniform(rng, [-self.half_m[0] - lo.x, self.half_m[0] - hi.x]),
            uniform(rng, [-self.half_m[1] - lo.y, self.half_m[1] - hi.y]),
        )
    }

    /// `(x, y)` moved the least so that the footprint lies inside the inner walls.
    fn clamp_inside(&self, oriented: &Isometry3<f64>, x: f64, y: f64) -> (f64, f64) {
        let (lo, hi) = self.extent(oriented);
        let c = |v: f64, a: f64, b: f64| if a > b { 0.5 * (a + b) } else { v.clamp(a, b) };
        (
            c(x, -self.half_m[0] - lo.x, self.half_m[0] - hi.x),
            c(y, -self.half_m[1] - lo.y, self.half_m[1] - hi.y),
        )
    }

    /// The horizontal bounds of the hull in `oriented`.
    fn extent(&self, oriented: &Isometry3<f64>) -> (Point2<f64>, Point2<f64>) {
        self.hull.iter().map(|v| (oriented * v).xy()).fold(
            (
                Point2::new(f64::INFINITY, f64::INFINITY),
                Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
            ),
            |(lo, hi), p| (lo.inf(&p), hi.sup(&p)),
        )
    }

    /// The footprint centre of the oriented part relative to its frame origin.
    fn relative_centre(&self, oriented: &Isometry3<f64>) -> Point2<f64> {
        let (lo, hi) = self.extent(oriented);
        nalgebra::center(&lo, &hi)
    }

    fn lowest(&self, t: &Isometry3<f64>) -> f64 {
        self.hull
            .iter()
            .map(|v| (t * v).z)
            .fold(f64::INFINITY, f64::min)
    }

    /// The smallest angle between the part's downward direction (part frame) under `rot`
    /// and a stable pose's resting normal: the rotation angle to the nearest stable
    /// orientation when any yaw about the vertical is free.
    pub fn min_stable_angle(&self, rot: &UnitQuaternion<f64>) -> f64 {
        min_stable_angle(rot, self.poses.iter().map(|p| &p.1))
    }

    fn near_wall(&self, points: &[Point3<f64>]) -> bool {
        points.iter().any(|p| {
            Wall::ALL
                .iter()
                .any(|w| w.distance(self.half_m) + w.inward().dot(&p.coords) <= self.wall_margin_m)
        })
    }
}

/// The smallest angle between the downward direction of a part rotated by `rot` (seen in the
/// part frame) and any of the resting normals `normals` (part frame, unit).
pub fn min_stable_angle<'a>(
    rot: &UnitQuaternion<f64>,
    normals: impl Iterator<Item = &'a Vector3<f64>>,
) -> f64 {
    let down = rot.inverse() * -Vector3::z();
    normals.map(|n| down.angle(n)).fold(f64::INFINITY, f64::min)
}

/// A part being placed: its pose, hull points (table frame), footprint, height range.
struct Placed {
    t: Isometry3<f64>,
    placement: Placement,
    points: Vec<Point3<f64>>,
    footprint: Footprint,
    bottom_z: f64,
    top_z: f64,
    rests_on: Vec<usize>,
}

/// The convex outline of a part seen from above (table xy), counter-clockwise.
#[derive(Debug, Clone)]
struct Footprint {
    poly: Vec<Point2<f64>>,
    lo: Point2<f64>,
    hi: Point2<f64>,
}

impl Footprint {
    fn of(points: &[Point3<f64>]) -> Footprint {
        let poly = convex_hull_2d(points.iter().map(|p| p.xy()).collect());
        let (lo, hi) = poly.iter().fold(
            (
                Point2::new(f64::INFINITY, f64::INFINITY),
                Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
            ),
            |(lo, hi), p| (lo.inf(p), hi.sup(p)),
        );
        Footprint { poly, lo, hi }
    }

    fn centre(&self) -> Point2<f64> {
        nalgebra::center(&self.lo, &self.hi)
    }

    fn radius(&self, c: &Point2<f64>) -> f64 {
        self.poly.iter().map(|p| (p - c).norm()).fold(0.0, f64::max)
    }

    /// Whether the two outlines share interior points (separating axis test).
    fn overlaps(&self, other: &Footprint) -> bool {
        if self.hi.x <= other.lo.x
            || other.hi.x <= self.lo.x
            || self.hi.y <= other.lo.y
            || other.hi.y <= self.lo.y
        {
            return false;
        }
        !separated(&self.poly, &other.poly) && !separated(&other.poly, &self.poly)
    }
}

/// Whether an edge normal of `a` separates the two convex polygons.
fn separated(a: &[Point2<f64>], b: &[Point2<f64>]) -> bool {
    (0..a.len()).any(|i| {
        let (p, q) = (a[i], a[(i + 1) % a.len()]);
        let n = nalgebra::Vector2::new(q.y - p.y, p.x - q.x); // outward for counter-clockwise
        let d = n.dot(&p.coords);
        b.iter().all(|r| n.dot(&r.coords) >= d)
    })
}

/// Andrew's monotone chain: the convex hull, counter-clockwise, without collinear points.
fn convex_hull_2d(mut pts: Vec<Point2<f64>>) -> Vec<Point2<f64>> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut hull: Vec<Point2<f64>> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point2<f64>>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for p in iter {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    hull
}

/// A rotation drawn uniformly (Shoemake's method).
fn random_rotation(rng: &mut ChaCha8Rng) -> UnitQuaternion<f64> {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    ))
}

/// Uniform in `[r[0], r[1])`; `r[0]` when the range is empty.
pub(super) fn uniform(rng: &mut ChaCha8Rng, r: [f64; 2]) -> f64 {
    if r[1] > r[0] {
        rng.random_range(r[0]..r[1])
    } else {
        r[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_2d_and_overlap() {
        let sq = |x: f64, y: f64| {
            Footprint::of(&[
                Point3::new(x, y, 0.0),
                Point3::new(x + 1.0, y, 0.0),
                Point3::new(x + 1.0, y + 1.0, 0.0),
                Point3::new(x, y + 1.0, 0.0),
                Point3::new(x + 0.5, y + 0.5, 0.0),
            ])
        };
        assert_eq!(sq(0.0, 0.0).poly.len(), 4);
        assert!(sq(0.0, 0.0).overlaps(&sq(0.5, 0.5)));
        assert!(!sq(0.0, 0.0).overlaps(&sq(1.5, 0.0)));
        // a diamond beside a square's corner: AABBs overlap, the shapes do not
        let d = Footprint::of(&[
            Point3::new(1.6, 1.0, 0.0),
            Point3::new(2.2, 1.6, 0.0),
            Point3::new(1.6, 2.2, 0.0),
            Point3::new(1.0, 1.6, 0.0),
        ]);
        assert!(!sq(0.2, 0.2).overlaps(&d));
    }
}
