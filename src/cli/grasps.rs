//! `pickcell grasps`: the grasp plans of a cell, their validation (paper 5.4) and the
//! pickability statistics over random arrangements (the paper's Table IV).

use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use pickcell::cell::Cell;
use pickcell::grasp::{Analyser, DropParams, GraspPlan, drop_statistics, validate_plan};

/// Runs the subcommand.
pub fn run(cell: &Cell, params: &DropParams, json: bool) -> anyhow::Result<ExitCode> {
    let plans = GraspPlan::all(cell);
    let mut valid = true;
    let mut validations = Vec::new();
    for plan in &plans {
        let v = validate_plan(cell, plan).context("grasp validation")?;
        valid &= v.is_valid();
        validations.push(v);
    }
    let analyser = Analyser::new(cell, &plans).context("grasp analysis")?;
    let bar = super::progress::bar("random arrangements", params.scenes);
    let started = Instant::now();
    let stats = drop_statistics(cell, &analyser, params, &mut |done, _| {
        bar.set_position(done as u64)
    })?;
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    if json {
        let doc = serde_json::json!({
            "plans": plans.iter().zip(&validations).map(|(p, v)| serde_json::json!({
                "name": p.name,
                "stable_pose": p.stable_pose,
                "valid": v.is_valid(),
                "problems": v.problems,
            })).collect::<Vec<_>>(),
            "statistics": stats,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        let poses = &cell.part.stable_poses;
        println!("{} stable poses of {}:", poses.len(), cell.part.name);
        for (i, p) in poses.iter().enumerate() {
            let grasp = plans
                .iter()
                .find(|g| g.stable_pose == i)
                .map_or("-".to_string(), |g| g.name.clone());
            let c = &stats.per_pose[i];
            println!(
                "  #{i}: probability {:.3}, dropped {}, identified {}, pickable {}, grasp: {grasp}",
                p.probability, c.dropped, c.identified, c.pickable
            );
        }
        for v in &validations {
            println!(
                "grasp '{}': {}; lowest gripper point {:.2} mm above the table at GP ({}), \
                 {} configurations at PP with a free line to PP*, {}/{} yaws at the table centre pickable",
                v.name,
                if v.is_valid() { "valid" } else { "INVALID" },
                v.gp_plane_clearance_m.0 * 1e3,
                v.gp_plane_clearance_m.1.as_deref().unwrap_or("-"),
                v.pp_lines_free,
                v.centre_yaws_pickable,
                pickcell::grasp::CENTRE_YAWS
            );
            for p in &v.problems {
                println!("  problem: {p}");
            }
        }
        println!(
            "\n{} arrangements of {} parts (seed {}), analysed in {elapsed:.1} s:",
            params.scenes, params.parts_per_scene, params.seed
        );
        print!("{}", stats.table());
    }
    Ok(if valid && stats.pickable > 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
