//! Perception (paper 6.1) against the simulated light table's ground truth: what is reported
//! as identified is in its true stable pose and place, most settled parts are identified, and
//! the localisation errors stay within the bounds. The database here is coarser than
//! the default (80 mm, 6 deg instead of 40 mm, 2 deg, so it builds in seconds); the render
//! refinement makes the result nearly independent of it. The 500-image evaluation with the
//! default database is `pickcell evaluate-vision` (README).

use std::sync::OnceLock;

use pickcell::cell::Cell;
use pickcell::config::schema::ReferenceDbSpec;
use pickcell::sim::light_table::{LightTableSim, SimParams};
use pickcell::sim::vision_score::{ScoreParams, VisionScore, score_image};
use pickcell::vision::PinholeCamera;
use pickcell::vision::perceive::{ObjectClass, PerceptionModel, PerceptionParams, perceive};
use pickcell::vision::reference::{ReferenceDb, cell_inputs, cell_stable_poses};
use pickcell::vision::render::Renderer;
use pickcell::vision::segment::Mono8Image;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn cell() -> &'static Cell {
    static CELL: OnceLock<Cell> = OnceLock::new();
    CELL.get_or_init(|| Cell::default_cell().expect("default cell"))
}

fn renderer() -> &'static Renderer {
    static R: OnceLock<Renderer> = OnceLock::new();
    R.get_or_init(|| Renderer::new(&PinholeCamera::from_spec(&cell().file.camera)))
}

fn db() -> &'static ReferenceDb {
    static DB: OnceLock<ReferenceDb> = OnceLock::new();
    DB.get_or_init(|| {
        let cell = cell();
        let spec = ReferenceDbSpec {
            position_step_mm: 80.0,
            yaw_step_deg: 6.0,
            ..cell.file.reference_db.clone()
        };
        let poses = cell_stable_poses(cell).expect("stable poses");
        ReferenceDb::build(&cell_inputs(cell, renderer(), &poses), &spec, |_, _| {})
            .expect("reference database")
    })
}

#[test]
fn identified_parts_are_in_their_true_pose_and_place() {
    let cell = cell();
    let params = PerceptionParams::default();
    let model = PerceptionModel::new(cell, db(), &params);
    let sim = LightTableSim::new(cell, SimParams::default()).expect("simulator");
    let mut total = VisionScore::default();
    for index in 0..16 {
        let (image, labels) = sim.image_with_labels(11, index);
        let img = Mono8Image::new(image.width_px, image.height_px, image.pixels).unwrap();
        let scene = perceive(&img, &model).expect("a frame with backlight");
        let score = score_image(&scene, &image.truth, &labels, &ScoreParams::default());
        assert_eq!(
            score.false_identifications, 0,
            "image {index}: identified objects not in their true pose and place: {:?}",
            score.false_poses
        );
        // every identified part carries a rigid, finite pose on the table
        for o in &scene.objects {
            if let ObjectClass::Identified { t_base_part, .. } = &o.class {
                let z = (cell.t_base_table.inverse() * t_base_part).translation.z;
                assert!(
                    z.is_finite() && z.abs() < 0.03,
                    "object {} at table height {z}",
                    o.id
                );
                assert!(o.reason.is_none());
            } else {
                assert!(o.reason.is_some(), "an obstacle without a reason");
            }
        }
        total.add(&score);
    }
    total.finish();
    println!("{}", total.table());
    // the picture of it: one bar per outcome, two histograms with their three markers
    let svg = pickcell::pictures::vision_score_svg::vision_score_svg(&total);
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("stroke-dasharray").count(), 6);
    assert!(svg.contains(&format!("{} identified", total.identified)));
    // the bounds are for 500 images; 16 images of 10 parts give ~110 settled parts
    assert!(total.settled > 60, "{} settled parts", total.settled);
    assert!(
        total.recall() >= 0.8,
        "recall {:.3} over {} settled parts",
        total.recall(),
        total.settled
    );
    assert!(
        total.position_mm.max <= 0.5,
        "position error {:?} mm",
        total.position_mm
    );
    assert!(
        total.yaw_deg.max <= 0.5,
        "yaw error {:?} deg",
        total.yaw_deg
    );
}

/// A lens blur well above the simulator's default range: the markers measure it (against
/// the simulator's own sigma), and the outline checks, which compare each blob with the blob
/// its pose leaves in the image so blurred, still identify most settled parts and never one
/// wrongly.
#[test]
fn a_wider_lens_blur_is_measured_on_the_markers_and_modelled_in_the_checks() {
    let cell = cell();
    let params = PerceptionParams::default();
    let model = PerceptionModel::new(cell, db(), &params);
    let wide = SimParams {
        blur_sigma_px: [1.2, 1.6],
        ..SimParams::default()
    };
    let sim = LightTableSim::new(cell, wide).expect("simulator");
    let mut total = VisionScore::default();
    for index in 0..14 {
        let (image, labels) = sim.image_with_labels(13, index);
        let true_blur = image.truth.blur_sigma_px;
        let img = Mono8Image::new(image.width_px, image.height_px, image.pixels).unwrap();
        let scene = perceive(&img, &model).expect("a frame with backlight");
        let measured = scene
            .markers
            .as_ref()
            .and_then(|m| m.lens_blur_px)
            .expect("markers and their blur");
        assert!(
            (measured - true_blur).abs() < 0.04,
            "image {index}: blur {measured:.3} px measured, {true_blur:.3} px true"
        );
        let score = score_image(&scene, &image.truth, &labels, &ScoreParams::default());
        assert_eq!(
            score.false_identifications, 0,
            "image {index}: {:?}",
            score.false_poses
        );
        total.add(&score);
    }
    total.finish();
    // 91 of 96 here; binary renders cut at pixel centres identify 87 (0.906)
    assert!(total.settled > 80, "{} settled parts", total.settled);
    assert!(
        total.recall() >= 0.93,
        "recall {:.3} over {} settled parts",
        total.recall(),
        total.settled
    );
}

/// The debug picture outlines each identified part where it was found: green pixels hug
/// the blob's box (within a pixel or two of its edges) and none stray far outside it.
#[test]
fn the_debug_picture_outlines_the_identified_parts_on_their_blobs() {
    let cell = cell();
    let params = PerceptionParams::default();
    let model = PerceptionModel::new(cell, db(), &params);
    let sim = LightTableSim::new(cell, SimParams::default()).expect("simulator");
    let image = sim.image(11, 3);
    let img = Mono8Image::new(image.width_px, image.height_px, image.pixels).unwrap();
    let scene = perceive(&img, &model).expect("a frame with backlight");
    let picture = pickcell::pictures::perception::perception_picture(&img, &scene, &model);
    let green = |u: i64, v: i64| {
        u >= 0
            && v >= 0
            && picture
                .get_pixel_checked(u as u32, v as u32)
                .is_some_and(|p| p.0 == [40, 220, 60])
    };
    let mut outlined = 0;
    for o in scene.identified() {
        let [u0, v0, u1, v1] = o.bbox_px.map(i64::from);
        // each side of the blob's box has outline pixels within 2 px of it
        let near_side = |side: &dyn Fn(i64) -> (i64, i64), len: i64| {
            (0..len).any(|t| {
                let (u, v) = side(t);
                (-2..=2).any(|d| green(u + d, v) || green(u, v + d))
            })
        };
        assert!(
            near_side(&|t| (u0 + t, v0), u1 - u0),
            "object {}: top",
            o.id
        );
        assert!(
            near_side(&|t| (u0 + t, v1), u1 - u0),
            "object {}: bottom",
            o.id
        );
        assert!(
            near_side(&|t| (u0, v0 + t), v1 - v0),
            "object {}: left",
            o.id
        );
        assert!(
            near_side(&|t| (u1, v0 + t), v1 - v0),
            "object {}: right",
            o.id
        );
        outlined += 1;
    }
    assert!(outlined >= 3, "{outlined} identified parts");
}

/// The one-sided silhouette renderer sees what the full renderer sees (a closed mesh: every
/// ray that meets it crosses a face turned towards the camera).
#[test]
fn one_sided_silhouettes_equal_full_renders() {
    let cell = cell();
    let r = renderer();
    let t_camera_table =
        (cell.t_base_tool0_icp * cell.t_tool0_camera).inverse() * cell.t_base_table;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..60 {
        let pose = rng.random_range(0..cell.part.stable_poses.len());
        let t = cell.part_at(
            rng.random_range(-0.17..0.17),
            rng.random_range(-0.12..0.12),
            rng.random_range(0.0..std::f64::consts::TAU),
            pose,
        );
        let t_camera_part = t_camera_table * cell.t_base_table.inverse() * t;
        let (full, one) = (
            r.render_part(&cell.part.mesh, &t_camera_part).unwrap(),
            r.render_silhouette(&cell.part.mesh, &t_camera_part)
                .unwrap(),
        );
        assert_eq!(
            (full.u0, full.v0, full.width, full.height),
            (one.u0, one.v0, one.width, one.height)
        );
        let differ = full
            .hit
            .iter()
            .zip(&one.hit)
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(differ, 0, "pose {pose}: {differ} pixels differ");
    }
}

/// Parts by a wall or touching a marker merge with its dark image; cut apart from it, they
/// are identified on what of them is seen, while parts leaning on a wall (whose visible end
/// can show a flat pose's silhouette) never are. Half the parts lean here.
#[test]
fn parts_by_walls_and_markers_are_identified_and_leaning_ones_never() {
    let cell = cell();
    let params = PerceptionParams::default();
    let model = PerceptionModel::new(cell, db(), &params);
    let sim = LightTableSim::new(
        cell,
        SimParams {
            leaning_fraction: 0.5,
            ..SimParams::default()
        },
    )
    .expect("simulator");
    let (mut leaning, mut partly_hidden) = (0, 0);
    for index in 0..24 {
        let (image, labels) = sim.image_with_labels(21, index);
        let img = Mono8Image::new(image.width_px, image.height_px, image.pixels).unwrap();
        let scene = perceive(&img, &model).expect("a frame with backlight");
        let score = score_image(&scene, &image.truth, &labels, &ScoreParams::default());
        assert_eq!(
            score.false_identifications, 0,
            "image {index}: identified objects not in their true pose and place: {:?}",
            score.false_poses
        );
        leaning += score
            .parts
            .iter()
            .filter(|p| p.state == pickcell::sim::light_table::PartState::Leaning)
            .count();
        partly_hidden += score
            .parts
            .iter()
            .filter(|p| p.outcome == "identified" && p.hidden_fraction.is_some_and(|h| h > 0.0))
            .count();
    }
    assert!(leaning >= 30, "{leaning} leaning parts");
    println!("{leaning} leaning, {partly_hidden} partly hidden identified");
    assert!(
        partly_hidden >= 3,
        "{partly_hidden} partly hidden parts identified"
    );
    println!(
        "{leaning} leaning parts, none identified; {partly_hidden} partly hidden parts identified"
    );
}

/// Four images of seed 1 where a part leaning on a wall shows, where its high end is hidden,
/// the silhouette of a flat stable pose (#0, #1, #7, #4) within the noise; lying flat there,
/// that pose would stand 0.7-2.5 mm inside the wall, so it is refused (with the wall check
/// off, each of the four is identified wrongly).
#[test]
fn a_leaning_part_is_not_taken_for_a_flat_pose_standing_in_the_wall() {
    let cell = cell();
    let params = PerceptionParams::default();
    let model = PerceptionModel::new(cell, db(), &params);
    let sim = LightTableSim::new(cell, SimParams::default()).expect("simulator");
    for index in [244, 282, 386, 484] {
        let (image, labels) = sim.image_with_labels(1, index);
        let img = Mono8Image::new(image.width_px, image.height_px, image.pixels).unwrap();
        let scene = perceive(&img, &model).expect("a frame with backlight");
        let score = score_image(&scene, &image.truth, &labels, &ScoreParams::default());
        assert_eq!(
            score.false_identifications, 0,
            "image {index}: {:?}",
            score.false_poses
        );
    }
}

/// Four unsettled parts (seeds 1-3) rest on a vertex 5-8 mm higher than a stable pose would
/// lie, turned 14-140 degrees from it, yet their outlines match that pose to within a fifth
/// of a pixel. Their grey levels along the outline do not follow the pose's shape, so they
/// are refused; with the grey-level check off, they are identified wrongly.
#[test]
fn an_unsettled_part_showing_a_stable_outline_is_refused() {
    let cell = cell();
    let sim = LightTableSim::new(cell, SimParams::default()).expect("simulator");
    let cases = [(1, 161), (1, 371), (2, 187), (3, 119)];
    let false_ids = |params: &PerceptionParams| -> Vec<usize> {
        let model = PerceptionModel::new(cell, db(), params);
        cases
            .iter()
            .map(|&(seed, index)| {
                let (image, labels) = sim.image_with_labels(seed, index);
                let img = Mono8Image::new(image.width_px, image.height_px, image.pixels).unwrap();
                let scene = perceive(&img, &model).expect("a frame with backlight");
                score_image(&scene, &image.truth, &labels, &ScoreParams::default())
                    .false_identifications
            })
            .collect()
    };
    assert_eq!(
        false_ids(&PerceptionParams::default()),
        vec![0; cases.len()]
    );
    let unchecked = PerceptionParams {
        max_grey_residual: f64::INFINITY,
        ..PerceptionParams::default()
    };
    let wrong = false_ids(&unchecked);
    assert!(
        wrong.iter().filter(|&&n| n > 0).count() >= 3,
        "without the grey-level check: {wrong:?}"
    );
}
