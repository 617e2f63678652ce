//! Renderer benchmarks on the default cell: `cargo bench --bench render`.
//!
//! - `render/lut`: building the per-pixel ray LUT of the 2448x2048 camera (once per camera).
//! - `render/mask_10_parts`, `render/mono8_10_parts`: one frame from the image capture pose
//!   with 10 ring terminals lying flat at seeded random positions and yaws (single thread);
//!   `render/mask_10_parts_reused_buffers` the same into a `LabelImage` kept across frames,
//!   `render/background_only_reused_buffers` the table alone.
//!
//! Inputs are seeded (ChaCha8, seed printed by the bench).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Isometry3, Vector3};
use pickcell::cell::Cell;
use pickcell::vision::PinholeCamera;
use pickcell::vision::render::{Renderer, Scene, Shading, TableGeometry};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const SEED: u64 = 20261214;

fn poses(cell: &Cell) -> Vec<Isometry3<f64>> {
    println!("seed {SEED}");
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let normal = Vector3::from(cell.file.grasps[0].rest_normal_part);
    (0..10)
        .map(|_| {
            let (x, y) = (rng.random_range(-0.17..0.17), rng.random_range(-0.12..0.12));
            cell.part_on_table(x, y, rng.random_range(0.0..std::f64::consts::TAU), &normal)
        })
        .collect()
}

fn bench_render(c: &mut Criterion) {
    let cell = Cell::default_cell().expect("default cell");
    let camera = PinholeCamera::from_spec(&cell.file.camera);
    let poses = poses(&cell);
    let scene = Scene {
        t_base_camera: cell.t_base_tool0_icp * cell.t_tool0_camera,
        camera,
        table: TableGeometry::from_spec(&cell.file.light_table, cell.t_base_table),
        parts: poses.iter().map(|p| (&cell.part.mesh, *p)).collect(),
    };
    let renderer = Renderer::new(&camera);
    let shading = Shading::default();
    println!("{} triangles per part", cell.part.mesh.triangles.len());

    let mut group = c.benchmark_group("render");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(8));
    group.bench_function("mask_10_parts", |b| {
        b.iter(|| black_box(renderer.render_mask(black_box(&scene))))
    });
    group.bench_function("mono8_10_parts", |b| {
        b.iter(|| black_box(renderer.render_mono8(black_box(&scene), &shading)))
    });
    let mut reused = renderer.render_mask(&scene);
    group.bench_function("mask_10_parts_reused_buffers", |b| {
        b.iter(|| renderer.render_mask_into(black_box(&scene), &mut reused))
    });
    let empty = Scene {
        parts: vec![],
        ..scene.clone()
    };
    group.bench_function("background_only_reused_buffers", |b| {
        b.iter(|| renderer.render_mask_into(black_box(&empty), &mut reused))
    });
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    group.bench_function("lut", |b| {
        b.iter(|| black_box(Renderer::new(black_box(&camera))))
    });
    group.finish();
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
