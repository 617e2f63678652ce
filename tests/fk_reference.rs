//! FK/IK against `data/reference/ur10_fk_reference.json` (yourdfpy on the ur_description URDF,
//! cross-checked with roboticstoolbox DH; IK counts from ur_analytic_ik). Every test name
//! starts with `fk_reference` so `cargo test --release fk_reference` runs exactly these.
//!
//! Frames: the JSON's `T_base_tool0` is `tool0` in URDF `base` = DH frame 0; `T_base_link_tool0`
//! is `tool0` in URDF `base_link` (Rz(pi) from `base`).

use std::f64::consts::TAU;

use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};
use pickcell::kinematics::{JointVector, SerialChain, UrModel};
use serde::Deserialize;

#[derive(Deserialize)]
struct Reference {
    samples: Vec<Sample>,
}

#[derive(Deserialize)]
struct Sample {
    q: Vec<f64>,
    #[serde(rename = "T_base_tool0")]
    t_base_tool0: [[f64; 4]; 4],
    #[serde(rename = "T_base_link_tool0")]
    t_base_link_tool0: [[f64; 4]; 4],
    n_ik_solutions: usize,
}

impl Sample {
    fn q(&self) -> JointVector {
        let mut q = [0.0; 6];
        q.copy_from_slice(&self.q);
        q
    }
}

fn load() -> Reference {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/reference/ur10_fk_reference.json"
    );
    let text = std::fs::read_to_string(path).expect("reference JSON readable");
    let r: Reference = serde_json::from_str(&text).expect("reference JSON parses");
    assert_eq!(r.samples.len(), 200);
    r
}

fn urdf() -> urdf_rs::Robot {
    urdf_rs::read_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/robots/ur10/ur10.urdf"
    ))
    .expect("ur10.urdf parses")
}

fn mat(rows: &[[f64; 4]; 4]) -> Matrix4<f64> {
    Matrix4::from_fn(|i, j| rows[i][j])
}

/// Translation error (m) and rotation error angle (rad) of `iso` against a 4x4 reference.
/// The angle uses atan2 of the skew and symmetric parts, accurate for tiny angles (a
/// quaternion's `2*acos(w)` is not: it reads 0 below ~1e-8 rad).
fn pose_error(iso: &Isometry3<f64>, reference: &Matrix4<f64>) -> (f64, f64) {
    let m = iso.to_homogeneous();
    let dt = (m.fixed_view::<3, 1>(0, 3) - reference.fixed_view::<3, 1>(0, 3)).norm();
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into();
    let r_ref: Matrix3<f64> = reference.fixed_view::<3, 3>(0, 0).into();
    let e = r_ref.transpose() * r;
    let skew = Vector3::new(
        e[(2, 1)] - e[(1, 2)],
        e[(0, 2)] - e[(2, 0)],
        e[(1, 0)] - e[(0, 1)],
    );
    let angle = (0.5 * skew.norm()).atan2(0.5 * (e.trace() - 1.0));
    (dt, angle)
}

fn iso_from(reference: &Matrix4<f64>) -> Isometry3<f64> {
    let r: Matrix3<f64> = reference.fixed_view::<3, 3>(0, 0).into();
    Isometry3::from_parts(
        Translation3::new(reference[(0, 3)], reference[(1, 3)], reference[(2, 3)]),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    )
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d)
}

fn chain_errors(root: &str, pick: fn(&Sample) -> &[[f64; 4]; 4]) -> (f64, f64) {
    let chain = SerialChain::from_urdf(&urdf(), root, "tool0").expect("chain builds");
    assert_eq!(chain.dof(), 6);
    let tool0 = chain.link_index("tool0").expect("tool0 in chain");
    let mut poses = vec![Isometry3::identity(); chain.link_names().len()];
    let (mut max_t, mut max_r) = (0.0f64, 0.0f64);
    for s in &load().samples {
        chain.fk_links(&s.q, &mut poses);
        let (dt, dr) = pose_error(&poses[tool0], &mat(pick(s)));
        let (dt1, dr1) = pose_error(&chain.fk(&s.q, tool0), &mat(pick(s)));
        max_t = max_t.max(dt).max(dt1);
        max_r = max_r.max(dr).max(dr1);
    }
    (max_t, max_r)
}

/// Chain rooted at `base`: the path walks up from `base` to its parent `base_link` (inverse of
/// the fixed Rz(pi) origin) and down the arm, so poses are directly `T_base_<link>`.
#[test]
fn fk_reference_serial_chain_base_to_tool0() {
    let (t, r) = chain_errors("base", |s| &s.t_base_tool0);
    println!(
        "SerialChain base->tool0 vs T_base_tool0: max translation {t:.3e} m, rotation {r:.3e} rad"
    );
    assert!(t <= 1e-9 && r <= 1e-9, "translation {t:e}, rotation {r:e}");
}

#[test]
fn fk_reference_serial_chain_base_link_to_tool0() {
    let (t, r) = chain_errors("base_link", |s| &s.t_base_link_tool0);
    println!(
        "SerialChain base_link->tool0 vs T_base_link_tool0: max translation {t:.3e} m, rotation {r:.3e} rad"
    );
    assert!(t <= 1e-9 && r <= 1e-9, "translation {t:e}, rotation {r:e}");
}

#[test]
fn fk_reference_serial_chain_link_names() {
    let chain = SerialChain::from_urdf(&urdf(), "base", "tool0").expect("chain builds");
    let expected = [
        "base",
        "base_link",
        "base_link_inertia",
        "shoulder_link",
        "upper_arm_link",
        "forearm_link",
        "wrist_1_link",
        "wrist_2_link",
        "wrist_3_link",
        "ft_frame",
        "flange",
        "tool0",
    ];
    assert_eq!(chain.link_names(), expected);
    let names = [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ];
    assert_eq!(chain.joint_names(), names);
    let limits = chain.joint_limits();
    assert_eq!(limits[2].lower_rad, -std::f64::consts::PI);
    assert_eq!(limits[0].upper_rad, TAU);
    assert_eq!(limits[5].velocity_rad_s, std::f64::consts::PI);
}

#[test]
fn fk_reference_dh_ur10() {
    let (mut max_t, mut max_r) = (0.0f64, 0.0f64);
    for s in &load().samples {
        let (dt, dr) = pose_error(&UrModel::UR10.fk(&s.q()), &mat(&s.t_base_tool0));
        max_t = max_t.max(dt);
        max_r = max_r.max(dr);
    }
    println!(
        "UrModel::UR10.fk vs T_base_tool0: max translation {max_t:.3e} m, rotation {max_r:.3e} rad"
    );
    // The URDF twists are 1.570796327 (not pi/2) and carry ~1e-11 m offsets: the reference
    // README quotes 6.1e-10 max element difference between DH and URDF.
    assert!(
        max_t <= 1e-9 && max_r <= 1e-9,
        "translation {max_t:e}, rotation {max_r:e}"
    );
}

/// Sample 0 (all zeros) and 1 (`[0,-pi/2,0,-pi/2,0,0]`) have q5 = 0: only q4 + q6 is defined.
fn wrist_singular_sample(s: &Sample) -> bool {
    s.q[4].sin().abs() < 1e-6
}

/// Closest IK solution to `q`, max joint difference mod 2pi; for a wrist-singular sample only
/// q1, q2, q3, q5 and the determined sum q4 + q6 are compared.
fn recovery_error(
    sols: &pickcell::kinematics::IkSolutions,
    q: &JointVector,
    wrist_singular: bool,
) -> f64 {
    sols.iter()
        .map(|sol| {
            if wrist_singular {
                let d = [0usize, 1, 2, 4].map(|j| angle_diff(sol.q[j], q[j]));
                let sum = angle_diff(sol.q[3] + sol.q[5], q[3] + q[5]);
                d.into_iter().fold(sum, f64::max)
            } else {
                (0..6)
                    .map(|j| angle_diff(sol.q[j], q[j]))
                    .fold(0.0, f64::max)
            }
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn fk_reference_ik_recovers_q() {
    let model = UrModel::UR10;
    let (mut worst_ref, mut worst_ref_sample) = (0.0f64, 0);
    let (mut worst_dh, mut worst_dh_sample) = (0.0f64, 0);
    let (mut worst_fk_t, mut worst_fk_r) = (0.0f64, 0.0f64);
    let mut within_1e9 = 0;
    for (i, s) in load().samples.iter().enumerate() {
        let t_ref = mat(&s.t_base_tool0);
        let sols = model.ik(&iso_from(&t_ref));
        assert!(!sols.is_empty(), "sample {i}: no IK solution");
        for sol in sols.iter() {
            assert!(sol.q.iter().all(|v| v.is_finite()));
            assert!(
                sol.q
                    .iter()
                    .all(|v| *v > -std::f64::consts::PI && *v <= std::f64::consts::PI)
            );
            let (dt, dr) = pose_error(&model.fk(&sol.q), &t_ref);
            worst_fk_t = worst_fk_t.max(dt);
            worst_fk_r = worst_fk_r.max(dr);
        }
        let q = s.q();
        if wrist_singular_sample(s) {
            // Not asserted: the reference pose is 2e-10 off the DH model, enough to make q6
            // (and with it q234 and the elbow) a different member of the singular family.
            let e = recovery_error(&sols, &q, true);
            println!(
                "sample {i} (wrist-singular, q4+q6 compared): closest solution off by {e:.3e} rad"
            );
            continue;
        }
        let e = recovery_error(&sols, &q, false);
        within_1e9 += usize::from(e <= 1e-9);
        if e > worst_ref {
            (worst_ref, worst_ref_sample) = (e, i);
        }
        // The same q through the DH model's own FK: isolates the IK's accuracy.
        let e = recovery_error(&model.ik(&model.fk(&q)), &q, false);
        if e > worst_dh {
            (worst_dh, worst_dh_sample) = (e, i);
        }
    }
    println!(
        "IK recovers q (mod 2pi) of the 198 non-singular samples: from T_base_tool0 within {worst_ref:.3e} rad \
         (worst sample {worst_ref_sample}; {within_1e9}/198 within 1e-9), from UR10.fk(q) within {worst_dh:.3e} rad (worst sample {worst_dh_sample}); \
         FK(IK(T_base_tool0)) residual {worst_fk_t:.3e} m / {worst_fk_r:.3e} rad"
    );
    assert!(worst_fk_t <= 1e-12 && worst_fk_r <= 1e-12);
    assert!(
        worst_dh <= 1e-9,
        "DH-pose q recovery {worst_dh:e} rad at sample {worst_dh_sample}"
    );
    // From the reference poses the bound is set by the URDF-vs-DH model difference (<= 6.1e-10
    // element-wise), amplified near the wrist singularity: sample 151 has sin q5 = 0.0105 and
    // ur_analytic_ik misses its q by the same 1.8e-7 rad.
    assert!(
        worst_ref <= 3e-7,
        "reference q recovery {worst_ref:e} rad at sample {worst_ref_sample}"
    );
}

#[test]
fn fk_reference_ik_solution_counts() {
    let model = UrModel::UR10;
    let samples = load().samples;
    let mut agree = 0;
    let mut histogram = std::collections::BTreeMap::new();
    for (i, s) in samples.iter().enumerate() {
        let n = model.ik(&iso_from(&mat(&s.t_base_tool0))).len();
        *histogram.entry((n, s.n_ik_solutions)).or_insert(0) += 1;
        if n == s.n_ik_solutions {
            agree += 1;
        } else {
            println!(
                "sample {i}: ours {n}, ur_analytic_ik {}, q {:?}",
                s.n_ik_solutions, s.q
            );
        }
        // Well defined away from the wrist singularity, where merging is a convention.
        if !wrist_singular_sample(s) {
            assert_eq!(n, s.n_ik_solutions, "sample {i}");
        }
    }
    println!(
        "solution counts agree with ur_analytic_ik for {agree}/200; (ours, theirs) -> samples: {histogram:?}"
    );
}
