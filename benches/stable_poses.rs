//! Stable-pose benchmark on the three part meshes: `cargo bench --bench stable_poses`.
//!
//! Times [`stable_poses`] alone (mesh loaded and CoG computed outside the loop), the same
//! work trimesh's `compute_stable_poses` does; tests/data/stable_poses_reference.json holds
//! trimesh's best-of-10 time on each mesh (`trimesh_best_ms`) for the ratio.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use pickcell::geometry::{StablePoseParams, load_mesh, mass_properties, stable_poses};

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut group = c.benchmark_group("stable_poses");
    for (file, scale) in [
        ("ring_terminal_m5_6mm2.stl", 0.001),
        ("featuretype.STL", 0.0254),
        ("idler_riser.STL", 0.0254),
    ] {
        let mesh = load_mesh(&root.join("data/parts").join(file), scale).expect("part mesh");
        let cog = mass_properties(&mesh, 1000.0)
            .expect("mass properties")
            .centre_of_gravity;
        let params = StablePoseParams::default();
        group.bench_function(file, |b| {
            b.iter(|| stable_poses(black_box(&mesh), black_box(&cog), &params))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
