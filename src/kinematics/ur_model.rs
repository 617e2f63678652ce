//! Nominal DH parameters of the UR family and their closed-form forward kinematics.

use nalgebra::{Isometry3, Matrix3, Quaternion, Rotation3, Translation3, UnitQuaternion};

/// Joint angles in the order shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2, wrist_3 (rad).
pub type JointVector = [f64; 6];

/// `T_base_link_dh0`: the pose of the UR controller "Base" frame (DH frame 0, URDF link
/// `base`) in the URDF `base_link` frame, a rotation of pi about z.
///
/// pickcell's cell frame is `base_link` (REP-103: x forward, z up) while the DH model and the
/// pendant use `base` (x backward). Convert with
/// `t_base_link_tool0 = t_base_link_dh0() * t_dh0_tool0`. The quaternion is built exactly
/// (`w = 0`, `k = 1`), so the conversion only flips signs and adds no rounding.
///
/// ```
/// use pickcell::kinematics::t_base_link_dh0;
/// let p = t_base_link_dh0() * nalgebra::Point3::new(1.0, 2.0, 3.0);
/// assert_eq!((p.x, p.y, p.z), (-1.0, -2.0, 3.0));
/// ```
pub fn t_base_link_dh0() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::new_unchecked(Quaternion::new(0.0, 0.0, 0.0, 1.0)),
    )
}

/// Standard (distal) DH parameters of one UR arm type, in metres.
///
/// `alpha = [pi/2, 0, 0, pi/2, -pi/2, 0]`, `a = [0, a2, a3, 0, 0, 0]`,
/// `d = [d1, 0, 0, d4, d5, d6]`, `theta_i = q_i` (no joint offsets): the convention of
/// Universal Robots' published DH tables and of `ur_kinematics`. Frame 0 is the controller's
/// Base frame (URDF `base`, see [`t_base_link_dh0`]), frame 6 is URDF `tool0`.
///
/// The constants are the nominal tables; they agree with `config/<type>/default_kinematics.yaml`
/// of UniversalRobots/Universal_Robots_ROS2_Description 2.4.5 (z/x offsets of the shoulder,
/// upper arm, forearm, wrist joints) up to that file's ~1e-11 m rounding terms and its
/// `1.570796327` rad twist. A real arm is calibrated: expect 1-2 mm differences.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UrModel {
    /// Lower-case model name, e.g. `"ur10e"`.
    pub name: &'static str,
    /// Shoulder height, m.
    pub d1: f64,
    /// Upper arm length (negative in UR's convention), m.
    pub a2: f64,
    /// Forearm length (negative), m.
    pub a3: f64,
    /// Shoulder-to-wrist lateral offset, m.
    pub d4: f64,
    /// Wrist 1 -> wrist 2 offset, m.
    pub d5: f64,
    /// Wrist 2 -> flange offset, m.
    pub d6: f64,
}

impl UrModel {
    /// UR3 (CB3).
    pub const UR3: UrModel = UrModel {
        name: "ur3",
        d1: 0.1519,
        a2: -0.24365,
        a3: -0.21325,
        d4: 0.11235,
        d5: 0.08535,
        d6: 0.0819,
    };
    /// UR5 (CB3).
    pub const UR5: UrModel = UrModel {
        name: "ur5",
        d1: 0.089159,
        a2: -0.425,
        a3: -0.39225,
        d4: 0.10915,
        d5: 0.09465,
        d6: 0.0823,
    };
    /// UR10 (CB3).
    pub const UR10: UrModel = UrModel {
        name: "ur10",
        d1: 0.1273,
        a2: -0.612,
        a3: -0.5723,
        d4: 0.163941,
        d5: 0.1157,
        d6: 0.0922,
    };
    /// UR3e.
    pub const UR3E: UrModel = UrModel {
        name: "ur3e",
        d1: 0.15185,
        a2: -0.24355,
        a3: -0.2132,
        d4: 0.13105,
        d5: 0.08535,
        d6: 0.0921,
    };
    /// UR5e.
    pub const UR5E: UrModel = UrModel {
        name: "ur5e",
        d1: 0.1625,
        a2: -0.425,
        a3: -0.3922,
        d4: 0.1333,
        d5: 0.0997,
        d6: 0.0996,
    };
    /// UR10e.
    pub const UR10E: UrModel = UrModel {
        name: "ur10e",
        d1: 0.1807,
        a2: -0.6127,
        a3: -0.57155,
        d4: 0.17415,
        d5: 0.11985,
        d6: 0.11655,
    };
    /// UR16e.
    pub const UR16E: UrModel = UrModel {
        name: "ur16e",
        d1: 0.1807,
        a2: -0.4784,
        a3: -0.36,
        d4: 0.17415,
        d5: 0.11985,
        d6: 0.11655,
    };

    /// Every model above.
    pub const ALL: [UrModel; 7] = [
        Self::UR3,
        Self::UR5,
        Self::UR10,
        Self::UR3E,
        Self::UR5E,
        Self::UR10E,
        Self::UR16E,
    ];

    /// Looks a model up by name, case-insensitively (`"ur10"`, `"UR10e"`, ...).
    ///
    /// ```
    /// use pickcell::kinematics::UrModel;
    /// assert_eq!(UrModel::by_name("UR10e").map(|m| m.d1), Some(0.1807));
    /// assert!(UrModel::by_name("ur11").is_none());
    /// ```
    pub fn by_name(name: &str) -> Option<UrModel> {
        Self::ALL
            .into_iter()
            .find(|m| m.name.eq_ignore_ascii_case(name))
    }

    /// `T_dh0_tool0`, the product `A1 * ... * A6` in closed form.
    ///
    /// Joints 2, 3, 4 are parallel, so the product collapses to
    /// `R = Rz(q1) Rx(pi/2) Rz(q2+q3+q4) Ry(-q5) Rz(q6)` and a planar position; see the source
    /// for the derivation (no 4x4 products: six `sin_cos` and ~60 flops).
    ///
    /// ```
    /// use pickcell::kinematics::UrModel;
    /// let t = UrModel::UR10.fk(&[0.0; 6]);
    /// // Stretched along -x of the Base frame: a2 + a3, -(d4 + d6), d1 - d5.
    /// assert!((t.translation.vector - nalgebra::Vector3::new(-1.1843, -0.256141, 0.0116)).norm() < 1e-12);
    /// ```
    pub fn fk(&self, q: &JointVector) -> Isometry3<f64> {
        let (r, p) = self.fk_parts(q);
        Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
        )
    }

    /// Rotation matrix and translation of `T_dh0_tool0`.
    pub(crate) fn fk_parts(&self, q: &JointVector) -> (Matrix3<f64>, [f64; 3]) {
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        let (s234, c234) = (q[1] + q[2] + q[3]).sin_cos();
        let (s5, c5) = q[4].sin_cos();
        let (s6, c6) = q[5].sin_cos();
        // In frame 1 (after A1), M = Rz(q234) Ry(-q5) Rz(q6); its rows m0, m1, m2.
        let m0 = [
            c234 * c5 * c6 - s234 * s6,
            -c234 * c5 * s6 - s234 * c6,
            -c234 * s5,
        ];
        let m1 = [
            s234 * c5 * c6 + c234 * s6,
            -s234 * c5 * s6 + c234 * c6,
            -s234 * s5,
        ];
        let m2 = [s5 * c6, -s5 * s6, c5];
        // R = Rz(q1) Rx(pi/2) M: rows c1*m0 + s1*m2, s1*m0 - c1*m2, m1.
        let r = Matrix3::new(
            c1 * m0[0] + s1 * m2[0],
            c1 * m0[1] + s1 * m2[1],
            c1 * m0[2] + s1 * m2[2],
            s1 * m0[0] - c1 * m2[0],
            s1 * m0[1] - c1 * m2[1],
            s1 * m0[2] - c1 * m2[2],
            m1[0],
            m1[1],
            m1[2],
        );
        // tool0 origin in frame 1, then p = (c1 x + s1 z, s1 x - c1 z, d1 + y).
        let x = self.a2 * c2 + self.a3 * c23 + self.d5 * s234 - self.d6 * c234 * s5;
        let y = self.a2 * s2 + self.a3 * s23 - self.d5 * c234 - self.d6 * s234 * s5;
        let z = self.d4 + self.d6 * c5;
        (r, [c1 * x + s1 * z, s1 * x - c1 * z, self.d1 + y])
    }
}
