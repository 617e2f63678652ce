//! Grasp and configuration analysis (paper 6.2-6.3) of one arrangement of 10 parts on the
//! default cell: `cargo bench --bench grasp`. The arrangements are the seeded random drops of
//! the pickability statistics (stable poses with their probabilities, touching parts and
//! parts on the walls as obstacles). The budget is 5 ms for 10 parts; the paper took 0.85 s
//! (Table II). There is no peer library doing this analysis to run beside it.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pickcell::cell::Cell;
use pickcell::grasp::{Analyser, GraspPlan, random_arrangement};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const SEED: u64 = 20261215;

fn bench_analysis(c: &mut Criterion) {
    let cell = Cell::default_cell().expect("default cell");
    let plans = GraspPlan::all(&cell);
    let analyser = Analyser::new(&cell, &plans).expect("analyser");
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let scenes: Vec<_> = (0..100)
        .map(|_| random_arrangement(&cell, 10, 0.5e-3, &mut rng))
        .collect();
    println!("seed {SEED}, {} arrangements of 10 parts", scenes.len());
    let mut i = 0;
    c.bench_function("grasp_analysis/10_parts", |b| {
        b.iter(|| {
            i = (i + 1) % scenes.len();
            black_box(analyser.analyse(&cell, black_box(&scenes[i])))
        })
    });
}

criterion_group!(benches, bench_analysis);
criterion_main!(benches);
