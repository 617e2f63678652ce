//! pickcell's planner against OMPL's on the same queries (`benches/peers/README.md`,
//! "Motion planning: OMPL").
//!
//! - `compare_planning write QUERIES.json N [SEED]`: the cycle queries of N pickable parts at
//!   seeded random places (ICP -> GP*, GP* -> PP*, PP* -> GP*) in the peer's format. The worlds
//!   are the exported scene's (`empty`, `carrying`): the part picked is not added as an
//!   obstacle, so both planners answer exactly the same question.
//! - `compare_planning run BUNDLE QUERIES.json OMPL_RESULTS.json`: plans every query with
//!   pickcell (roadmap from the bundle; query, smoothing, trajectory, gate) and prints, per
//!   kind and OMPL planner, the ratios pickcell / OMPL of the median planning time (query +
//!   smoothing) and of the mean trajectory duration over the queries both solved.

use std::time::Instant;

use pickcell::cell::Cell;
use pickcell::grasp::{Analyser, GraspPlan};
use pickcell::kinematics::JointVector;
use pickcell::motion::cell_roadmap::roadmap_worlds;
use pickcell::motion::queries::cycle_queries;
use pickcell::motion::{PlanBudget, ProblemDefinition, SimplifyParams, plan_motion};
use pickcell::precompute::CellBundle;
use serde_json::{Value, json};

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn joints(v: &Value) -> JointVector {
    std::array::from_fn(|j| v[j].as_f64().unwrap_or(f64::NAN))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cell = Cell::default_cell().expect("default cell");
    let plans = GraspPlan::all(&cell);
    match args.get(1).map(String::as_str) {
        Some("write") => {
            let n: usize = args[3].parse().expect("N");
            let seed: u64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(20261215);
            let analyser = Analyser::new(&cell, &plans).expect("analyser");
            let queries: Vec<Value> = cycle_queries(&cell, &analyser, n, seed)
                .iter()
                .enumerate()
                .map(|(i, q)| {
                    json!({
                        "kind": q.kind.label(),
                        "world": if q.carrying.is_some() { "carrying" } else { "empty" },
                        "name": format!("{} #{}", q.kind.label(), i / 3),
                        "start": q.start,
                        "goals": q.goals,
                    })
                })
                .collect();
            std::fs::write(
                &args[2],
                serde_json::to_string_pretty(&json!({ "queries": queries })).unwrap(),
            )
            .expect("write the queries");
            eprintln!("wrote {} queries to {}", queries.len(), args[2]);
        }
        Some("run") => {
            let bundle =
                CellBundle::read(std::path::Path::new(&args[2]), &cell.digest).expect("bundle");
            let queries: Value =
                serde_json::from_str(&std::fs::read_to_string(&args[3]).expect("queries"))
                    .expect("json");
            let ompl: Value =
                serde_json::from_str(&std::fs::read_to_string(&args[4]).expect("ompl results"))
                    .expect("json");
            let worlds = roadmap_worlds(&cell, &plans).expect("worlds");
            let list = queries["queries"].as_array().expect("queries list");
            // ours, per query index: (solved, planning time, duration)
            let mut ours = Vec::new();
            for q in list {
                let carrying = q["world"] == "carrying";
                let world = &worlds[usize::from(carrying)];
                let problem = ProblemDefinition {
                    start: joints(&q["start"]),
                    goals: q["goals"].as_array().unwrap().iter().map(joints).collect(),
                    carrying: carrying.then_some(0),
                };
                let t = Instant::now();
                let plan = plan_motion(
                    &bundle.content.roadmap,
                    world,
                    &problem,
                    &PlanBudget::default(),
                    &SimplifyParams::default(),
                );
                let _ = t;
                let solved = plan.approved().map(|tr| tr.duration_s());
                ours.push((solved, plan.query_s + plan.smoothing_s));
            }
            let results = ompl["results"].as_array().expect("ompl results");
            let kinds: Vec<String> = {
                let mut k: Vec<String> = list
                    .iter()
                    .map(|q| q["kind"].as_str().unwrap_or("").to_string())
                    .collect();
                k.sort();
                k.dedup();
                k
            };
            println!(
                "{:<10} {:<12} {:>12} {:>14} {:>14} {:>12} {:>12}",
                "kind",
                "OMPL",
                "solved ours",
                "solved OMPL",
                "time ratio",
                "dur ratio",
                "both solved"
            );
            for kind in &kinds {
                for planner in ["PRM", "RRTConnect"] {
                    let rs: Vec<&Value> = results
                        .iter()
                        .filter(|r| {
                            r["planner"]
                                .as_str()
                                .is_some_and(|p| p.eq_ignore_ascii_case(planner))
                                && r["kind"] == kind.as_str()
                        })
                        .collect();
                    if rs.is_empty() {
                        continue;
                    }
                    let idx: Vec<usize> = list
                        .iter()
                        .enumerate()
                        .filter(|(_, q)| q["kind"] == kind.as_str())
                        .map(|(i, _)| i)
                        .collect();
                    let our_solved = idx.iter().filter(|&&i| ours[i].0.is_some()).count();
                    let their_solved = rs.iter().filter(|r| r["solved"] == true).count();
                    let their_t = median(
                        rs.iter()
                            .filter(|r| r["solved"] == true)
                            .map(|r| {
                                r["planning_time_s"].as_f64().unwrap_or(0.0)
                                    + r["simplify_time_s"].as_f64().unwrap_or(0.0)
                            })
                            .collect(),
                    );
                    let our_t = median(
                        idx.iter()
                            .filter(|&&i| ours[i].0.is_some())
                            .map(|&i| ours[i].1)
                            .collect(),
                    );
                    let mut d_ours = 0.0;
                    let mut d_theirs = 0.0;
                    let mut both = 0;
                    for r in rs.iter().filter(|r| r["solved"] == true) {
                        let i = r["query"].as_u64().unwrap_or(0) as usize;
                        if let Some(Some(d)) = ours.get(i).map(|o| o.0) {
                            d_ours += d;
                            d_theirs += r["duration_s"].as_f64().unwrap_or(f64::NAN);
                            both += 1;
                        }
                    }
                    println!(
                        "{kind:<10} {planner:<12} {:>12} {:>14} {:>14.4} {:>12.3} {:>12}",
                        format!("{our_solved}/{}", idx.len()),
                        format!("{their_solved}/{}", rs.len()),
                        our_t / their_t,
                        d_ours / d_theirs,
                        both
                    );
                }
            }
        }
        _ => eprintln!(
            "compare_planning write QUERIES.json N [SEED] | run BUNDLE QUERIES.json OMPL_RESULTS.json"
        ),
    }
}
