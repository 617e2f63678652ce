//! `pickcell precompute` and `check-config --bundle`: make a cell bundle, and say whether a
//! bundle is valid and current for a cell.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use indicatif::ProgressBar;
use pickcell::cell::Cell;
use pickcell::config::digest_hex;
use pickcell::precompute::{CellBundle, PrecomputeParams, precompute, read_bundle_header};

/// Where a bundle goes when `--out` is not given: beside the cell file, with its stem, or
/// `default_cell.bundle` in the working directory for the embedded cell.
pub fn default_bundle_path(config: Option<&Path>) -> PathBuf {
    match config {
        Some(c) => c.with_extension("bundle"),
        None => PathBuf::from("default_cell.bundle"),
    }
}

/// Runs every offline stage and writes the bundle.
pub fn run(cell: &Cell, params: &PrecomputeParams, out: &Path) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    let mut bar: Option<(String, ProgressBar)> = None;
    let bundle = precompute(cell, params, &mut |stage, done, total| {
        if bar.as_ref().is_none_or(|(s, _)| s != stage) {
            if let Some((_, b)) = bar.take() {
                b.finish();
            }
            bar = Some((stage.to_string(), super::progress::bar(stage, total)));
        }
        if let Some((_, b)) = &bar {
            b.set_position(done as u64);
        }
    })
    .context("precompute")?;
    if let Some((_, b)) = bar.take() {
        b.finish();
    }
    bundle.write(out)?;
    let size = std::fs::metadata(out).map(|m| m.len()).unwrap_or(0);
    println!(
        "wrote {} ({:.1} kB) for cell {} (digest {}) in {:.1} s",
        out.display(),
        size as f64 / 1e3,
        cell.source,
        digest_hex(&cell.digest),
        started.elapsed().as_secs_f64()
    );
    print_content(&bundle);
    Ok(ExitCode::SUCCESS)
}

/// Checks that the bundle at `path` is valid and current for `cell`; prints what it holds.
pub fn check(cell: &Cell, path: &Path) -> anyhow::Result<bool> {
    let started = Instant::now();
    match CellBundle::read(path, &cell.digest) {
        Ok(bundle) => {
            println!(
                "bundle {}: valid and current for this cell (format {}, {}, loaded in {:.1} ms)",
                path.display(),
                pickcell::precompute::BUNDLE_FORMAT_VERSION,
                bundle.content.made_by,
                started.elapsed().as_secs_f64() * 1e3
            );
            print_content(&bundle);
            Ok(true)
        }
        Err(e) => {
            // say what the file is, when its header can be read, before why it is refused
            if let Ok(h) = read_bundle_header(path) {
                println!(
                    "bundle {}: format {}, made for cell digest {}",
                    path.display(),
                    h.format_version,
                    digest_hex(&h.cell_digest)
                );
            }
            println!("bundle refused: {e}");
            Ok(false)
        }
    }
}

fn print_content(bundle: &CellBundle) {
    let c = &bundle.content;
    println!("  stable poses: {}", c.stable_poses.len());
    for (plan, check) in c.grasp_plans.iter().zip(&c.grasp_checks) {
        println!(
            "  grasp '{}' for pose #{}: {}",
            plan.name,
            plan.stable_pose,
            if check.valid { "valid" } else { "INVALID" }
        );
        for p in &check.problems {
            println!("    problem: {p}");
        }
    }
    let s = &c.pick_statistics;
    println!(
        "  pickability: {} of {} dropped parts pickable ({:.1} %), {:.1} % of the graspable",
        s.pickable,
        s.total,
        100.0 * s.pickable_fraction(),
        100.0 * s.pickable_of_graspable()
    );
    let rm = &c.roadmap;
    let (joined, components) = rm.connectivity(0);
    println!(
        "  roadmap: {} nodes ({} sampled, k = {}), {} edges; {} nodes joined empty-handed in {} components",
        rm.nodes.len(),
        rm.params.nodes,
        rm.params.neighbours,
        rm.edges.len(),
        joined,
        components
    );
    let p = &c.precomputed;
    println!(
        "  precomputed: {} of {} grid cases pickable, {} paths added to the roadmap ({} failed), {} fixed paths stored",
        p.pickable_cases,
        p.cases,
        p.paths_added,
        p.paths_failed,
        p.stored.len()
    );
    println!(
        "  reference database: {} silhouettes, {:.1} MB",
        c.reference.entries.len(),
        c.reference.heap_bytes() as f64 / 1e6
    );
    for (stage, secs) in &c.times.stages {
        println!("  {stage}: {secs:.2} s");
    }
}
