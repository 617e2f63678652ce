//! Development harness (temporary): random separated parts in every stable pose, nominal
//! camera, perceived through the nominal view.
use pickcell::cell::Cell;
use pickcell::precompute::CellBundle;
use pickcell::vision::perceive::{
    ObjectClass, PerceptionModel, PerceptionParams,
};
use pickcell::vision::render::Renderer;
use pickcell::vision::segment::Mono8Image;
use pickcell::vision::{PinholeCamera, TableView};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn main() {
    let frames: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let cell = Cell::default_cell().unwrap();
    let bundle =
        CellBundle::read(std::path::Path::new("default_cell.bundle"), &cell.digest).unwrap();
    let db = &bundle.content.reference;
    let camera = PinholeCamera::from_spec(&cell.file.camera);
    let renderer = Renderer::new(&camera);
    let fine = Renderer::new(&pickcell::sim::frames::supersampled_camera(&cell));
    let view = TableView::nominal(&cell);
    let params = PerceptionParams::default();
    let model = PerceptionModel::new(&cell, db, &renderer, &params);
    for (i, p) in db.poses.iter().enumerate() {
        println!(
            "pose {i} elongation {:.3} area {:.1} mm2 outline h {:.2} mm holes {:?}",
            p.features.axis.elongation,
            p.features.area_m2 * 1e6,
            p.features.outline_height_m * 1e3,
            p.features
                .holes
                .iter()
                .map(|h| (h.radius_m * 1e3, h.roundness))
                .collect::<Vec<_>>()
        );
    }
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let half = cell
        .file
        .light_table
        .inner_size_mm
        .map(|v| v * 0.5e-3 - 0.03);
    let (mut n_true, mut n_id, mut wrong) = (0, 0, 0);
    let mut per_pose = vec![(0usize, 0usize); 9];
    let mut errs: Vec<(f64, f64)> = Vec::new();
    let t0 = std::time::Instant::now();
    let mut t_perceive = 0.0;
    for _ in 0..frames {
        let mut truth: Vec<(usize, f64, f64, f64)> = Vec::new();
        while truth.len() < 10 {
            let (x, y) = (
                rng.random_range(-half[0]..half[0]),
                rng.random_range(-half[1]..half[1]),
            );
            if truth.iter().any(|t| (t.1 - x).hypot(t.2 - y) < 0.045) {
                continue;
            }
            truth.push((
                rng.random_range(0..9),
                x,
                y,
                rng.random_range(0.0..std::f64::consts::TAU),
            ));
        }
        let poses: Vec<_> = truth
            .iter()
            .map(|t| cell.part_at(t.1, t.2, t.3, t.0))
            .collect();
        let err = pickcell::sim::optics::mount_error(
            &mut rng,
            pickcell::sim::frames::MOUNT_ERROR_M,
            pickcell::sim::frames::MOUNT_ERROR_RAD,
        );
        let gain = rng.random_range(pickcell::sim::frames::GAIN_RANGE);
        let (pixels, _true_view) =
            pickcell::sim::frames::render_real(&cell, &fine, &err, &poses, gain, &mut rng);
        let img = Mono8Image::new(camera.width_px, camera.height_px, pixels).unwrap();
        let t1 = std::time::Instant::now();
        let sc = pickcell::vision::perceive::perceive(&img, &model).unwrap();
        t_perceive += t1.elapsed().as_secs_f64();
        if sc.markers.is_none() {
            println!("no markers: {:?}", sc.markers_error);
        }
        let view = sc.markers.as_ref().map(|m| m.view).unwrap_or(view);
        let objs = sc.objects.clone();
        n_true += truth.len();
        for t in &truth {
            per_pose[t.0].0 += 1;
        }
        for o in &objs {
            let near = truth
                .iter()
                .min_by(|a, b| {
                    let c = view.table_to_pixel([a.1, a.2, 0.0]).unwrap();
                    let d = view.table_to_pixel([b.1, b.2, 0.0]).unwrap();
                    (c[0] - o.centroid_px[0])
                        .hypot(c[1] - o.centroid_px[1])
                        .total_cmp(&(d[0] - o.centroid_px[0]).hypot(d[1] - o.centroid_px[1]))
                })
                .unwrap();
            let scores: Vec<String> = o
                .scores
                .iter()
                .map(|s| {
                    format!(
                        "#{} c{:.3} e{:.3} d{:.3} h{} a{}",
                        s.pose,
                        s.coarse_deviation,
                        s.entry_deviation,
                        s.deviation,
                        s.holes_agree as u8,
                        s.accepted as u8
                    )
                })
                .collect();
            match &o.class {
                ObjectClass::Identified {
                    stable_pose,
                    placement,
                    ..
                } => {
                    n_id += 1;
                    let dp = (placement.x_m - near.1).hypot(placement.y_m - near.2) * 1e3;
                    let mut dyaw = (placement.yaw_rad - near.3).rem_euclid(std::f64::consts::TAU);
                    if dyaw > std::f64::consts::PI {
                        dyaw -= std::f64::consts::TAU;
                    }
                    let dyaw = dyaw.to_degrees();
                    if *stable_pose != near.0 || dp > 1.0 || dyaw.abs() > 1.0 {
                        wrong += 1;
                        println!(
                            "WRONG true #{} got #{} dp {dp:.3} mm dyaw {dyaw:.3}  {scores:?}",
                            near.0, stable_pose
                        );
                    } else {
                        per_pose[near.0].1 += 1;
                        errs.push((dp, dyaw.abs()));
                    }
                }
                ObjectClass::Obstacle { .. } if o.scores.is_empty() => {
                    let bw = o.bbox_px[2] - o.bbox_px[0] + 1;
                    let bh = o.bbox_px[3] - o.bbox_px[1] + 1;
                    let best = db
                        .entries
                        .iter()
                        .filter(|e| usize::from(e.pose) == near.0 && e.silhouette.area_px > 0)
                        .min_by(|a, b| {
                            let da = (a.silhouette.centre_px[0] - o.centroid_px[0])
                                .hypot(a.silhouette.centre_px[1] - o.centroid_px[1])
                                + (f64::from(a.silhouette.bbox.width) - f64::from(bw)).abs()
                                + (f64::from(a.silhouette.bbox.height) - f64::from(bh)).abs();
                            let db_ = (b.silhouette.centre_px[0] - o.centroid_px[0])
                                .hypot(b.silhouette.centre_px[1] - o.centroid_px[1])
                                + (f64::from(b.silhouette.bbox.width) - f64::from(bw)).abs()
                                + (f64::from(b.silhouette.bbox.height) - f64::from(bh)).abs();
                            da.total_cmp(&db_)
                        })
                        .unwrap();
                    println!(
                        "NOCAND true #{} blob c {:?} box {bw}x{bh} area {}; best entry c {:?} box {}x{} area {} tol {:?}",
                        near.0,
                        o.centroid_px,
                        o.area_px,
                        best.silhouette.centre_px,
                        best.silhouette.bbox.width,
                        best.silhouette.bbox.height,
                        best.silhouette.area_px,
                        db.tolerance
                    );
                }
                ObjectClass::Obstacle { .. } => {
                    println!("obstacle true #{} reason {:?} {scores:?}", near.0, o.reason);
                }
            }
        }
    }
    let el = t0.elapsed().as_secs_f64();
    errs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let p = |v: &Vec<f64>, q: f64| v[((v.len() as f64 - 1.0) * q).round() as usize];
    let mut dp: Vec<f64> = errs.iter().map(|e| e.0).collect();
    let mut dy: Vec<f64> = errs.iter().map(|e| e.1).collect();
    dp.sort_by(f64::total_cmp);
    dy.sort_by(f64::total_cmp);
    println!("{n_true} parts, {n_id} identified, {wrong} wrong; per pose (true, ok) {per_pose:?}");
    if !dp.is_empty() {
        println!(
            "pos mm p50 {:.3} p99 {:.3} max {:.3}; yaw deg p50 {:.3} p99 {:.3} max {:.3}",
            p(&dp, 0.5),
            p(&dp, 0.99),
            dp[dp.len() - 1],
            p(&dy, 0.5),
            p(&dy, 0.99),
            dy[dy.len() - 1]
        );
    }
    println!(
        "{el:.1} s; perceive {:.1} ms per frame",
        t_perceive * 1e3 / frames as f64
    );
}
