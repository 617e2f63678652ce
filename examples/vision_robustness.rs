//! Perception under imaging other than the simulator's default: finer anti-aliasing, a wider
//! or a narrower lens blur, more noise. Prints, per setting, the false identifications and the
//! recall over settled parts, so that a limit tuned on the default images can be seen to
//! hold (or to cost recall) elsewhere.
//!
//! `cargo run --release --example vision_robustness -- [IMAGES] [SEED]` (default 60, seed 5;
//! needs `default_cell.bundle`).
use pickcell::cell::Cell;
use pickcell::precompute::CellBundle;
use pickcell::sim::light_table::{LightTableSim, SimParams};
use pickcell::sim::vision_score::{ScoreParams, VisionScore, score_image};
use pickcell::vision::perceive::{PerceptionModel, PerceptionParams, perceive};
use pickcell::vision::segment::Mono8Image;

fn main() {
    let mut args = std::env::args().skip(1);
    let images: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(60);
    let seed: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(5);
    let cell = Cell::default_cell().expect("default cell");
    let bundle = CellBundle::read(std::path::Path::new("default_cell.bundle"), &cell.digest)
        .expect("default_cell.bundle (make it with `pickcell precompute`)");
    let params = PerceptionParams::default();
    let unchecked = PerceptionParams {
        max_grey_residual: f64::INFINITY,
        ..PerceptionParams::default()
    };
    let default = SimParams::default();
    let wide_blur = SimParams {
        blur_sigma_px: [0.9, 1.3],
        ..default.clone()
    };
    let settings: [(&str, SimParams, &PerceptionParams); 8] = [
        ("default", default.clone(), &params),
        (
            "4x anti-aliasing",
            SimParams {
                supersample: 4,
                ..default.clone()
            },
            &params,
        ),
        ("blur 0.9-1.3 px", wide_blur.clone(), &params),
        ("the same, no grey check", wide_blur, &unchecked),
        (
            "blur 1.4-1.8 px",
            SimParams {
                blur_sigma_px: [1.4, 1.8],
                ..default.clone()
            },
            &params,
        ),
        (
            "blur 0.3-0.5 px",
            SimParams {
                blur_sigma_px: [0.3, 0.5],
                ..default.clone()
            },
            &params,
        ),
        (
            "the same, 4x anti-alias",
            SimParams {
                blur_sigma_px: [0.3, 0.5],
                supersample: 4,
                ..default.clone()
            },
            &params,
        ),
        (
            "noise 5-7 grey levels",
            SimParams {
                noise_sigma: [5.0, 7.0],
                ..default.clone()
            },
            &params,
        ),
    ];
    for (name, sim_params, params) in settings {
        let model = PerceptionModel::new(&cell, &bundle.content.reference, params);
        let sim = LightTableSim::new(&cell, sim_params).expect("simulator");
        let total = std::sync::Mutex::new(VisionScore::default());
        std::thread::scope(|s| {
            for t in 0..2u64 {
                let (sim, model, total) = (&sim, &model, &total);
                s.spawn(move || {
                    for index in (t..images).step_by(2) {
                        let (image, labels) = sim.image_with_labels(seed, index);
                        let img = Mono8Image::new(image.width_px, image.height_px, image.pixels)
                            .expect("image size");
                        let Ok(scene) = perceive(&img, model) else {
                            continue;
                        };
                        let score =
                            score_image(&scene, &image.truth, &labels, &ScoreParams::default());
                        total.lock().unwrap().add(&score);
                    }
                });
            }
        });
        let mut total = total.into_inner().unwrap();
        total.finish();
        println!(
            "{name:24} images {} false {} recall {}/{} = {:.2} % yaw p99 {:.3} deg",
            total.images,
            total.false_identifications,
            total.settled_identified,
            total.settled,
            100.0 * total.settled_identified as f64 / total.settled.max(1) as f64,
            total.yaw_deg.p99,
        );
        println!("    outcomes: {:?}", total.by_outcome);
    }
}
