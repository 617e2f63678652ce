//! IK of every UR model, singular configurations, `ik_within_limits`, the URDF tree/chain
//! models and their error paths. FK checks use a plain 4x4 standard-DH product written here,
//! independent of `UrModel::fk`'s closed form.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};
use pickcell::kinematics::{
    JointVector, KinematicTree, KinematicsError, SerialChain, UrModel,
    check_joint_limits_plausible, t_base_link_dh0,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const SEED: u64 = 0x5eed_2024_0610;
const UR_LIMITS: [(f64, f64); 6] = [
    (-TAU, TAU),
    (-TAU, TAU),
    (-PI, PI),
    (-TAU, TAU),
    (-TAU, TAU),
    (-TAU, TAU),
];

fn rng(salt: u64) -> ChaCha8Rng {
    println!("rand_chacha ChaCha8Rng seed {SEED:#x} + {salt}");
    ChaCha8Rng::seed_from_u64(SEED.wrapping_add(salt))
}

fn random_q(rng: &mut ChaCha8Rng) -> JointVector {
    std::array::from_fn(|j| rng.random_range(UR_LIMITS[j].0..=UR_LIMITS[j].1))
}

/// Standard DH `A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)`, multiplied as 4x4 matrices.
fn dh_fk(m: &UrModel, q: &JointVector) -> Matrix4<f64> {
    let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let a = [0.0, m.a2, m.a3, 0.0, 0.0, 0.0];
    let d = [m.d1, 0.0, 0.0, m.d4, m.d5, m.d6];
    let mut t = Matrix4::identity();
    for i in 0..6 {
        let (st, ct) = q[i].sin_cos();
        let (sa, ca) = alpha[i].sin_cos();
        #[rustfmt::skip]
        let ai = Matrix4::new(
            ct, -st * ca, st * sa, a[i] * ct,
            st, ct * ca, -ct * sa, a[i] * st,
            0.0, sa, ca, d[i],
            0.0, 0.0, 0.0, 1.0,
        );
        t *= ai;
    }
    t
}

fn iso_from(m: &Matrix4<f64>) -> Isometry3<f64> {
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into();
    Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    )
}

/// Translation error (m) and rotation angle error (rad, accurate for tiny angles).
fn pose_error(a: &Matrix4<f64>, b: &Matrix4<f64>) -> (f64, f64) {
    let dt = (a.fixed_view::<3, 1>(0, 3) - b.fixed_view::<3, 1>(0, 3)).norm();
    let ra: Matrix3<f64> = a.fixed_view::<3, 3>(0, 0).into();
    let rb: Matrix3<f64> = b.fixed_view::<3, 3>(0, 0).into();
    let e = rb.transpose() * ra;
    let skew = Vector3::new(
        e[(2, 1)] - e[(1, 2)],
        e[(0, 2)] - e[(2, 0)],
        e[(1, 0)] - e[(0, 1)],
    );
    (dt, (0.5 * skew.norm()).atan2(0.5 * (e.trace() - 1.0)))
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d)
}

fn max_diff(a: &JointVector, b: &JointVector) -> f64 {
    (0..6).map(|j| angle_diff(a[j], b[j])).fold(0.0, f64::max)
}

/// Singularity margins of a configuration, computed from geometry: |sin q5|, |sin q3|, and
/// `sqrt(r^2 - d4^2) / r` with `r` the wrist centre's distance from the base z axis.
fn margins(m: &UrModel, q: &JointVector) -> (f64, f64, f64) {
    let t = dh_fk(m, q);
    let p5 = t.fixed_view::<3, 1>(0, 3) - m.d6 * t.fixed_view::<3, 1>(0, 2);
    let r2 = p5[0] * p5[0] + p5[1] * p5[1];
    let shoulder = ((r2 - m.d4 * m.d4).max(0.0) / r2).sqrt();
    (q[4].sin().abs(), q[2].sin().abs(), shoulder)
}

thread_local! {
    /// Largest FK(IK) residual (m or rad) seen by `check_solutions` on this test's thread.
    static WORST_FK: std::cell::Cell<f64> = const { std::cell::Cell::new(0.0) };
}

/// Asserts every solution is finite, in (-pi, pi], and reproduces `t` within 1e-9 m / rad.
fn check_solutions(
    m: &UrModel,
    t: &Matrix4<f64>,
    q: &JointVector,
) -> pickcell::kinematics::IkSolutions {
    let sols = m.ik(&iso_from(t));
    for s in sols.iter() {
        assert!(
            s.q.iter().all(|v| v.is_finite() && *v > -PI && *v <= PI),
            "{}: q {q:?} -> {:?}",
            m.name,
            s.q
        );
        let (dt, dr) = pose_error(&dh_fk(m, &s.q), t);
        WORST_FK.with(|w| w.set(w.get().max(dt).max(dr)));
        assert!(
            dt <= 1e-9 && dr <= 1e-9,
            "{}: q {q:?} -> {:?}: {dt:e} m, {dr:e} rad",
            m.name,
            s.q
        );
    }
    sols
}

#[test]
fn ik_random_all_models() {
    const N: usize = 100_000;
    for (k, m) in UrModel::ALL.iter().enumerate() {
        let mut rng = rng(k as u64);
        let (mut worst, mut checked, mut worst_fk) = (0.0f64, 0usize, 0.0f64);
        let mut counts = [0usize; 9];
        for _ in 0..N {
            let q = random_q(&mut rng);
            let t = dh_fk(m, &q);
            let sols = check_solutions(m, &t, &q);
            counts[sols.len()] += 1;
            assert!(!sols.is_empty(), "{}: q {q:?} gave no solution", m.name);
            for s in sols.iter() {
                let (dt, dr) = pose_error(&dh_fk(m, &s.q), &t);
                worst_fk = worst_fk.max(dt).max(dr);
            }
            let (s5, s3, sh) = margins(m, &q);
            if s5 > 1e-4 && s3 > 1e-4 && sh > 1e-4 {
                let e = sols
                    .iter()
                    .map(|s| max_diff(&s.q, &q))
                    .fold(f64::INFINITY, f64::min);
                assert!(e <= 1e-9, "{}: q {q:?} not recovered ({e:e} rad)", m.name);
                worst = worst.max(e);
                checked += 1;
            }
        }
        println!(
            "{}: {N} poses, FK(IK) worst {worst_fk:.2e}; q recovered for {checked} non-singular within {worst:.2e} rad; \
             solutions per pose {counts:?}",
            m.name
        );
    }
}

/// UrModel::fk's closed form against the plain DH product.
#[test]
fn closed_form_fk_matches_dh_product() {
    let mut rng = rng(100);
    for m in UrModel::ALL {
        for _ in 0..10_000 {
            let q = random_q(&mut rng);
            let (dt, dr) = pose_error(&m.fk(&q).to_homogeneous(), &dh_fk(&m, &q));
            assert!(dt <= 1e-14 && dr <= 1e-14, "{}: {dt:e} {dr:e}", m.name);
        }
        assert_eq!(UrModel::by_name(&m.name.to_uppercase()), Some(m));
    }
    assert_eq!(UrModel::by_name("ur20"), None);
}

fn singular_case(m: &UrModel, q: &JointVector, what: &str) -> pickcell::kinematics::IkSolutions {
    let sols = check_solutions(m, &dh_fk(m, q), q);
    assert!(
        !sols.is_empty(),
        "{} {what}: q {q:?} gave no solution",
        m.name
    );
    sols
}

#[test]
fn ik_exact_singular_configurations() {
    let mut rng = rng(200);
    for m in UrModel::ALL {
        // q = zeros: wrist and elbow singular at once.
        // (The other shoulder branch has q5 != 0 there: only the elbow merges in it.)
        let sols = singular_case(&m, &[0.0; 6], "zeros");
        assert!(sols.iter().all(|s| s.elbow_singular));
        assert_eq!(sols.len(), 2, "{}: zeros gave {sols:?}", m.name);
        assert!(
            sols.iter()
                .any(|s| s.wrist_singular && s.q[5] == 0.0 && max_diff(&s.q, &[0.0; 6]) <= 1e-9)
        );
        let (mut moved_q6, mut wrist_cases) = (0, 0);
        for _ in 0..2_000 {
            let base = random_q(&mut rng);
            // Wrist: q5 = 0 or pi. Only q4 +- q6 is determined and q234 may move along the
            // singular family, so only FK is asserted, plus the flag and the q6 = 0 choice.
            for q5 in [0.0, PI] {
                let mut q = base;
                q[4] = q5;
                let sols = singular_case(&m, &q, "q5 singular");
                // The generating shoulder branch is singular (merged wrist pair, q6 = 0); the
                // other one generally is not.
                let singular: Vec<_> = sols.iter().filter(|s| s.wrist_singular).collect();
                // q6 = 0 unless that is out of reach; then the arm is at full stretch/fold.
                assert!(
                    singular
                        .iter()
                        .all(|s| (s.q[5] == 0.0 || s.elbow_singular)
                            && angle_diff(s.q[4], q5) < 1e-9)
                );
                // Close to a shoulder singularity q1 carries noise / margin, which leaves
                // |sin q5| above WRIST_SINGULAR_EPS: only FK is asserted there.
                let (_, _, sh) = margins(&m, &q);
                if sh > 1e-3 {
                    assert!(
                        !singular.is_empty() && singular.len() <= 2,
                        "{}: {q:?} -> {sols:?}",
                        m.name
                    );
                    assert!(sols.len() <= 6);
                }
                moved_q6 += singular.iter().filter(|s| s.q[5] != 0.0).count();
                wrist_cases += 1;
            }
            // Elbow stretched (q3 = 0) or folded (q3 = pi): merged, and q itself recovered.
            for q3 in [0.0, PI] {
                let mut q = base;
                q[2] = q3;
                let sols = singular_case(&m, &q, "q3 singular");
                let (s5, _, sh) = margins(&m, &q);
                // Near a wrist singularity the noise in q6 grows as 1 / |sin q5| and, through
                // d5, moves the elbow off its exact stretch: keep clear of it.
                if s5 > 1e-2 && sh > 1e-4 {
                    let hit = sols.iter().find(|s| max_diff(&s.q, &q) <= 1e-9);
                    let hit =
                        hit.unwrap_or_else(|| panic!("{}: {q:?} not recovered: {sols:?}", m.name));
                    assert!(hit.elbow_singular);
                    // Merged in the generating (q1, q5) branch only: at most 1 + 3 * 2.
                    assert!(sols.len() <= 7);
                }
            }
        }
        println!(
            "{}: {wrist_cases} wrist-singular poses, {moved_q6} solutions needed q6 != 0 to reach",
            m.name
        );
        // Nearly singular wrist with the elbow exactly stretched: the q6 noise (~eps / sin q5)
        // pushes the wrist centre target past full reach unless pulled back (FAMILY_TOL).
        for q5 in [1e-3, 1e-4, 1e-6, 1e-8, 1e-10, -1e-7] {
            for _ in 0..200 {
                let mut q = random_q(&mut rng);
                (q[2], q[4]) = (0.0, q5);
                let sols = singular_case(&m, &q, "near-singular wrist, stretched elbow");
                let (_, _, sh) = margins(&m, &q);
                if sh > 1e-3 {
                    assert!(
                        sols.iter()
                            .any(|s| angle_diff(s.q[0], q[0]) < 1e-6 && s.q[4] * q5 > 0.0),
                        "{}: {q:?} lost its branch: {sols:?}",
                        m.name
                    );
                }
            }
        }
        // Shoulder: the wrist centre at distance exactly d4 from the base axis (the arm-plane
        // point on the axis): a2 c2 + a3 c23 + d5 s234 = 0.
        let mut found = 0;
        while found < 500 {
            let mut q = random_q(&mut rng);
            let x = m.a2 * q[1].cos() + m.a3 * (q[1] + q[2]).cos();
            if x.abs() >= m.d5 {
                continue;
            }
            q[3] = (-x / m.d5).asin() - q[1] - q[2];
            let t = dh_fk(&m, &q);
            let p5 = t.fixed_view::<3, 1>(0, 3) - m.d6 * t.fixed_view::<3, 1>(0, 2);
            assert!((p5[0].hypot(p5[1]) - m.d4).abs() < 1e-12);
            let sols = singular_case(&m, &q, "shoulder singular");
            let (s5, s3, _) = margins(&m, &q);
            if s5 > 1e-4 && s3 > 1e-4 {
                let hit = sols.iter().find(|s| max_diff(&s.q, &q) <= 1e-9);
                let hit =
                    hit.unwrap_or_else(|| panic!("{}: {q:?} not recovered: {sols:?}", m.name));
                assert!(hit.shoulder_singular);
                assert!(sols.len() <= 4);
            }
            found += 1;
        }
    }
    println!(
        "singular configurations: worst FK(IK) residual {:.2e}",
        WORST_FK.with(|w| w.get())
    );
}

/// Copies of `v + 2 pi k` within `[lo, hi]`, brute force.
fn copy_count(v: f64, (lo, hi): (f64, f64)) -> usize {
    (-6..=6)
        .filter(|&k| (lo..=hi).contains(&(v + k as f64 * TAU)))
        .count()
}

#[test]
fn ik_within_limits_copies() {
    let mut rng = rng(300);
    for m in [UrModel::UR10, UrModel::UR5E, UrModel::UR3] {
        for trial in 0..1_000 {
            let q = random_q(&mut rng);
            let t = dh_fk(&m, &q);
            let limits: [(f64, f64); 6] = if trial % 2 == 0 {
                UR_LIMITS
            } else {
                std::array::from_fn(|_| (rng.random_range(-TAU..0.0), rng.random_range(0.0..TAU)))
            };
            let sols = m.ik(&iso_from(&t));
            let expected: usize = sols
                .iter()
                .map(|s| {
                    (0..6)
                        .map(|j| copy_count(s.q[j], limits[j]))
                        .product::<usize>()
                })
                .sum();
            let mut out = vec![[9.0; 6]];
            m.ik_within_limits(&iso_from(&t), &limits, &mut out);
            assert_eq!(out[0], [9.0; 6], "out must be appended to, not cleared");
            assert_eq!(out.len() - 1, expected, "{}: {q:?}", m.name);
            for v in &out[1..] {
                assert!(
                    (0..6).all(|j| limits[j].0 <= v[j] && v[j] <= limits[j].1),
                    "{v:?} outside {limits:?}"
                );
                let (dt, dr) = pose_error(&dh_fk(&m, v), &t);
                assert!(dt <= 1e-9 && dr <= 1e-9);
                assert!(sols.iter().any(|s| max_diff(&s.q, v) <= 1e-12));
            }
            for (i, a) in out[1..].iter().enumerate() {
                assert!(out[i + 2..].iter().all(|b| a != b), "duplicate {a:?}");
            }
            if limits == UR_LIMITS {
                assert!(out.len() - 1 <= 8 * 32 + 8 * 31);
            }
        }
    }
    // 8 solutions, two copies of each joint except the elbow (one): 8 * 2^5.
    let q = [0.3, -1.2, 1.5, -0.4, 1.1, 0.2];
    let mut out = Vec::new();
    UrModel::UR10.ik_within_limits(&UrModel::UR10.fk(&q), &UR_LIMITS, &mut out);
    assert_eq!(out.len(), 256);
    // Exactly zero joints have three copies in [-2pi, 2pi].
    let mut out = Vec::new();
    UrModel::UR10.ik_within_limits(&UrModel::UR10.fk(&[0.0; 6]), &[(-TAU, TAU); 6], &mut out);
    let n: usize = UrModel::UR10
        .ik(&UrModel::UR10.fk(&[0.0; 6]))
        .iter()
        .map(|s| {
            s.q.iter()
                .map(|&v| copy_count(v, (-TAU, TAU)))
                .product::<usize>()
        })
        .sum();
    assert_eq!(out.len(), n);
    let target = [TAU, -TAU, 0.0, TAU, 0.0, -TAU];
    assert!(
        out.iter()
            .any(|v| (0..6).all(|j| (v[j] - target[j]).abs() < 1e-12))
    );
    // NaN or inverted limits: nothing.
    let mut out = Vec::new();
    let mut bad = UR_LIMITS;
    bad[3] = (f64::NAN, 1.0);
    UrModel::UR10.ik_within_limits(&UrModel::UR10.fk(&q), &bad, &mut out);
    bad[3] = (1.0, -1.0);
    UrModel::UR10.ik_within_limits(&UrModel::UR10.fk(&q), &bad, &mut out);
    assert!(out.is_empty());
}

#[test]
fn ik_non_finite_and_unreachable_inputs() {
    let m = UrModel::UR10;
    let good = m.fk(&[0.3, -1.2, 1.5, -0.4, 1.1, 0.2]);
    let mut nan_t = good;
    nan_t.translation.x = f64::NAN;
    let mut inf_t = good;
    inf_t.translation.z = f64::INFINITY;
    let nan_r = Isometry3::from_parts(
        good.translation,
        UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 1.0)),
    );
    for t in [nan_t, inf_t, nan_r] {
        assert!(m.ik(&t).is_empty());
        let mut out = Vec::new();
        m.ik_within_limits(&t, &UR_LIMITS, &mut out);
        assert!(out.is_empty());
    }
    for m in UrModel::ALL {
        // Far out of reach.
        let reach = m.a2.abs() + m.a3.abs() + m.d1 + m.d4 + m.d5 + m.d6;
        let far = Isometry3::translation(reach, 0.0, m.d1);
        assert!(m.ik(&far).is_empty(), "{}", m.name);
        // Just beyond full stretch along the reachable arm plane: FK of the stretched arm,
        // pushed 1 mm further out.
        let stretched = m.fk(&[0.0, 0.0, 0.0, 0.0, FRAC_PI_2, 0.0]);
        let mut beyond = stretched;
        beyond.translation.x -= 1e-3;
        assert!(m.ik(&beyond).is_empty(), "{}", m.name);
        // Wrist centre on the base z axis: closer than d4, unreachable.
        let on_axis = Isometry3::translation(0.0, 0.0, m.d1 + 0.3 + m.d6);
        assert!(m.ik(&on_axis).is_empty(), "{}", m.name);
    }
}

fn robot_from(text: &str) -> urdf_rs::Robot {
    urdf_rs::read_from_string(text).expect("URDF string parses")
}

fn ur10_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/robots/ur10/ur10.urdf"
    ))
    .expect("ur10.urdf")
}

fn gripper_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/robots/robotiq_2f85/robotiq_2f85.urdf"
    ))
    .expect("robotiq_2f85.urdf")
}

#[test]
fn serial_chain_matches_dh_model() {
    let chain =
        SerialChain::from_urdf(&robot_from(&ur10_text()), "base_link", "tool0").expect("chain");
    let tool0 = chain.link_index("tool0").expect("tool0");
    let mut rng = rng(400);
    let (mut worst_t, mut worst_r) = (0.0f64, 0.0f64);
    let mut poses = vec![Isometry3::identity(); chain.link_names().len()];
    for _ in 0..10_000 {
        let q = random_q(&mut rng);
        chain.fk_links(&q, &mut poses);
        let dh = (t_base_link_dh0() * UrModel::UR10.fk(&q)).to_homogeneous();
        let (dt, dr) = pose_error(&poses[tool0].to_homogeneous(), &dh);
        worst_t = worst_t.max(dt);
        worst_r = worst_r.max(dr);
        assert_eq!(chain.fk(&q, tool0), poses[tool0]);
    }
    println!(
        "SerialChain(ur10.urdf) vs t_base_link_dh0 * UR10.fk: {worst_t:.2e} m, {worst_r:.2e} rad"
    );
    // The URDF's 1.570796327 twists and ~2e-11 m offsets differ from ideal DH.
    assert!(worst_t <= 1e-9 && worst_r <= 1e-9);
}

fn rx(a: f64) -> Matrix4<f64> {
    let (s, c) = a.sin_cos();
    #[rustfmt::skip]
    let m = Matrix4::new(1.0, 0.0, 0.0, 0.0, 0.0, c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, 1.0);
    m
}

fn tr(x: f64, y: f64, z: f64) -> Matrix4<f64> {
    Matrix4::new_translation(&Vector3::new(x, y, z))
}

#[test]
fn kinematic_tree_gripper_left_pad() {
    let tree = KinematicTree::from_urdf(&robot_from(&gripper_text())).expect("tree");
    assert_eq!(tree.root_link(), "robotiq_arg2f_base_link");
    assert_eq!(tree.independent_joints(), ["finger_joint"]);
    let rz_pi = Matrix4::new(
        -1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    );
    let pose = |poses: &[(String, Isometry3<f64>)], name: &str| {
        poses
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, p)| p.to_homogeneous())
            .expect(name)
    };
    let mut knuckles = Vec::new();
    for theta in [0.0, 0.8] {
        let poses = tree.link_poses(&[("finger_joint", theta)]).expect("poses");
        assert_eq!(poses.len(), 11);
        // By hand from the URDF: finger_joint (origin, rpy 0 0 pi, axis x, theta) ->
        // left_outer_finger_joint (fixed) -> left_inner_finger_joint (mimic -1, axis x) ->
        // left_inner_finger_pad_joint (fixed).
        let expected = tr(0.0, -0.0306011, 0.054904)
            * rz_pi
            * rx(theta)
            * tr(0.0, 0.0315, -0.0041)
            * tr(0.0, 0.0061, 0.0471)
            * rx(-theta)
            * tr(0.0, -0.0220203446692936, 0.03242);
        let (dt, dr) = pose_error(&pose(&poses, "left_inner_finger_pad"), &expected);
        assert!(
            dt <= 1e-15 && dr <= 1e-15,
            "theta {theta}: {dt:e} m {dr:e} rad"
        );
        // The parallel linkage keeps the pad's orientation at Rz(pi) for every opening.
        let (_, dr) = pose_error(&pose(&poses, "left_inner_finger_pad"), &rz_pi);
        assert!(dr <= 1e-15);
        knuckles.push(pose(&poses, "right_inner_knuckle"));
    }
    // Mimic joints move: right_inner_knuckle turns by the commanded 0.8 rad about its x axis.
    let expected = tr(0.0, 0.0127, 0.06142) * rx(0.8);
    let (dt, dr) = pose_error(&knuckles[1], &expected);
    assert!(dt <= 1e-15 && dr <= 1e-15);
    let (_, moved) = pose_error(&knuckles[1], &knuckles[0]);
    assert!((moved - 0.8).abs() < 1e-12);
    // Commanding a mimic or unknown joint is an error.
    assert!(matches!(
        tree.link_poses(&[("left_inner_knuckle_joint", 0.1)]),
        Err(KinematicsError::NotCommandable { .. })
    ));
    let err = tree.link_poses(&[("no_such_joint", 0.1)]).unwrap_err();
    assert_eq!(
        err,
        KinematicsError::JointNotFound {
            joint: "no_such_joint".into()
        }
    );
    assert!(tree.link_poses(&[("finger_joint", f64::NAN)]).is_err());
}

/// Removes the `<joint name="NAME" ...> ... </joint>` element from a URDF text.
fn without_joint(text: &str, name: &str) -> String {
    let start = text
        .find(&format!("<joint name=\"{name}\""))
        .expect("joint present");
    let end = start + text[start..].find("</joint>").expect("joint closes") + "</joint>".len();
    format!("{}{}", &text[..start], &text[end..])
}

#[test]
fn bad_urdf_inputs_are_errors() {
    let ur10 = ur10_text();
    // Missing wrist_3_joint: tool0 hangs off wrist_3_link, which is no longer connected.
    let broken = robot_from(&without_joint(&ur10, "wrist_3_joint"));
    let err = SerialChain::from_urdf(&broken, "base", "tool0").unwrap_err();
    assert!(
        matches!(&err, KinematicsError::TipUnreachable { dead_end, .. } if dead_end == "wrist_3_link"),
        "{err}"
    );
    assert!(err.to_string().contains("wrist_3_link"));
    assert!(matches!(
        KinematicTree::from_urdf(&broken),
        Err(KinematicsError::MultipleRoots { .. })
    ));
    // Unknown link names.
    let robot = robot_from(&ur10);
    assert_eq!(
        SerialChain::from_urdf(&robot, "base", "tcp").unwrap_err(),
        KinematicsError::LinkNotFound { link: "tcp".into() }
    );
    // Root below a moving joint.
    assert!(matches!(
        SerialChain::from_urdf(&robot, "tool0", "base_link"),
        Err(KinematicsError::ActuatedJointAboveRoot { .. })
    ));
    // NaN origin.
    let nan = robot_from(&ur10.replacen("xyz=\"0 0 0.1273\"", "xyz=\"0 0 NaN\"", 1));
    let err = SerialChain::from_urdf(&nan, "base", "tool0").unwrap_err();
    assert!(
        matches!(&err, KinematicsError::NonFiniteOrigin { joint, .. } if joint == "shoulder_pan_joint"),
        "{err}"
    );
    assert!(matches!(
        KinematicTree::from_urdf(&nan),
        Err(KinematicsError::NonFiniteOrigin { .. })
    ));
    // Zero axis.
    let zero = robot_from(&ur10.replacen("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>", 1));
    assert!(matches!(
        SerialChain::from_urdf(&zero, "base", "tool0"),
        Err(KinematicsError::ZeroAxis { .. })
    ));
    // Limits in degrees.
    let deg = robot_from(&ur10.replacen(
        "lower=\"-6.283185307179586\" upper=\"6.283185307179586\"",
        "lower=\"-360\" upper=\"360\"",
        1,
    ));
    let err = SerialChain::from_urdf(&deg, "base", "tool0").unwrap_err();
    assert!(
        matches!(err, KinematicsError::ImplausibleLimit { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("degrees"));
    // Prismatic actuated joint.
    let pri = robot_from(&ur10.replacen("type=\"revolute\"", "type=\"prismatic\"", 1));
    assert!(matches!(
        SerialChain::from_urdf(&pri, "base", "tool0"),
        Err(KinematicsError::UnsupportedJointType { .. })
    ));
    // Mimic of an unknown joint.
    let gripper = gripper_text();
    let bad_mimic = robot_from(&gripper.replacen(
        "<mimic joint=\"finger_joint\"",
        "<mimic joint=\"no_such_joint\"",
        1,
    ));
    let err = KinematicTree::from_urdf(&bad_mimic).unwrap_err();
    assert!(
        matches!(&err, KinematicsError::UnknownMimicSource { source_joint, .. } if source_joint == "no_such_joint"),
        "{err}"
    );
    // A mimic joint inside a SerialChain is refused, with a pointer to KinematicTree.
    let err = SerialChain::from_urdf(
        &robot_from(&gripper),
        "robotiq_arg2f_base_link",
        "left_inner_finger_pad",
    )
    .unwrap_err();
    assert!(matches!(err, KinematicsError::MimicInSerialChain { .. }));
    // A cycle: make base_link the child of wrist_3_link as well... (two parents) and a loop.
    let two_parents =
        robot_from(&ur10.replacen("<child link=\"tool0\"/>", "<child link=\"base\"/>", 1));
    assert!(matches!(
        KinematicTree::from_urdf(&two_parents),
        Err(KinematicsError::MultipleParents { .. })
    ));
    let loop_urdf = r#"<robot name="loop"><link name="a"/><link name="b"/><link name="c"/>
        <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
        <joint name="bc" type="fixed"><parent link="b"/><child link="c"/></joint>
        <joint name="cb" type="fixed"><parent link="c"/><child link="a"/></joint></robot>"#;
    assert!(matches!(
        KinematicTree::from_urdf(&robot_from(loop_urdf)),
        Err(KinematicsError::NoRoot)
    ));
    let island = r#"<robot name="island"><link name="r"/><link name="a"/><link name="b"/>
        <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
        <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#;
    assert!(matches!(
        KinematicTree::from_urdf(&robot_from(island)),
        Err(KinematicsError::Cycle { .. })
    ));
}

#[test]
fn joint_limit_plausibility() {
    assert!(check_joint_limits_plausible(&UR_LIMITS).is_ok());
    assert!(check_joint_limits_plausible(&[(-2.0 * TAU, 2.0 * TAU)]).is_ok());
    let err = check_joint_limits_plausible(&[(-TAU, TAU), (-360.0, 360.0)]).unwrap_err();
    assert_eq!(
        err,
        KinematicsError::ImplausibleLimit {
            joint: "#1".into(),
            value: -360.0
        }
    );
    assert!(err.to_string().contains("degrees"), "{err}");
    assert!(check_joint_limits_plausible(&[(0.0, 180.0)]).is_err());
    assert!(matches!(
        check_joint_limits_plausible(&[(1.0, -1.0)]),
        Err(KinematicsError::InvalidLimits { .. })
    ));
    assert!(check_joint_limits_plausible(&[(f64::NAN, 1.0)]).is_err());
    assert!(check_joint_limits_plausible(&[(f64::NEG_INFINITY, 1.0)]).is_err());
}
