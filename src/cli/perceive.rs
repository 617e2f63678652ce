//! `pickcell perceive IMAGE`: the perception pipeline (paper 6.1) on one PNG or PGM file, with
//! the cell's bundle; a summary, or JSON, and optionally the annotated debug picture.

use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use pickcell::cell::Cell;
use pickcell::pictures::perception::perception_picture;
use pickcell::precompute::CellBundle;
use pickcell::vision::perceive::{
    ObjectClass, PerceptionModel, PerceptionParams, SceneReport, perceive,
};
use pickcell::vision::segment::Mono8Image;

/// Perceives `image` in `cell`, with the bundle at `bundle_path`.
pub fn run(
    cell: &Cell,
    bundle_path: &Path,
    image: &Path,
    json: bool,
    debug: Option<&Path>,
) -> anyhow::Result<ExitCode> {
    let bytes = std::fs::read(image).with_context(|| format!("cannot read {}", image.display()))?;
    let img = Mono8Image::decode(&bytes).with_context(|| format!("{}", image.display()))?;
    let bundle = CellBundle::read(bundle_path, &cell.digest).with_context(|| {
        format!(
            "the cell bundle {} (make it with `pickcell precompute`)",
            bundle_path.display()
        )
    })?;
    let params = PerceptionParams::default();
    let model = PerceptionModel::new(cell, &bundle.content.reference, &params);
    let started = Instant::now();
    let scene = perceive(&img, &model).with_context(|| format!("{}", image.display()))?;
    let took = started.elapsed().as_secs_f64();
    if json {
        let report = SceneReport::new(&scene, &cell.t_base_table);
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_summary(image, &scene, took);
    }
    if let Some(out) = debug {
        perception_picture(&img, &scene, &model)
            .save(out)
            .with_context(|| format!("cannot write {}", out.display()))?;
        if !json {
            println!("wrote {}", out.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn print_summary(image: &Path, scene: &pickcell::vision::perceive::Scene, took_s: f64) {
    println!(
        "{}: {}x{}, backlight {} (threshold {}), perceived in {:.1} ms",
        image.display(),
        scene.width_px,
        scene.height_px,
        scene.threshold.backlight,
        scene.threshold.level,
        took_s * 1e3
    );
    match (&scene.markers, &scene.markers_error) {
        (Some(m), _) => println!(
            "  markers: {} found ({} recovered from their rim), reprojection rms {:.3} px",
            m.centres_px.iter().flatten().count(),
            m.recovered.iter().filter(|r| **r).count(),
            m.rms_px
        ),
        (None, Some(e)) => println!("  {e}"),
        (None, None) => println!("  no markers on image"),
    }
    for o in &scene.objects {
        match &o.class {
            ObjectClass::Identified {
                stable_pose,
                placement,
                deviation,
                ..
            } => println!(
                "  #{:<3} identified: stable pose {stable_pose} at ({:.2}, {:.2}) mm, yaw {:.2} deg (table frame), deviation {:.1} %",
                o.id,
                placement.x_m * 1e3,
                placement.y_m * 1e3,
                placement.yaw_rad.to_degrees(),
                deviation * 100.0
            ),
            ObjectClass::Obstacle { .. } => println!(
                "  #{:<3} obstacle: {} (centre at pixel {:.0}, {:.0})",
                o.id,
                o.reason
                    .map_or_else(|| "unknown".to_string(), |r| r.to_string()),
                o.centroid_px[0],
                o.centroid_px[1]
            ),
        }
    }
}
