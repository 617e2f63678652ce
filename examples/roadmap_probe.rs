//! Builds the default cell's roadmap and extends it with the precomputed paths, printing the
//! time of each stage and the connectivity per world:
//! `cargo run --release --example roadmap_probe`.

use pickcell::cell::Cell;
use pickcell::grasp::GraspPlan;
use pickcell::motion::PrmParams;
use pickcell::motion::cell_roadmap::build_roadmap;
use std::time::Instant;

fn main() {
    let cell = Cell::default_cell().unwrap();
    let plans = GraspPlan::all(&cell);
    let t = Instant::now();
    let mut last = String::new();
    let worlds = pickcell::motion::cell_roadmap::roadmap_worlds(&cell, &plans).unwrap();
    let mut rm = build_roadmap(
        &cell,
        &plans,
        &worlds,
        &PrmParams::default(),
        &mut |s, d, n| {
            if s != last {
                eprintln!("{:.2}s {s}", t.elapsed().as_secs_f64());
                last = s.to_string();
            }
            let _ = (d, n);
        },
    );
    eprintln!(
        "{:.2}s done: {} nodes {} edges",
        t.elapsed().as_secs_f64(),
        rm.nodes.len(),
        rm.edges.len()
    );
    for w in 0..rm.worlds {
        let free = rm
            .edges
            .iter()
            .filter(|e| e.verdicts[w] == pickcell::motion::Verdict::Free)
            .count();
        eprintln!(
            "world {w}: free {free}, connectivity {:?}",
            rm.connectivity(w)
        );
    }
    let t = Instant::now();
    let analyser = pickcell::grasp::Analyser::new(&cell, &plans).unwrap();
    let rep = pickcell::motion::precomputed::extend_roadmap(
        &cell,
        &analyser,
        &worlds,
        &mut rm,
        &Default::default(),
        &mut |_, _, _| {},
    );
    eprintln!(
        "{:.2}s extended: cases {} pickable {} added {} failed {} stored {}; now {} nodes {} edges",
        t.elapsed().as_secs_f64(),
        rep.cases,
        rep.pickable_cases,
        rep.paths_added,
        rep.paths_failed,
        rep.stored.len(),
        rm.nodes.len(),
        rm.edges.len()
    );
    for w in 0..rm.worlds {
        eprintln!("world {w}: connectivity {:?}", rm.connectivity(w));
    }
}
