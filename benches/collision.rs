//! Collision benchmarks on the default cell, 4 mm margin: `cargo bench --bench collision`.
//!
//! - `check/uniform`: configurations drawn uniformly within the joint limits (many hit the
//!   worktable early, as a sampling planner sees them).
//! - `check/free`: only collision-free ones drawn the same way: every pair is examined.
//! - `check/press`: the worst case, the arm reaching deep into the press throat at the placing
//!   pose with the part in the gripper, and small perturbations of it (fixture, press body and
//!   head all within centimetres).
//! - `motion/1rad`: straight joint-space edges of 1 rad (Euclidean) between free
//!   configurations, by conservative advancement.
//!
//! Inputs are seeded (ChaCha8, seed printed by the bench); `benches/peers/` runs FCL on the
//! same solids and configurations for the ratio.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pickcell::cell::selfcheck::reach;
use pickcell::cell::{Cell, CollisionWorld};
use pickcell::kinematics::JointVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const SEED: u64 = 20261214;
const MARGIN_M: f64 = 0.004;

fn uniform(cell: &Cell, rng: &mut ChaCha8Rng) -> JointVector {
    std::array::from_fn(|j| {
        rng.random_range(cell.robot.limits[j].lower_rad..cell.robot.limits[j].upper_rad)
    })
}

fn free_configs(
    cell: &Cell,
    world: &CollisionWorld,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<JointVector> {
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let q = uniform(cell, rng);
        if world.is_free(&q, MARGIN_M) {
            out.push(q);
        }
    }
    out
}

/// The placing configurations with the part carried, and perturbations of up to 0.02 rad
/// that stay collision-free at the contact clearance.
fn press_configs(cell: &Cell, rng: &mut ChaCha8Rng) -> (CollisionWorld, Vec<JointVector>) {
    let grasp = &cell.file.grasps[0];
    let world = cell.placing_world(grasp).expect("grasp opening");
    let tool0 = cell.placing_tool0(grasp);
    let base = reach(cell, &world, "PP", &tool0, cell.contact_clearance_m).free();
    assert!(!base.is_empty(), "the default cell's PP is reachable");
    let mut out = Vec::new();
    while out.len() < 1000 {
        let q0 = base[out.len() % base.len()];
        let q: JointVector = std::array::from_fn(|j| q0[j] + rng.random_range(-0.02..0.02));
        if world.is_free(&q, cell.contact_clearance_m) {
            out.push(q);
        }
    }
    (world, out)
}

fn bench_check(c: &mut Criterion) {
    let cell = Cell::default_cell().expect("default cell");
    println!("seed {SEED}");
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let uniform_qs: Vec<JointVector> = (0..1000).map(|_| uniform(&cell, &mut rng)).collect();
    let free_qs = free_configs(&cell, &cell.world, 1000, &mut rng);
    let (press_world, press_qs) = press_configs(&cell, &mut rng);
    let free_share = uniform_qs
        .iter()
        .filter(|q| cell.world.is_free(q, MARGIN_M))
        .count();
    println!(
        "uniform configurations collision-free at 4 mm: {free_share} / {}",
        uniform_qs.len()
    );

    let mut group = c.benchmark_group("check");
    group.throughput(Throughput::Elements(1));
    for (name, world, qs) in [
        ("uniform", &cell.world, &uniform_qs),
        ("free", &cell.world, &free_qs),
        ("press", &press_world, &press_qs),
    ] {
        let mut i = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(world.first_collision(black_box(&qs[i]), MARGIN_M))
            })
        });
    }
    group.finish();
}

fn bench_motion(c: &mut Criterion) {
    let cell = Cell::default_cell().expect("default cell");
    let mut rng = ChaCha8Rng::seed_from_u64(SEED + 1);
    let starts = free_configs(&cell, &cell.world, 400, &mut rng);
    let edges: Vec<(JointVector, JointVector)> = starts
        .iter()
        .map(|q0| {
            let dir: [f64; 6] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let norm = dir.iter().map(|v| v * v).sum::<f64>().sqrt();
            (*q0, std::array::from_fn(|j| q0[j] + dir[j] / norm))
        })
        .collect();
    let free = edges
        .iter()
        .filter(|(a, b)| cell.world.check_motion(a, b, MARGIN_M).is_free())
        .count();
    println!(
        "1 rad edges from free starts that are free: {free} / {}",
        edges.len()
    );
    let mut group = c.benchmark_group("motion");
    group.throughput(Throughput::Elements(1));
    let mut i = 0;
    group.bench_function("1rad", |b| {
        b.iter(|| {
            i = (i + 1) % edges.len();
            let (q0, q1) = &edges[i];
            black_box(
                cell.world
                    .check_motion(black_box(q0), black_box(q1), MARGIN_M),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench_check, bench_motion);
criterion_main!(benches);
