//! `pickcell evaluate-vision`: perception scored against the simulated light table's ground
//! truth over many seeded images (the requirements and the paper's Table IV rows).
//! Images are rendered and perceived on `--threads` threads; each image depends only on
//! (seed, index), so the result does not depend on the thread count.

use std::path::Path;
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Instant;

use anyhow::Context;
use pickcell::cell::Cell;
use pickcell::pictures::perception::perception_picture;
use pickcell::precompute::CellBundle;
use pickcell::sim::light_table::{LightTableSim, SimParams};
use pickcell::sim::vision_score::{ImageScore, ScoreParams, VisionScore, score_image};
use pickcell::vision::perceive::{PerceptionModel, PerceptionParams, perceive};
use pickcell::vision::segment::Mono8Image;

/// What to evaluate.
pub struct EvalArgs<'a> {
    pub images: usize,
    pub seed: u64,
    pub parts: usize,
    pub threads: usize,
    pub json: Option<&'a Path>,
    /// An SVG of the outcomes and error histograms.
    pub plot: Option<&'a Path>,
    /// Debug pictures of the first `debug_count` images go here.
    pub debug_dir: Option<&'a Path>,
    pub debug_count: usize,
}

pub fn run(cell: &Cell, bundle_path: &Path, args: &EvalArgs) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    let bundle = CellBundle::read(bundle_path, &cell.digest).with_context(|| {
        format!(
            "the cell bundle {} (make it with `pickcell precompute`)",
            bundle_path.display()
        )
    })?;
    let sim = LightTableSim::new(
        cell,
        SimParams {
            parts: args.parts,
            ..Default::default()
        },
    )
    .context("the light-table simulation")?;
    let params = PerceptionParams::default();
    let model = PerceptionModel::new(cell, &bundle.content.reference, &params);
    if let Some(d) = args.debug_dir {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    println!(
        "seed {}, {} images of {} parts",
        args.seed, args.images, args.parts
    );
    let bar = super::progress::bar("evaluate-vision", args.images);
    let results: Mutex<Vec<(ImageScore, f64)>> = Mutex::new(Vec::with_capacity(args.images));
    let failures: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let threads = args.threads.clamp(1, 64);
    std::thread::scope(|s| {
        for t in 0..threads {
            let (sim, model, bar, results, failures) = (&sim, &model, &bar, &results, &failures);
            s.spawn(move || {
                for index in (t..args.images).step_by(threads) {
                    let (image, labels) = sim.image_with_labels(args.seed, index as u64);
                    let img = match Mono8Image::new(image.width_px, image.height_px, image.pixels) {
                        Ok(i) => i,
                        Err(e) => {
                            failures
                                .lock()
                                .unwrap_or_else(|p| p.into_inner())
                                .push(format!("image {index}: {e}"));
                            continue;
                        }
                    };
                    let t0 = Instant::now();
                    let scene = match perceive(&img, model) {
                        Ok(s) => s,
                        Err(e) => {
                            failures
                                .lock()
                                .unwrap_or_else(|p| p.into_inner())
                                .push(format!("image {index}: {e}"));
                            continue;
                        }
                    };
                    let took = t0.elapsed().as_secs_f64();
                    let score = score_image(&scene, &image.truth, &labels, &ScoreParams::default());
                    if let Some(d) = args.debug_dir
                        && (index < args.debug_count || score.false_identifications > 0)
                    {
                        let pic = perception_picture(&img, &scene, model);
                        let _ = pic.save(d.join(format!("debug_{index:04}.png")));
                    }
                    results
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .push((score, took));
                    bar.inc(1);
                }
            });
        }
    });
    bar.finish();
    let mut results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    results.sort_by_key(|(s, _)| s.index);
    let mut total = VisionScore::default();
    let mut times: Vec<f64> = Vec::with_capacity(results.len());
    for (s, t) in &results {
        total.add(s);
        times.push(*t);
        if s.false_identifications > 0 {
            println!(
                "image {}: {} false identification(s)",
                s.index, s.false_identifications
            );
        }
    }
    total.finish();
    times.sort_by(f64::total_cmp);
    print!("{}", total.table());
    if let Some(m) = times.get(times.len() / 2) {
        println!(
            "perceive wall time per image (with {threads} threads sharing the machine): median {:.1} ms",
            m * 1e3
        );
    }
    for f in failures.into_inner().unwrap_or_else(|p| p.into_inner()) {
        println!("failed: {f}");
    }
    println!("evaluated in {:.1} s", started.elapsed().as_secs_f64());
    if let Some(path) = args.plot {
        std::fs::write(
            path,
            pickcell::pictures::vision_score_svg::vision_score_svg(&total),
        )
        .with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = args.json {
        let report = serde_json::json!({ "seed": args.seed, "parts_per_image": args.parts, "summary": &total, "images": results.iter().map(|(s, _)| s).collect::<Vec<_>>() });
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(ExitCode::SUCCESS)
}
