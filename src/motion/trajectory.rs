//! Time-parameterised trajectories: joint positions as functions of time, built from pieces of
//! constant joint acceleration, so positions, speeds and accelerations are exact everywhere
//! and the duration that is published is the duration that was predicted.
//!
//! [`Trajectory::stop_and_go`] follows a joint path with every joint on one common
//! trapezoidal profile per segment (`q(t) = q0 + (q1 - q0) s(t)`), stopping at each waypoint:
//! the motion stays exactly on the straight segments the planner checked. Each segment's `s`
//! profile is limited by the joint whose limits bind it, so with equal limits on all joints
//! (the paper's) its time is the paper's synchronised-trapezoid time.
//!
//! [`Trajectory::blended`] does not stop: each segment is crossed at a constant joint
//! velocity, and at each waypoint a parabolic blend (constant acceleration, as short as the
//! acceleration limits allow) turns one segment's velocity into the next's, centred on the
//! time the segment lines meet (linear segments with parabolic blends; Craig, *Introduction
//! to Robotics*, 7.3). The motion starts and ends exactly at the path's ends, at rest, and
//! passes each interior waypoint at a distance of `|v_out - v_in| t_blend / 8` per joint,
//! cutting the corner: the curve is not the path the planner checked, so it must be checked
//! itself (the safety gate does) before it is used.

use crate::cell::JointLimits;
use crate::kinematics::JointVector;

/// A stretch of constant joint acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Start time, seconds from the start of the trajectory.
    pub t0_s: f64,
    pub duration_s: f64,
    pub q0: JointVector,
    pub v0: JointVector,
    pub a: JointVector,
}

impl Piece {
    fn at(&self, tau: f64) -> (JointVector, JointVector) {
        (
            std::array::from_fn(|j| self.q0[j] + self.v0[j] * tau + 0.5 * self.a[j] * tau * tau),
            std::array::from_fn(|j| self.v0[j] + self.a[j] * tau),
        )
    }

    /// The position at the end.
    pub fn end(&self) -> JointVector {
        self.at(self.duration_s).0
    }
}

/// A trajectory in joint space.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub pieces: Vec<Piece>,
    /// The waypoints it passes through at rest (for stop-and-go trajectories).
    pub waypoints: Vec<JointVector>,
}

/// The rest-to-rest profile `s(t)` from 0 to 1 with speed limit `v` and acceleration `a`:
/// (acceleration time, cruise time, peak speed).
fn unit_profile(v: f64, a: f64) -> (f64, f64, f64) {
    if a >= v * v {
        (v / a, 1.0 / v - v / a, v)
    } else {
        let ta = (1.0 / a).sqrt();
        (ta, 0.0, a * ta)
    }
}

impl Trajectory {
    /// Rest to rest through every waypoint of `path` (see the module doc). Zero-length
    /// segments are skipped.
    pub fn stop_and_go(path: &[JointVector], limits: &[JointLimits; 6]) -> Trajectory {
        let mut pieces = Vec::new();
        let mut t = 0.0;
        for w in path.windows(2) {
            let d: JointVector = std::array::from_fn(|j| w[1][j] - w[0][j]);
            let (mut vs, mut as_) = (f64::INFINITY, f64::INFINITY);
            for j in 0..6 {
                if d[j].abs() > 1e-15 {
                    vs = vs.min(limits[j].vmax_rad_s / d[j].abs());
                    as_ = as_.min(limits[j].amax_rad_s2 / d[j].abs());
                }
            }
            if !vs.is_finite() {
                continue;
            }
            let (ta, tc, vp) = unit_profile(vs, as_);
            let acc = vp / ta;
            let scale = |k: f64| -> JointVector { std::array::from_fn(|j| d[j] * k) };
            let q_at = |s: f64| -> JointVector { std::array::from_fn(|j| w[0][j] + d[j] * s) };
            let s1 = 0.5 * acc * ta * ta;
            let s2 = s1 + vp * tc;
            pieces.push(Piece {
                t0_s: t,
                duration_s: ta,
                q0: w[0],
                v0: [0.0; 6],
                a: scale(acc),
            });
            t += ta;
            if tc > 0.0 {
                pieces.push(Piece {
                    t0_s: t,
                    duration_s: tc,
                    q0: q_at(s1),
                    v0: scale(vp),
                    a: [0.0; 6],
                });
                t += tc;
            }
            pieces.push(Piece {
                t0_s: t,
                duration_s: ta,
                q0: q_at(s2),
                v0: scale(vp),
                a: scale(-acc),
            });
            t += ta;
        }
        Trajectory {
            pieces,
            waypoints: path.to_vec(),
        }
    }

    /// Through the waypoints of `path` without stopping (see the module doc). Segments are
    /// crossed at the highest speed the joint limits allow, slowed only where two blends
    /// would overlap.
    pub fn blended(path: &[JointVector], limits: &[JointLimits; 6]) -> Trajectory {
        // drop repeated waypoints: a zero-length segment has no direction
        let mut pts: Vec<JointVector> = Vec::with_capacity(path.len());
        for q in path {
            if pts
                .last()
                .is_none_or(|p: &JointVector| (0..6).any(|j| (p[j] - q[j]).abs() > 1e-12))
            {
                pts.push(*q);
            }
        }
        if pts.len() < 2 {
            return Trajectory::stop_and_go(&pts, limits);
        }
        let n = pts.len() - 1;
        let d: Vec<JointVector> = (0..n)
            .map(|k| std::array::from_fn(|j| pts[k + 1][j] - pts[k][j]))
            .collect();
        // segment durations: as fast as the speed limits allow
        let mut t: Vec<f64> = d
            .iter()
            .map(|dk| {
                (0..6)
                    .map(|j| dk[j].abs() / limits[j].vmax_rad_s)
                    .fold(0.0, f64::max)
            })
            .collect();
        let velocity =
            |t: &[f64], k: usize| -> JointVector { std::array::from_fn(|j| d[k][j] / t[k]) };
        let blend = |from: &JointVector, to: &JointVector| -> f64 {
            (0..6)
                .map(|j| (to[j] - from[j]).abs() / limits[j].amax_rad_s2)
                .fold(0.0, f64::max)
        };
        let blends = |t: &[f64]| -> Vec<f64> {
            (0..=n)
                .map(|k| {
                    let vin = if k == 0 { [0.0; 6] } else { velocity(t, k - 1) };
                    let vout = if k == n { [0.0; 6] } else { velocity(t, k) };
                    blend(&vin, &vout)
                })
                .collect()
        };
        // slow down segments whose blends overlap, until none do (slower segments need
        // shorter blends, so this converges)
        let mut tb = blends(&t);
        for _ in 0..200 {
            let mut ok = true;
            for k in 0..n {
                let need = 0.5 * (tb[k] + tb[k + 1]);
                if t[k] < need * (1.0 - 1e-12) {
                    t[k] = t[k].max(need) * 1.02;
                    ok = false;
                }
            }
            tb = blends(&t);
            if ok {
                break;
            }
        }
        if (0..n).any(|k| t[k] < 0.5 * (tb[k] + tb[k + 1]) * (1.0 - 1e-9)) {
            return Trajectory::stop_and_go(&pts, limits);
        }
        // pieces: blend 0, line 0, blend 1, ..., line n-1, blend n; the lines pass through
        // the waypoints at tau_k, tau_0 = tb_0 / 2
        let mut pieces = Vec::with_capacity(2 * n + 1);
        let mut tau = 0.5 * tb[0];
        for k in 0..=n {
            let vin = if k == 0 {
                [0.0; 6]
            } else {
                velocity(&t, k - 1)
            };
            let vout = if k == n { [0.0; 6] } else { velocity(&t, k) };
            let h = tb[k];
            if h > 0.0 {
                pieces.push(Piece {
                    t0_s: tau - 0.5 * h,
                    duration_s: h,
                    q0: std::array::from_fn(|j| pts[k][j] - vin[j] * 0.5 * h),
                    v0: vin,
                    a: std::array::from_fn(|j| (vout[j] - vin[j]) / h),
                });
            }
            if k < n {
                let line = t[k] - 0.5 * (tb[k] + tb[k + 1]);
                if line > 0.0 {
                    pieces.push(Piece {
                        t0_s: tau + 0.5 * h,
                        duration_s: line,
                        q0: std::array::from_fn(|j| pts[k][j] + vout[j] * 0.5 * h),
                        v0: vout,
                        a: [0.0; 6],
                    });
                }
                tau += t[k];
            }
        }
        Trajectory {
            pieces,
            waypoints: pts,
        }
    }

    /// Seconds from the first point to the last.
    pub fn duration_s(&self) -> f64 {
        self.pieces.last().map_or(0.0, |p| p.t0_s + p.duration_s)
    }

    /// Position and velocity at `t_s` (clamped to the trajectory).
    pub fn state(&self, t_s: f64) -> (JointVector, JointVector) {
        let Some(first) = self.pieces.first() else {
            return (
                self.waypoints.first().copied().unwrap_or([0.0; 6]),
                [0.0; 6],
            );
        };
        if t_s <= first.t0_s {
            return (first.q0, first.v0);
        }
        let i = self
            .pieces
            .partition_point(|p| p.t0_s <= t_s)
            .saturating_sub(1);
        let p = &self.pieces[i];
        p.at((t_s - p.t0_s).min(p.duration_s))
    }

    /// Samples every `dt_s` seconds and at the end: (time, position, velocity), for
    /// publishing.
    pub fn sample(&self, dt_s: f64) -> Vec<(f64, JointVector, JointVector)> {
        let total = self.duration_s();
        let n = (total / dt_s.max(1e-4)).ceil() as usize;
        (0..=n)
            .map(|k| {
                let t = (k as f64 * dt_s).min(total);
                let (q, v) = self.state(t);
                (t, q, v)
            })
            .collect()
    }
}
