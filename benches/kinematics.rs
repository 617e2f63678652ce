//! Kinematics benchmarks: `cargo bench --bench kinematics`.
//!
//! - `ik_all_solutions`: `UrModel::UR10.ik` on the 200 reference poses `T_base_tool0` of
//!   `data/reference/ur10_fk_reference.json`, one pose per iteration, cycling (the same poses
//!   `benches/peers/ik_peer.py` feeds to ur_analytic_ik; see `benches/peers/README.md`).
//! - `ik_within_limits`: the same poses with the UR10 URDF limits (+-2pi, elbow +-pi).
//! - `fk_serial_chain`: `SerialChain::fk_links` of ur10.urdf `base_link -> tool0` (12 links).
//! - `fk_dh`: `UrModel::UR10.fk`.
//!
//! Random joint vectors are seeded (ChaCha8, seed 7).

use std::f64::consts::{PI, TAU};
use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};
use pickcell::kinematics::{JointVector, SerialChain, UrModel};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn reference_poses() -> Vec<Isometry3<f64>> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/reference/ur10_fk_reference.json"
    );
    let text = std::fs::read_to_string(path).expect("reference JSON");
    let json: serde_json::Value = serde_json::from_str(&text).expect("reference JSON parses");
    let samples = json["samples"].as_array().expect("samples");
    samples
        .iter()
        .map(|s| {
            let m = |i: usize, j: usize| s["T_base_tool0"][i][j].as_f64().expect("number");
            let r = Matrix3::from_fn(m);
            Isometry3::from_parts(
                Translation3::new(m(0, 3), m(1, 3), m(2, 3)),
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
            )
        })
        .collect()
}

fn random_qs(n: usize) -> Vec<JointVector> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    (0..n)
        .map(|_| {
            std::array::from_fn(|j| {
                if j == 2 {
                    rng.random_range(-PI..PI)
                } else {
                    rng.random_range(-TAU..TAU)
                }
            })
        })
        .collect()
}

fn ik_all_solutions(c: &mut Criterion) {
    let poses = reference_poses();
    let mut group = c.benchmark_group("ik_all_solutions");
    let mut i = 0;
    group.bench_function("ur10_reference_pose", |b| {
        b.iter(|| {
            i = (i + 1) % poses.len();
            black_box(UrModel::UR10.ik(black_box(&poses[i])))
        })
    });
    group.finish();
}

fn ik_within_limits(c: &mut Criterion) {
    let poses = reference_poses();
    let limits = [
        (-TAU, TAU),
        (-TAU, TAU),
        (-PI, PI),
        (-TAU, TAU),
        (-TAU, TAU),
        (-TAU, TAU),
    ];
    let mut out = Vec::with_capacity(8 * 64);
    let mut group = c.benchmark_group("ik_within_limits");
    let mut i = 0;
    group.bench_function("ur10_reference_pose_urdf_limits", |b| {
        b.iter(|| {
            i = (i + 1) % poses.len();
            out.clear();
            UrModel::UR10.ik_within_limits(black_box(&poses[i]), &limits, &mut out);
            black_box(out.len())
        })
    });
    group.finish();
}

fn fk_serial_chain(c: &mut Criterion) {
    let robot = urdf_rs::read_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/robots/ur10/ur10.urdf"
    ))
    .expect("ur10.urdf");
    let chain = SerialChain::from_urdf(&robot, "base_link", "tool0").expect("chain");
    let qs = random_qs(1024);
    let mut out = vec![Isometry3::identity(); chain.link_names().len()];
    let mut group = c.benchmark_group("fk_serial_chain");
    let mut i = 0;
    group.bench_function("ur10_urdf_all_links", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            chain.fk_links(black_box(&qs[i]), &mut out);
            black_box(&out);
        })
    });
    group.finish();
}

fn fk_dh(c: &mut Criterion) {
    let qs = random_qs(1024);
    let mut group = c.benchmark_group("fk_dh");
    let mut i = 0;
    group.bench_function("ur10_tool0", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(UrModel::UR10.fk(black_box(&qs[i])))
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = ik_all_solutions, ik_within_limits, fk_serial_chain, fk_dh
}
criterion_main!(benches);
