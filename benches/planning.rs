//! Motion planning on the default cell: `cargo bench --bench planning`.
//!
//! Builds the roadmap (2000 nodes, 5 neighbours, edges checked for the empty-handed and the
//! carrying world), then runs seeded query sets of the cycle's three kinds (ICP -> GP*,
//! GP* -> PP*, PP* -> GP* for pickable parts at random places on the table, the target part
//! an obstacle on the table), each planned end to end: roadmap query with fallback,
//! smoothing, trajectory, safety gate. It prints, per kind, the success rate, the median and
//! p99 of query + smoothing time, and the trajectory durations against their lower bound
//! (per joint: its travel along the path at full speed plus the acceleration time, the
//! largest over joints); a query that fails is given to RRT-Connect for 10 s to tell whether
//! it was feasible. Criterion then times a cycling subset. PICKCELL_QUERIES sets how many
//! parts (3 queries each; default 500, or 20 when run as a test by `cargo test --all-targets`,
//! which does not pass `--bench`).

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use pickcell::cell::Cell;
use pickcell::grasp::{Analyser, GraspPlan};
use pickcell::kinematics::JointVector;
use pickcell::motion::cell_roadmap::build_roadmap;
use pickcell::motion::queries::{CycleQuery, QueryKind, cycle_queries};
use pickcell::motion::{
    JointSpace, PlanBudget, Planner, PlannerStatus, PrmParams, ProblemDefinition, Roadmap,
    RrtConnect, RrtConnectParams, SimplifyParams, SpaceInformation, Termination, WorldValidity,
    joint_time_s, plan_motion,
};

const SEED: u64 = 20261215;

fn lower_bound_s(path: &[JointVector], cell: &Cell) -> f64 {
    (0..6)
        .map(|j| {
            let travel: f64 = path.windows(2).map(|w| (w[1][j] - w[0][j]).abs()).sum();
            let l = &cell.robot.limits[j];
            joint_time_s(travel, l.vmax_rad_s, l.amax_rad_s2)
        })
        .fold(0.0, f64::max)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

struct Setup {
    cell: Cell,
    plans: Vec<GraspPlan>,
    roadmap: Roadmap,
    queries: Vec<(CycleQuery, WorldValidity)>,
}

fn setup() -> Setup {
    let cell = Cell::default_cell().expect("default cell");
    let plans = GraspPlan::all(&cell);
    let t = Instant::now();
    let worlds = pickcell::motion::cell_roadmap::roadmap_worlds(&cell, &plans).expect("worlds");
    let mut roadmap = build_roadmap(
        &cell,
        &plans,
        &worlds,
        &PrmParams::default(),
        &mut |_, _, _| {},
    );
    let build_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let analyser = Analyser::new(&cell, &plans).expect("analyser");
    let extension = pickcell::motion::precomputed::extend_roadmap(
        &cell,
        &analyser,
        &worlds,
        &mut roadmap,
        &Default::default(),
        &mut |_, _, _| {},
    );
    println!(
        "roadmap: 2000 nodes, k = 5, built in {build_s:.2} s; with {} precomputed paths ({} of {} cases pickable): {} nodes, {} edges, {:.2} s more (seed {SEED})",
        extension.paths_added,
        extension.pickable_cases,
        extension.cases,
        roadmap.nodes.len(),
        roadmap.edges.len(),
        t.elapsed().as_secs_f64()
    );
    let n: usize = std::env::var("PICKCELL_QUERIES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(if std::env::args().any(|a| a == "--bench") {
            500
        } else {
            20
        });
    let queries = cycle_queries(&cell, &analyser, n, SEED)
        .into_iter()
        .map(|q| {
            let w = q.world(&cell, &worlds);
            (q, w)
        })
        .collect();
    Setup {
        cell,
        plans,
        roadmap,
        queries,
    }
}

fn report(s: &Setup) {
    let space = JointSpace::new(&s.cell.robot.limits);
    for kind in QueryKind::ALL {
        let mut times = Vec::new();
        let mut ratios = Vec::new();
        let mut stop_ratios = Vec::new();
        let mut blended = 0;
        let (mut solved, mut total, mut infeasible, mut missed, mut refused) = (0, 0, 0, 0, 0);
        let mut by: std::collections::BTreeMap<&str, usize> = Default::default();
        for (q, world) in s.queries.iter().filter(|(q, _)| q.kind == kind) {
            total += 1;
            let problem = q.problem();
            let plan = plan_motion(
                &s.roadmap,
                world,
                &problem,
                &PlanBudget::default(),
                &SimplifyParams::default(),
            );
            times.push(plan.query_s + plan.smoothing_s);
            if let PlannerStatus::Solved { planner, .. } = &plan.status {
                *by.entry(planner).or_default() += 1;
            }
            match (plan.approved(), &plan.path) {
                (Some(traj), Some(path)) => {
                    solved += 1;
                    let lb = lower_bound_s(path, &s.cell).max(1e-9);
                    ratios.push(traj.duration_s() / lb);
                    let stop =
                        pickcell::motion::Trajectory::stop_and_go(path, &s.cell.robot.limits);
                    stop_ratios.push(stop.duration_s() / lb);
                    blended += usize::from(plan.blended);
                }
                _ if plan.status.path().is_some() => refused += 1,
                _ => {
                    let si = SpaceInformation::of_world(&space, world);
                    let long = RrtConnect::new(RrtConnectParams {
                        seed: 7,
                        ..Default::default()
                    })
                    .solve(
                        &si,
                        &problem,
                        &Termination::after(Duration::from_secs(10)),
                    );
                    if long.path().is_some() {
                        missed += 1;
                    } else {
                        infeasible += 1;
                    }
                }
            }
        }
        times.sort_by(f64::total_cmp);
        let mean_ratio = ratios.iter().sum::<f64>() / ratios.len().max(1) as f64;
        let mean_stop = stop_ratios.iter().sum::<f64>() / stop_ratios.len().max(1) as f64;
        println!(
            "{:<9} {solved}/{total} solved ({infeasible} infeasible by a 10 s RRT-Connect, {missed} feasible but missed, {refused} refused by the gate), by {by:?}; query+smoothing median {:.2} ms, p99 {:.2} ms; duration / lower bound mean {mean_ratio:.3} ({blended} blended; stopping at every waypoint would give {mean_stop:.3})",
            kind.label(),
            1e3 * percentile(&times, 0.5),
            1e3 * percentile(&times, 0.99),
        );
    }
}

fn bench_planning(c: &mut Criterion) {
    let s = setup();
    report(&s);
    let mut group = c.benchmark_group("planning");
    group.sample_size(20);
    for kind in QueryKind::ALL {
        let set: Vec<_> = s
            .queries
            .iter()
            .filter(|(q, _)| q.kind == kind)
            .take(50)
            .collect();
        let mut i = 0;
        group.bench_function(kind.label(), |b| {
            b.iter(|| {
                i = (i + 1) % set.len();
                let (q, world) = set[i];
                let problem = ProblemDefinition {
                    start: q.start,
                    goals: q.goals.clone(),
                    carrying: q.carrying,
                };
                black_box(plan_motion(
                    &s.roadmap,
                    world,
                    &problem,
                    &PlanBudget::default(),
                    &SimplifyParams::default(),
                ))
            })
        });
    }
    group.finish();
    let _ = &s.plans;
}

criterion_group!(benches, bench_planning);
criterion_main!(benches);
