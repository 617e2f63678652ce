//! Perceives one image with the default cell's bundle (`default_cell.bundle` here) and prints
//! how every stable pose scored for every object: the coarse and entry deviations, the
//! rendered deviation and outline offset, the hole mismatch, the refinement's residual and the
//! place. For diagnosing why a part was or was not identified.
//!
//! `cargo run --release --example perceive_scores -- IMAGE.png`
use pickcell::cell::Cell;
use pickcell::precompute::CellBundle;
use pickcell::vision::perceive::{PerceptionModel, PerceptionParams, perceive};
use pickcell::vision::segment::Mono8Image;

fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: perceive_scores IMAGE.png");
        std::process::exit(2);
    };
    let cell = Cell::default_cell().unwrap();
    let bundle =
        CellBundle::read(std::path::Path::new("default_cell.bundle"), &cell.digest).unwrap();
    let params = PerceptionParams::default();
    let model = PerceptionModel::new(&cell, &bundle.content.reference, &params);
    let img = Mono8Image::decode(&std::fs::read(&path).unwrap()).unwrap();
    let scene = perceive(&img, &model).unwrap();
    for o in &scene.objects {
        println!(
            "#{} {:?} c {:.0?} reason {:?}",
            o.id, o.area_px, o.centroid_px, o.reason
        );
        for s in &o.scores {
            println!(
                "    pose {} coarse {:.3} entry {:.3} dev {:.4} edge {:.3} holes {} {:.2} rendered {} acc {} res {:.1e} {:.1e} at ({:.2},{:.2}) mm {:.2} deg",
                s.pose,
                s.coarse_deviation,
                s.entry_deviation,
                s.deviation,
                s.edge_deviation_px,
                s.holes_agree,
                s.hole_mismatch,
                s.rendered,
                s.accepted,
                s.residual.0,
                s.residual.1,
                s.placement.x_m * 1e3,
                s.placement.y_m * 1e3,
                s.placement.yaw_rad.to_degrees()
            );
        }
    }
}
