//! Closed-form inverse kinematics of the UR family (all up to 8 solutions).
//!
//! # Derivation (frames as in [`UrModel::fk`])
//! With `p5 = p - d6 * z6` the origin of DH frame 5 and `z1 = (s1, -c1, 0)` the shoulder-lift
//! axis, the arm's lateral offset gives `z1 . p5 = d4`, i.e. `sin(q1 - phi) = d4 / r` with
//! `r, phi` the polar coordinates of `p5` in the base xy plane: two shoulder solutions
//! `cos(q1 - phi) = +-sqrt(r^2 - d4^2) / r`. Then `cos q5 = z1 . z6` and `|sin q5|` is the norm
//! of `z6` in the plane of `x1, y1` (more accurate than `acos` near the singularity): two wrist
//! solutions `+-q5`. `q6` follows from `z1 . x6 = s5 c6`, `z1 . y6 = -s5 s6`, and
//! `Rz(q2+q3+q4) = M Rz(-q6) Ry(q5)` (`M` the tool rotation in frame 1) gives `q234`. What is
//! left is a planar two-link problem for `q2, q3` (two elbow solutions), and `q4 = q234 - q2 - q3`.
//!
//! # Singularities
//! - Wrist (`|sin q5| <= WRIST_SINGULAR_EPS`): joints 2-4 and 6 are then parallel, so only
//!   `q234 + sign(cos q5) q6` is determined and the solutions form a one-parameter family
//!   (`q234` moves the wrist centre on a circle of radius `d5`, and `q2, q3` follow). `q6 = 0`
//!   is chosen when the arm can reach the resulting wrist centre; otherwise the smallest `|q6|`
//!   that can (the arm is then at full stretch or fold, an elbow-singular solution). The `+-q5`
//!   pair collapses to one solution and `wrist_singular` is set. FK of the result reproduces
//!   the pose to within about `WRIST_SINGULAR_EPS * |q6|` rad (<= [`FAMILY_TOL`]). Just above
//!   the threshold `q6`
//!   comes from an `atan2` of small numbers and may be far from the generating value (the
//!   problem is ill-conditioned there), but its error is compensated in `q234`, so the
//!   orientation stays exact; the wrist centre target of the arm moves by `d5` times that error,
//!   which near full stretch can cross the reach boundary: such a branch is pulled back onto
//!   the boundary along the same family when that turns the tool by at most [`FAMILY_TOL`].
//! - Shoulder (wrist centre at distance `d4` from the base z axis): the `q1` pair merges into
//!   one solution (`shoulder_singular`); closer than `d4` (in particular on the axis) is
//!   unreachable and gives no solution.
//! - Elbow (arm stretched or folded, `|cos q3| = 1`): the elbow pair merges (`elbow_singular`);
//!   beyond full reach that branch gives nothing.
//!
//! The `asin`/`acos`-type arguments are compared with 1 using [`MERGE_EPS`]: within `1 +-
//! MERGE_EPS` they are snapped to +-1 (one merged solution, the pose error this causes is
//! below `MERGE_EPS` times the link lengths), above `1 + MERGE_EPS` the branch is unreachable.
//! Hence no NaN is ever produced, and merged pairs never show up twice.

use std::f64::consts::{PI, TAU};

use nalgebra::Isometry3;

use super::ur_model::{JointVector, UrModel};

/// `|sin q5|` at or below which the wrist is treated as singular: one solution per
/// shoulder/elbow branch, `q6 = 0` when reachable (see the module docs).
pub const WRIST_SINGULAR_EPS: f64 = 1e-12;

/// Tolerance on the dimensionless `sin`/`cos` arguments for merging (`|x| in [1-eps, 1+eps]`)
/// and for declaring a branch unreachable (`|x| > 1 + eps`).
pub const MERGE_EPS: f64 = 1e-12;

/// Largest tool rotation (rad), about `|sin q5| * |delta q234|`, accepted to move a wrist
/// solution along its singular family onto the arm's reach boundary.
pub const FAMILY_TOL: f64 = 1e-11;

/// At most this many `2*pi` copies of one joint are returned by `ik_within_limits`.
const MAX_COPIES: usize = 8;
/// Limits are clamped to `+-LIMIT_CLAMP` (so at most `MAX_COPIES` copies per joint).
const LIMIT_CLAMP: f64 = 7.0 * PI;

/// One IK solution.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct IkSolution {
    /// Joint angles, each in `(-pi, pi]`.
    pub q: JointVector,
    /// `|sin q5| <= WRIST_SINGULAR_EPS`: `q6` was chosen (0 unless the arm could not reach
    /// then); only `q2 + q3 + q4 +- q6` is determined by the pose.
    pub wrist_singular: bool,
    /// The two shoulder (`q1`) solutions coincided and were merged.
    pub shoulder_singular: bool,
    /// The two elbow (`q3`) solutions coincided and were merged.
    pub elbow_singular: bool,
}

/// Up to 8 IK solutions, stored inline (no heap).
///
/// Order: shoulder branch (`cos(q1 - phi) >= 0` first), then wrist (`sin q5 >= 0` first),
/// then elbow (`sin q3 >= 0` first); missing branches are skipped.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IkSolutions {
    solutions: [IkSolution; 8],
    len: usize,
}

impl IkSolutions {
    /// Number of solutions (0..=8).
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when the pose is unreachable (or not finite).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The solutions as a slice.
    pub fn as_slice(&self) -> &[IkSolution] {
        &self.solutions[..self.len]
    }

    /// Iterates over the solutions.
    pub fn iter(&self) -> std::slice::Iter<'_, IkSolution> {
        self.as_slice().iter()
    }

    fn push(&mut self, s: IkSolution) {
        if self.len < self.solutions.len() {
            self.solutions[self.len] = s;
            self.len += 1;
        }
    }
}

impl<'a> IntoIterator for &'a IkSolutions {
    type Item = &'a IkSolution;
    type IntoIter = std::slice::Iter<'a, IkSolution>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// `a <= b`, false when either is NaN. The guards before every `sqrt`/`acos` are written as
/// `!le(..)` so that a NaN takes the "unreachable" branch instead of producing NaN angles.
#[inline]
fn le(a: f64, b: f64) -> bool {
    a <= b
}

/// `a < b`, false when either is NaN (see [`le`]).
#[inline]
fn lt(a: f64, b: f64) -> bool {
    a < b
}

/// Wraps an angle into `(-pi, pi]`.
#[inline]
fn wrap(a: f64) -> f64 {
    let r = a % TAU;
    if r > PI {
        r - TAU
    } else if r <= -PI {
        r + TAU
    } else {
        r
    }
}

impl UrModel {
    /// Every distinct analytic solution `q` with `self.fk(&q) == t_dh0_tool0` (up to 8).
    ///
    /// The pose is `T_dh0_tool0` (DH frame 0 = URDF `base`); for a pose in the cell frame use
    /// `t_base_link_dh0().inverse() * t_base_link_tool0`. Unreachable poses and poses with a
    /// NaN or infinite entry give no solutions. See the module docs for singularities.
    ///
    /// ```
    /// use pickcell::kinematics::UrModel;
    /// let q = [0.3, -1.2, 1.5, -0.4, 1.1, 0.2];
    /// let t = UrModel::UR10.fk(&q);
    /// let sols = UrModel::UR10.ik(&t);
    /// assert_eq!(sols.len(), 8);
    /// assert!(sols.iter().any(|s| s.q.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9)));
    /// ```
    pub fn ik(&self, t_dh0_tool0: &Isometry3<f64>) -> IkSolutions {
        let mut out = IkSolutions::default();
        let rot = t_dh0_tool0.rotation.to_rotation_matrix();
        let r = rot.matrix();
        let p = &t_dh0_tool0.translation.vector;
        if !r.iter().chain(p.iter()).all(|v| v.is_finite()) {
            return out;
        }
        let (d1, a2, a3, d4, d6) = (self.d1, self.a2, self.a3, self.d4, self.d6);
        // Wrist centre (origin of DH frame 5).
        let p5 = [
            p.x - d6 * r[(0, 2)],
            p.y - d6 * r[(1, 2)],
            p.z - d6 * r[(2, 2)],
        ];
        let r2 = p5[0] * p5[0] + p5[1] * p5[1];
        let h2 = r2 - d4 * d4;
        if !lt(1e-300, r2) || h2 < -2.0 * MERGE_EPS * r2 {
            return out;
        }
        let shoulder_singular = h2 <= 2.0 * MERGE_EPS * r2;
        let h = if shoulder_singular { 0.0 } else { h2.sqrt() };
        let shoulder_signs: &[f64] = if shoulder_singular {
            &[1.0]
        } else {
            &[1.0, -1.0]
        };
        for &sign1 in shoulder_signs {
            let hs = sign1 * h;
            let c1 = (p5[0] * hs - p5[1] * d4) / r2;
            let s1 = (p5[1] * hs + p5[0] * d4) / r2;
            let q1 = s1.atan2(c1);
            // Tool axes in frame 1: row i of M = R01^T R, x1 = (c1, s1, 0), y1 = z0, z1 = (s1, -c1, 0).
            let m0 = [
                c1 * r[(0, 0)] + s1 * r[(1, 0)],
                c1 * r[(0, 1)] + s1 * r[(1, 1)],
                c1 * r[(0, 2)] + s1 * r[(1, 2)],
            ];
            let m1 = [r[(2, 0)], r[(2, 1)], r[(2, 2)]];
            let m2 = [
                s1 * r[(0, 0)] - c1 * r[(1, 0)],
                s1 * r[(0, 1)] - c1 * r[(1, 1)],
                s1 * r[(0, 2)] - c1 * r[(1, 2)],
            ];
            let c5 = m2[2];
            let s5_abs = (m0[2] * m0[2] + m1[2] * m1[2]).sqrt();
            let wrist_singular = s5_abs <= WRIST_SINGULAR_EPS;
            // Planar target, frame-1 coordinates of p5 relative to the shoulder.
            let x5 = c1 * p5[0] + s1 * p5[1];
            let y5 = p5[2] - d1;
            // The sin q5 >= 0 branch; the other is q5 -> -q5, q6 -> q6 + pi, q234 -> q234 + pi.
            let q5_pos = s5_abs.atan2(c5);
            let (s6, c6) = if wrist_singular {
                (0.0, 1.0)
            } else {
                // z1 . x6 = s5 c6, z1 . y6 = -s5 s6.
                let (y, x) = (-m2[1], m2[0]);
                let n = (x * x + y * y).sqrt();
                if n > 0.0 { (y / n, x / n) } else { (0.0, 1.0) }
            };
            let q6_pos = if wrist_singular { 0.0 } else { s6.atan2(c6) };
            // First column of Rz(q234) = M * (c5 c6, -c5 s6, -s5).
            let v = [c5 * c6, -c5 * s6, -s5_abs];
            let c234 = m0[0] * v[0] + m0[1] * v[1] + m0[2] * v[2];
            let s234 = m1[0] * v[0] + m1[1] * v[1] + m1[2] * v[2];
            let n234 = (c234 * c234 + s234 * s234).sqrt();
            if !lt(0.0, n234) {
                continue;
            }
            let (c234_pos, s234_pos) = (c234 / n234, s234 / n234);
            let q234_pos = s234.atan2(c234);
            let wrist_signs: &[f64] = if wrist_singular { &[1.0] } else { &[1.0, -1.0] };
            for &sign5 in wrist_signs {
                let (q5, mut q6, mut q234, c234, s234) = if sign5 > 0.0 {
                    (q5_pos, q6_pos, q234_pos, c234_pos, s234_pos)
                } else {
                    (-q5_pos, q6_pos + PI, q234_pos + PI, -c234_pos, -s234_pos)
                };
                let (mut c3, mut x, mut y) = self.planar(x5, y5, c234, s234);
                if !le(c3.abs(), 1.0 + MERGE_EPS) {
                    // Out of the arm's reach for this q234. Moving along the wrist's singular
                    // family (q234 += delta, q6 -= sign(c5) delta) turns the tool by only about
                    // |sin q5| * |delta|: accept the move to the nearest reachable q234 when
                    // that is below FAMILY_TOL. This covers the singular wrist (where q6 = 0
                    // may be out of reach) and the near-singular wrist with a stretched or
                    // folded elbow, where the noise in q6 is amplified by 1 / |sin q5|.
                    let Some(reachable) = self.nearest_reachable_q234(x5, y5, q234, c3) else {
                        continue;
                    };
                    let delta = wrap(reachable - q234);
                    if !le(s5_abs * delta.abs(), FAMILY_TOL) {
                        continue;
                    }
                    q6 = wrap(q6 - c5.signum() * delta);
                    q234 = reachable;
                    let (s234, c234) = q234.sin_cos();
                    (c3, x, y) = self.planar(x5, y5, c234, s234);
                }
                if !le(c3.abs(), 1.0 + MERGE_EPS) {
                    continue;
                }
                let elbow_singular = c3.abs() >= 1.0 - MERGE_EPS;
                let (c3, s3) = if elbow_singular {
                    (c3.signum(), 0.0)
                } else {
                    (c3, ((1.0 - c3) * (1.0 + c3)).sqrt())
                };
                let q3_pos = s3.atan2(c3);
                let elbow_signs: &[f64] = if elbow_singular { &[1.0] } else { &[1.0, -1.0] };
                for &sign3 in elbow_signs {
                    let (s3, q3) = (sign3 * s3, sign3 * q3_pos);
                    let k1 = a2 + a3 * c3;
                    let k2 = a3 * s3;
                    let q2 = (y * k1 - x * k2).atan2(x * k1 + y * k2);
                    out.push(IkSolution {
                        q: [q1, q2, q3, q234 - q2 - q3, q5, q6].map(wrap),
                        wrist_singular,
                        shoulder_singular,
                        elbow_singular,
                    });
                }
            }
        }
        out
    }

    /// The planar two-link problem for the wrist centre at `(x5, y5)` (frame-1 x and height
    /// above the shoulder) and wrist angle `q234`: `(cos q3, x, y)` with `(x, y)` the target
    /// of the upper arm + forearm.
    #[inline]
    fn planar(&self, x5: f64, y5: f64, c234: f64, s234: f64) -> (f64, f64, f64) {
        let x = x5 - self.d5 * s234;
        let y = y5 + self.d5 * c234;
        let c3 =
            (x * x + y * y - self.a2 * self.a2 - self.a3 * self.a3) / (2.0 * self.a2 * self.a3);
        (c3, x, y)
    }

    /// For a singular wrist: the `q234` closest to `q234_0` whose planar target lies on the
    /// reach boundary that `q234_0` violates (`c3_0 > 1`: full stretch, `< -1`: full fold),
    /// or None when no `q234` reaches. The target circle is `(x5, y5) + d5 (-sin, cos)(q234)`.
    fn nearest_reachable_q234(&self, x5: f64, y5: f64, q234_0: f64, c3_0: f64) -> Option<f64> {
        let (a2, a3, d5) = (self.a2, self.a3, self.d5);
        let r2 = a2 * a2 + a3 * a3 + c3_0.signum() * 2.0 * a2 * a3;
        let rho = x5.hypot(y5);
        if !lt(0.0, rho * d5) {
            return None;
        }
        // |target|^2 = rho^2 + d5^2 + 2 d5 rho cos(q234 + psi), psi = atan2(x5, y5).
        let k = (r2 - rho * rho - d5 * d5) / (2.0 * d5 * rho);
        if !le(k.abs(), 1.0 + MERGE_EPS) {
            return None;
        }
        let psi = x5.atan2(y5);
        let alpha = k.clamp(-1.0, 1.0).acos();
        let (a, b) = (-psi + alpha, -psi - alpha);
        let best = if wrap(a - q234_0).abs() <= wrap(b - q234_0).abs() {
            a
        } else {
            b
        };
        Some(wrap(best))
    }

    /// Appends to `out` every IK solution and every `2*pi`-shifted copy of each joint that lies
    /// within `limits[j] = (lower, upper)` (rad, inclusive), the cartesian product over joints.
    ///
    /// With `+-2*pi` limits a joint has 2 copies (3 when it is exactly 0); an elbow limited to
    /// `+-pi` has one (two at exactly `pi`): up to 8 * 2^5 vectors for the UR default limits. A joint whose limits
    /// are infinite gets only its principal value in `(-pi, pi]`; finite limits beyond `+-7*pi`
    /// are clamped there (at most 8 copies per joint). A NaN limit or `lower > upper` gives
    /// nothing. `out` is not cleared.
    ///
    /// ```
    /// use pickcell::kinematics::UrModel;
    /// let tau = std::f64::consts::TAU;
    /// let m = UrModel::UR10;
    /// let t = m.fk(&[0.3, -1.2, 1.5, -0.4, 1.1, 0.2]);
    /// let mut limits = [(-tau, tau); 6];
    /// limits[2] = (-std::f64::consts::PI, std::f64::consts::PI);
    /// let mut out = Vec::new();
    /// m.ik_within_limits(&t, &limits, &mut out);
    /// assert_eq!(out.len(), 8 * 32); // 8 solutions, 2 copies of each joint but the elbow
    /// ```
    pub fn ik_within_limits(
        &self,
        t_dh0_tool0: &Isometry3<f64>,
        limits: &[(f64, f64); 6],
        out: &mut Vec<JointVector>,
    ) {
        if limits.iter().any(|&(lo, hi)| !le(lo, hi)) {
            return;
        }
        for solution in self.ik(t_dh0_tool0).iter() {
            let mut copies = [[0.0; MAX_COPIES]; 6];
            let mut counts = [0usize; 6];
            for j in 0..6 {
                counts[j] = joint_copies(solution.q[j], limits[j], &mut copies[j]);
            }
            if counts.contains(&0) {
                continue;
            }
            let mut idx = [0usize; 6];
            'product: loop {
                out.push(std::array::from_fn(|j| copies[j][idx[j]]));
                for j in (0..6).rev() {
                    idx[j] += 1;
                    if idx[j] < counts[j] {
                        continue 'product;
                    }
                    idx[j] = 0;
                }
                break;
            }
        }
    }
}

/// Writes the copies `q + 2*pi*k` within `[lo, hi]` to `buf`, returns how many.
fn joint_copies(q: f64, (lo, hi): (f64, f64), buf: &mut [f64; MAX_COPIES]) -> usize {
    if !lo.is_finite() || !hi.is_finite() {
        buf[0] = q;
        return 1;
    }
    let (lo, hi) = (lo.max(-LIMIT_CLAMP), hi.min(LIMIT_CLAMP));
    if lo > hi {
        return 0;
    }
    let k_min = ((lo - q) / TAU).ceil() as i64 - 1;
    let k_max = ((hi - q) / TAU).floor() as i64 + 1;
    let mut n = 0;
    for k in k_min..=k_max {
        let v = q + k as f64 * TAU;
        if lo <= v && v <= hi && n < MAX_COPIES {
            buf[n] = v;
            n += 1;
        }
    }
    n
}
