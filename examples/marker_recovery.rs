//! Measures markers recovered from their rim ([`pickcell::vision::markers::rim`]) against
//! the simulator's truth: for every image of a seed, each marker's source and the distance
//! of its centre to the true projection; for markers still missing, the rim fits that were
//! refused and how far off they would have been.
//!
//! `cargo run --release --example marker_recovery -- [IMAGES] [SEED] [FIRST] [THREADS]`
//! (defaults `500 1 0 2`). One line per marker that is not a clean blob, then a summary of
//! the errors of clean and recovered markers.

use std::sync::Mutex;

use pickcell::cell::Cell;
use pickcell::sim::light_table::{LightTableSim, SimParams};
use pickcell::vision::TableView;
use pickcell::vision::markers::{
    MarkerLayout, MarkerSource, find_markers, projected_disc_area, rim, search_radius_px,
};
use pickcell::vision::segment::{Mono8Image, segment};

fn stats(name: &str, e: &mut [f64]) {
    e.sort_by(f64::total_cmp);
    if e.is_empty() {
        println!("{name}: none");
        return;
    }
    let mean = e.iter().sum::<f64>() / e.len() as f64;
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    println!(
        "{name}: {} markers, error mean {mean:.4} px, rms {rms:.4} px, p95 {:.4} px, max {:.4} px",
        e.len(),
        e[(e.len() * 95 / 100).min(e.len() - 1)],
        e[e.len() - 1]
    );
}

fn main() {
    let mut args = std::env::args().skip(1);
    let images: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(500);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    let first: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(0);
    let threads: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(2);
    let cell = Cell::default_cell().expect("default cell");
    let sim = LightTableSim::new(&cell, SimParams::default()).expect("simulation");
    let layout = MarkerLayout::of_cell(&cell);
    let nominal = TableView::nominal(&cell);
    let clean = Mutex::new(Vec::new());
    let recovered = Mutex::new(Vec::new());
    let lines = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for t in 0..threads.max(1) {
            let (sim, layout, clean, recovered, lines) =
                (&sim, &layout, &clean, &recovered, &lines);
            s.spawn(move || {
                for index in (first + t..first + images).step_by(threads.max(1) as usize) {
                    let image = sim.image(seed, index);
                    let truth = image.truth.markers_px;
                    let img = Mono8Image::new(image.width_px, image.height_px, image.pixels)
                        .expect("image");
                    let seg = segment(&img).expect("segmentation");
                    let mut out = Vec::new();
                    let mut missing: Vec<usize> = (0..4).collect();
                    match find_markers(&img, &seg, layout, &nominal) {
                        Ok(fit) => {
                            for m in &fit.markers {
                                missing.retain(|&i| i != m.index);
                                let t = truth[m.index];
                                let e = (m.centre_px[0] - t[0]).hypot(m.centre_px[1] - t[1]);
                                if let MarkerSource::Rim {
                                    rim_fraction,
                                    rim_rms_px,
                                    ..
                                } = m.source
                                {
                                    recovered.lock().unwrap().push(e);
                                    out.push(format!(
                                        "image {index} marker {}: recovered, error {e:.4} px, rim {:.0} %, rms {rim_rms_px:.3} px, residual {:.3} px (fit rms {:.3} px, {} markers)",
                                        m.index,
                                        100.0 * rim_fraction,
                                        m.residual_px,
                                        fit.rms_px,
                                        fit.markers.len()
                                    ));
                                } else {
                                    clean.lock().unwrap().push(e);
                                }
                            }
                        }
                        Err(e) => out.push(format!("image {index}: {e}")),
                    }
                    for i in missing {
                        let c = layout.centres_table_m[i];
                        let p = [c[0], c[1], 0.0];
                        let (Some(q), Some(r), Some(a), Some(shape)) = (
                            nominal.table_to_pixel(p),
                            search_radius_px(&nominal, p),
                            projected_disc_area(&nominal, c, layout.radius_m),
                            rim::DiscShape::of(&nominal, c, layout.radius_m),
                        ) else {
                            continue;
                        };
                        let fits = rim::candidates(&img, &seg, q, r, &shape, a).unwrap_or_default();
                        if fits.is_empty() {
                            out.push(format!("image {index} marker {i}: missing, no rim fit"));
                        }
                        for f in fits {
                            let t = truth[i];
                            let e = (f.centre_px[0] - t[0]).hypot(f.centre_px[1] - t[1]);
                            out.push(format!(
                                "image {index} marker {i}: missing, rim fit {} (error {e:.4} px before the perspective correction, rim {:.0} %, rms {:.3} px, scale {:.4})",
                                if f.acceptable() { "acceptable" } else { "refused" },
                                100.0 * f.rim_fraction,
                                f.rms_px,
                                f.scale
                            ));
                        }
                    }
                    lines.lock().unwrap().push((index, out));
                }
            });
        }
    });
    let mut lines = lines.into_inner().unwrap();
    lines.sort_by_key(|l| l.0);
    for (_, l) in lines {
        for s in l {
            println!("{s}");
        }
    }
    stats("clean", &mut clean.into_inner().unwrap());
    stats("recovered", &mut recovered.into_inner().unwrap());
}
