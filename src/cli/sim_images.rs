//! `pickcell sim-images`: simulated light-table images with their ground truth, as
//! `DIR/sim_NNNN.png` (8-bit grey) and `DIR/sim_NNNN.json` (see `sim::light_table::truth`).

use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use pickcell::cell::Cell;
use pickcell::sim::light_table::{LightTableSim, SimParams};

/// Writes images `indices` of `seed` into `out` (created when missing).
pub fn run(
    cell: &Cell,
    params: SimParams,
    indices: std::ops::Range<u64>,
    seed: u64,
    out: &Path,
) -> anyhow::Result<ExitCode> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("{}: cannot create the output directory", out.display()))?;
    let started = Instant::now();
    let sim = LightTableSim::new(cell, params).context("the light-table simulation")?;
    let count = indices.end.saturating_sub(indices.start);
    let bar = super::progress::bar("simulated images", count as usize);
    for (done, index) in indices.enumerate() {
        let img = sim.image(seed, index);
        let name = format!("sim_{index:04}");
        let png = out.join(format!("{name}.png"));
        image::GrayImage::from_raw(img.width_px, img.height_px, img.pixels)
            .context("image buffer of the wrong size")?
            .save(&png)
            .with_context(|| format!("{}: cannot write the image", png.display()))?;
        let json = out.join(format!("{name}.json"));
        let text = serde_json::to_string_pretty(&img.truth)?;
        std::fs::write(&json, text + "\n")
            .with_context(|| format!("{}: cannot write the ground truth", json.display()))?;
        bar.set_position(done as u64 + 1);
    }
    bar.finish_and_clear();
    println!(
        "wrote {count} images with ground truth to {} (seed {seed}) in {:.1} s",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}
