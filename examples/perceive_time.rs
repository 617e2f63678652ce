//! Times `perceive` on simulated images (development aid; the benchmark is benches/vision.rs).
use pickcell::cell::Cell;
use pickcell::precompute::CellBundle;
use pickcell::sim::light_table::{LightTableSim, SimParams};
use pickcell::vision::PinholeCamera;
use pickcell::vision::perceive::{PerceptionModel, PerceptionParams, perceive};
use pickcell::vision::render::Renderer;
use pickcell::vision::segment::Mono8Image;

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let cell = Cell::default_cell().unwrap();
    let bundle =
        CellBundle::read(std::path::Path::new("default_cell.bundle"), &cell.digest).unwrap();
    let renderer = Renderer::new(&PinholeCamera::from_spec(&cell.file.camera));
    let params = PerceptionParams::default();
    let model = PerceptionModel::new(&cell, &bundle.content.reference, &renderer, &params);
    let imgs: Vec<Mono8Image> = if let Ok(dir) = std::env::var("PC_IMAGES") {
        (0..n)
            .map(|i| {
                Mono8Image::decode(&std::fs::read(format!("{dir}/sim_{i:04}.png")).unwrap())
                    .unwrap()
            })
            .collect()
    } else {
        let sim = LightTableSim::new(&cell, SimParams::default()).unwrap();
        (0..n)
            .map(|i| {
                let s = sim.image(9, i);
                Mono8Image::new(s.width_px, s.height_px, s.pixels).unwrap()
            })
            .collect()
    };
    let mut t = Vec::new();
    for _ in 0..3 {
        for img in &imgs {
            let t0 = std::time::Instant::now();
            let s = perceive(img, &model).unwrap();
            std::hint::black_box(s);
            t.push(t0.elapsed().as_secs_f64() * 1e3);
        }
    }
    let mut seg_t = Vec::new();
    for img in &imgs {
        let t0 = std::time::Instant::now();
        let seg = pickcell::vision::segment::segment(img).unwrap();
        let fit =
            pickcell::vision::markers::find_markers(img, &seg, &model.markers, &model.nominal);
        std::hint::black_box((seg, fit.is_ok()));
        seg_t.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    seg_t.sort_by(f64::total_cmp);
    println!("segment + markers ms: p50 {:.1}", seg_t[seg_t.len() / 2]);
    t.sort_by(f64::total_cmp);
    println!(
        "perceive ms: p50 {:.1} min {:.1} max {:.1}",
        t[t.len() / 2],
        t[0],
        t[t.len() - 1]
    );
}
