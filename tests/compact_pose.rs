//! Compact stable poses (whose silhouette's principal axis does not fix the yaw, like the
//! ring terminal standing on its barrel, pose #6) are localised from the grey levels: the
//! identified ones are in their true place with the yaw within 0.5 deg, and no object is
//! identified wrongly. Simulated images of seed 1 that hold such parts, with a coarse
//! database (as `tests/perceive.rs`: the fit starts from the binary estimate, however far).

use std::sync::OnceLock;

use pickcell::cell::Cell;
use pickcell::config::schema::ReferenceDbSpec;
use pickcell::sim::light_table::{LightTableSim, PartState, SimParams};
use pickcell::sim::vision_score::{ScoreParams, score_image};
use pickcell::vision::PinholeCamera;
use pickcell::vision::perceive::{PerceptionModel, PerceptionParams, perceive};
use pickcell::vision::reference::{ReferenceDb, cell_inputs, cell_stable_poses};
use pickcell::vision::render::Renderer;
use pickcell::vision::segment::Mono8Image;

/// The compact pose of the default cell's part and images of seed 1 that show it settled.
const COMPACT_POSE: usize = 6;
const SEED: u64 = 1;
const IMAGES: [u64; 5] = [1, 32, 33, 47, 50];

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
fn compact_poses_are_identified_with_their_true_yaw() {
    let cell = cell();
    let params = PerceptionParams::default();
    let model = PerceptionModel::new(cell, db(), &params);
    let sim = LightTableSim::new(cell, SimParams::default()).expect("simulator");
    let (mut settled, mut identified) = (0, 0);
    for index in IMAGES {
        let (image, labels) = sim.image_with_labels(SEED, index);
        let img = Mono8Image::new(image.width_px, image.height_px, image.pixels).unwrap();
        let scene = perceive(&img, &model).expect("a frame with backlight");
        let score = score_image(&scene, &image.truth, &labels, &ScoreParams::default());
        assert_eq!(
            score.false_identifications, 0,
            "image {index}: identified objects not in their true pose and place: {:?}",
            score.false_poses
        );
        for p in &score.parts {
            if p.stable_pose != Some(COMPACT_POSE) || p.state != PartState::Settled {
                continue;
            }
            settled += 1;
            if let Some(yaw) = p.yaw_error_rad {
                identified += 1;
                assert!(
                    yaw.abs().to_degrees() <= 0.5,
                    "image {index}: a pose #{COMPACT_POSE} part's yaw is {:.3} deg off",
                    yaw.to_degrees()
                );
            }
        }
    }
    assert!(
        settled >= 3,
        "the images hold {settled} settled compact parts"
    );
    // with the coarse database fewer start close enough to pass the binary checks
    assert!(
        identified >= 1,
        "{identified} of {settled} settled compact parts identified"
    );
}
