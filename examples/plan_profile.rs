//! Runs the planning queries of `benches/planning.rs` on the roadmap of a saved bundle, for
//! profiling: `cargo run --release --example plan_profile -- BUNDLE [PARTS]`. With `eager` or
//! `lazy` instead of a bundle it builds the plain 2000-node roadmap (no precomputed paths)
//! with every edge checked offline, or with none, to measure what eager checking buys.

use std::time::Instant;

use pickcell::cell::Cell;
use pickcell::grasp::{Analyser, GraspPlan};
use pickcell::motion::queries::cycle_queries;
use pickcell::motion::{PlanBudget, SimplifyParams, plan_motion};
use pickcell::precompute::CellBundle;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cell = Cell::default_cell().expect("default cell");
    let plans = GraspPlan::all(&cell);
    let t = Instant::now();
    let worlds = pickcell::motion::cell_roadmap::roadmap_worlds(&cell, &plans).expect("worlds");
    let roadmap = match args[1].as_str() {
        "eager" => pickcell::motion::cell_roadmap::build_roadmap(
            &cell,
            &plans,
            &worlds,
            &Default::default(),
            &mut |_, _, _| {},
        ),
        "lazy" => {
            let space = pickcell::motion::JointSpace::new(&cell.robot.limits);
            let si = pickcell::motion::SpaceInformation::of_world(&space, &worlds[0]);
            let mut rm = pickcell::motion::Roadmap::new(
                Default::default(),
                &cell.robot.limits,
                worlds.len(),
            );
            let seeds = pickcell::motion::cell_roadmap::key_configurations(&cell, &plans, &worlds);
            rm.sample(&si, &seeds, &mut |_, _| {});
            rm
        }
        path => {
            CellBundle::read(std::path::Path::new(path), &cell.digest)
                .expect("bundle")
                .content
                .roadmap
        }
    };
    println!(
        "roadmap ready in {:.2} s: {} nodes, {} edges",
        t.elapsed().as_secs_f64(),
        roadmap.nodes.len(),
        roadmap.edges.len()
    );
    let n: usize = args.get(2).and_then(|v| v.parse().ok()).unwrap_or(100);
    let analyser = Analyser::new(&cell, &plans).expect("analyser");
    let queries = cycle_queries(&cell, &analyser, n, 20261215);
    let mut times = [Vec::new(), Vec::new(), Vec::new()];
    let mut stages = [0.0f64; 3];
    let mut checks = [(0u64, 0u64, 0.0f64, 0.0f64); 3];
    for q in &queries {
        let world = q.world(&cell, &worlds);
        let problem = q.problem();
        let t = Instant::now();
        let plan = plan_motion(
            &roadmap,
            &world,
            &problem,
            &PlanBudget::default(),
            &SimplifyParams::default(),
        );
        let k = pickcell::motion::queries::QueryKind::ALL
            .iter()
            .position(|x| *x == q.kind)
            .unwrap();
        times[k].push(t.elapsed().as_secs_f64());
        checks[k].0 += plan.query_checks.0 + 1000 * plan.query_checks.1;
        checks[k].1 += plan.smoothing_checks.0 + 1000 * plan.smoothing_checks.1;
        checks[k].2 += plan.query_s;
        checks[k].3 += plan.smoothing_s;
        stages[0] += plan.query_s;
        stages[1] += plan.smoothing_s;
        stages[2] += plan.gate_s;
    }
    for (k, t) in times.iter_mut().enumerate() {
        t.sort_by(f64::total_cmp);
        println!(
            "{:?}: median {:.2} ms (all stages)",
            pickcell::motion::queries::QueryKind::ALL[k],
            1e3 * t[t.len() / 2]
        );
    }
    println!(
        "per kind (query checks free + 1000 x blocked, smoothing checks the same, query s, smoothing s): {checks:?}"
    );
    println!(
        "totals: query {:.2} s, smoothing {:.2} s, blend check + gate {:.2} s",
        stages[0], stages[1], stages[2]
    );
}
