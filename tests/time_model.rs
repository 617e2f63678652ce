//! The paper's trapezoidal time model against its closed form.

use pickcell::cell::JointLimits;
use pickcell::motion::{SyncedMotion, joint_time_s, motion_time_s};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn paper_limits() -> [JointLimits; 6] {
    std::array::from_fn(|j| JointLimits {
        name: format!("j{j}"),
        lower_rad: -6.3,
        upper_rad: 6.3,
        vmax_rad_s: 0.2667,
        amax_rad_s2: 0.6667,
    })
}

#[test]
fn single_joint_matches_the_closed_form() {
    let (v, a): (f64, f64) = (0.2667, 0.6667);
    // full speed is reached beyond v^2/a = 0.10669 rad
    let d_switch = v * v / a;
    for d in [0.0, 0.01, 0.05, d_switch, 0.2, 1.0, 3.0] {
        let expected = if d >= d_switch {
            d / v + v / a
        } else {
            2.0 * (d / a).sqrt()
        };
        assert!((joint_time_s(d, v, a) - expected).abs() < 1e-12, "d = {d}");
        assert!(
            (joint_time_s(-d, v, a) - expected).abs() < 1e-12,
            "d = -{d}"
        );
    }
    // the two formulas agree at the switch: the model is continuous
    assert!((d_switch / v + v / a - 2.0 * (d_switch / a).sqrt()).abs() < 1e-12);
    // a 1 rad move at the paper's limits: 1/0.2667 + 0.2667/0.6667 s
    assert!((joint_time_s(1.0, v, a) - 4.14956).abs() < 1e-5);
}

#[test]
fn the_slowest_joint_decides() {
    let limits = paper_limits();
    let q0 = [0.0; 6];
    let q1 = [0.1, -0.5, 2.0, 0.0, 0.3, -1.0];
    let t = motion_time_s(&q0, &q1, &limits);
    assert!((t - (2.0 / 0.2667 + 0.2667 / 0.6667)).abs() < 1e-12);
    assert_eq!(motion_time_s(&q0, &q0, &limits), 0.0);
}

#[test]
fn synchronised_profiles_end_together_within_limits() {
    let limits = paper_limits();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..200 {
        let q0: [f64; 6] = std::array::from_fn(|_| rng.random_range(-3.0..3.0));
        let q1: [f64; 6] = std::array::from_fn(|j| q0[j] + rng.random_range(-2.0..2.0));
        let m = SyncedMotion::new(&q0, &q1, &limits);
        assert!((m.duration_s - motion_time_s(&q0, &q1, &limits)).abs() < 1e-12);
        let start = m.position(0.0);
        let end = m.position(m.duration_s);
        for j in 0..6 {
            assert!(
                (start[j] - q0[j]).abs() < 1e-12 && (end[j] - q1[j]).abs() < 1e-9,
                "joint {j}"
            );
        }
        let n = 400;
        let dt = m.duration_s / n as f64;
        for (j, p) in m.joints.iter().enumerate() {
            for i in 0..n {
                let t = i as f64 * dt;
                let (x0, v0, a0) = p.sample(t);
                let (x1, _, _) = p.sample(t + dt);
                assert!(
                    v0.abs() <= limits[j].vmax_rad_s + 1e-9
                        && a0.abs() <= limits[j].amax_rad_s2 + 1e-9
                );
                // the speed is the derivative of the position (trapezoid rule on a quadratic)
                let (_, v1, _) = p.sample(t + dt);
                assert!(
                    ((x1 - x0) - 0.5 * (v0 + v1) * dt).abs()
                        < 1e-9 + 0.5 * limits[j].amax_rad_s2 * dt * dt * 0.5
                );
            }
        }
        // the slowest joint cruises at its limit when it has room to
        let slowest = (0..6)
            .max_by(|&a, &b| (q1[a] - q0[a]).abs().total_cmp(&(q1[b] - q0[b]).abs()))
            .unwrap();
        let d = (q1[slowest] - q0[slowest]).abs();
        if d > 0.2667 * 0.2667 / 0.6667 {
            assert!((m.joints[slowest].cruise_rad_s - 0.2667).abs() < 1e-9);
        }
    }
}
