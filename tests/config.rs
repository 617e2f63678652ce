//! The cell configuration: every shipped file loads and passes its self-checks, the default
//! cell is as constrained as the paper's, and every kind of bad input gets an error that names
//! the file, the key and the reason, never a panic.

use std::path::{Path, PathBuf};

use pickcell::cell::selfcheck::check_cell;
use pickcell::cell::{Cell, CellError};
use pickcell::config::{ConfigError, EmbeddedResources, load_cell_file};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn manifest() -> &'static str {
    env!("CARGO_MANIFEST_DIR")
}

/// The default cell's text with its data paths made absolute, so a copy works anywhere.
fn default_text() -> String {
    EmbeddedResources::default_cell_text().replace("../data/", &format!("{}/data/", manifest()))
}

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "pickcell-test-config-{}-{name}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `text` as a cell file and builds it.
fn build_text(name: &str, text: &str) -> (PathBuf, Result<Cell, CellError>) {
    let path = scratch_dir(name).join("cell.yaml");
    std::fs::write(&path, text).unwrap();
    let result = Cell::from_path(&path);
    (path, result)
}

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert!(
        text.contains(from),
        "test fixture: `{from}` not in the default cell"
    );
    text.replacen(from, to, 1)
}

fn err_text(result: Result<Cell, CellError>) -> String {
    match result {
        Ok(_) => panic!("expected an error"),
        Err(e) => {
            let mut s = e.to_string();
            let mut src = std::error::Error::source(&e);
            while let Some(inner) = src {
                s.push_str(" | ");
                s.push_str(&inner.to_string());
                src = inner.source();
            }
            s
        }
    }
}

#[test]
fn every_shipped_config_loads_and_passes_its_self_checks() {
    let mut n = 0;
    for entry in std::fs::read_dir(Path::new(manifest()).join("config")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "yaml" || e == "yml") {
            let cell = Cell::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let report = check_cell(&cell).unwrap();
            assert!(
                report.problems.is_empty(),
                "{}: {:?}",
                path.display(),
                report.problems
            );
            n += 1;
        }
    }
    assert!(n >= 1, "no cell files under config/");
}

#[test]
fn embedded_default_cell_equals_the_shipped_file() {
    let shipped =
        std::fs::read_to_string(Path::new(manifest()).join("config/default_cell.yaml")).unwrap();
    assert_eq!(shipped, EmbeddedResources::default_cell_text());
    Cell::default_cell().unwrap();
}

#[test]
fn default_cell_is_genuinely_constrained() {
    let cell = Cell::default_cell().unwrap();
    let report = check_cell(&cell).unwrap();
    let free = |prefix: &str| {
        let pose = report
            .poses
            .iter()
            .find(|p| p.name.starts_with(prefix))
            .unwrap();
        (pose.free().len(), pose.branches.len())
    };
    // the paper's cell: two ICP configurations, two placing configurations
    let (icp_free, icp_all) = free("ICP");
    assert!(
        icp_free >= 2,
        "ICP has {icp_free} collision-free configurations"
    );
    assert!(
        icp_free < icp_all,
        "every ICP configuration is free: nothing constrains the arm"
    );
    let (pp_free, pp_all) = free("PP ");
    assert!(
        pp_free >= 2,
        "PP has {pp_free} collision-free configurations"
    );
    assert!(pp_free < pp_all);
    // a part right at a wall cannot be gripped, one in the open can
    let near: Vec<_> = report
        .wall_probes
        .iter()
        .filter(|w| w.distance_mm <= 10.0)
        .collect();
    assert!(!near.is_empty() && near.iter().all(|w| w.collision.is_some()));
    assert!(
        report
            .wall_probes
            .iter()
            .any(|w| w.distance_mm >= 60.0 && w.collision.is_none())
    );
    // the wall top lies between the paper's IP1 (130 mm) and IP2 (220 mm) above the table
    let wall = &cell.file.obstacle_wall;
    let top_above_table_mm =
        (wall.pose.xyz_m[2] - cell.t_base_table.translation.z) * 1e3 + wall.size_mm[2] / 2.0;
    assert!(
        (130.0..=220.0).contains(&top_above_table_mm),
        "{top_above_table_mm}"
    );
    // the paper's joint limits
    for l in &cell.robot.limits {
        assert_eq!((l.vmax_rad_s, l.amax_rad_s2), (0.2667, 0.6667));
    }
}

#[test]
fn unknown_key_names_file_key_and_line() {
    let text = replace_once(
        &default_text(),
        "  wall_height_mm: 40.0\n",
        "  wall_height_mm: 40.0\n  wall_colour: grey\n",
    );
    let (path, result) = build_text("unknown-key", &text);
    let msg = err_text(result);
    assert!(msg.contains(&path.display().to_string()), "{msg}");
    assert!(msg.contains("wall_colour"), "{msg}");
    assert!(msg.contains("line"), "{msg}");
}

#[test]
fn metres_in_a_millimetre_key_are_caught() {
    let text = replace_once(
        &default_text(),
        "inner_size_mm: [400.0, 300.0]",
        "inner_size_mm: [0.4, 0.3]",
    );
    let msg = err_text(build_text("metres", &text).1);
    assert!(
        msg.contains("light_table.inner_size_mm") && msg.contains("did you give metres"),
        "{msg}"
    );

    let text = replace_once(
        &default_text(),
        "safety_distance_mm: 4.0",
        "safety_distance_mm: 0.004",
    );
    let msg = err_text(build_text("metres-safety", &text).1);
    assert!(
        msg.contains("safety_distance_mm") && msg.contains("metres"),
        "{msg}"
    );
}

#[test]
fn degrees_in_a_radian_key_are_caught() {
    let text = replace_once(
        &default_text(),
        "  joints: {}",
        "  joints:\n    elbow_joint: { lower_rad: -180.0, upper_rad: 180.0 }",
    );
    let msg = err_text(build_text("degrees", &text).1);
    assert!(
        msg.contains("robot.joints.elbow_joint.lower_rad") && msg.contains("degrees"),
        "{msg}"
    );
    let text = replace_once(&default_text(), "vmax_rad_s: 0.2667", "vmax_rad_s: 15.3");
    let msg = err_text(build_text("degrees-speed", &text).1);
    assert!(
        msg.contains("robot.vmax_rad_s") && msg.contains("degrees/s"),
        "{msg}"
    );
}

#[test]
fn not_a_number_is_caught() {
    let text = replace_once(
        &default_text(),
        "wall_thickness_mm: 10.0",
        "wall_thickness_mm: .nan",
    );
    let msg = err_text(build_text("nan", &text).1);
    assert!(
        msg.contains("light_table.wall_thickness_mm") && msg.contains("finite"),
        "{msg}"
    );
}

#[test]
fn joint_override_for_a_joint_the_urdf_lacks_is_caught() {
    let text = replace_once(
        &default_text(),
        "  joints: {}",
        "  joints:\n    wrist_4_joint: { vmax_rad_s: 0.1 }",
    );
    let msg = err_text(build_text("no-joint", &text).1);
    assert!(
        msg.contains("robot.joints.wrist_4_joint") && msg.contains("no such joint"),
        "{msg}"
    );
}

#[test]
fn mesh_that_does_not_load_names_the_mesh() {
    let dir = scratch_dir("bad-mesh");
    let full =
        std::fs::read(Path::new(manifest()).join("data/parts/ring_terminal_m5_6mm2.stl")).unwrap();
    let truncated = dir.join("truncated.stl");
    std::fs::write(&truncated, &full[..full.len() / 2]).unwrap();
    let text = default_text();
    let from = format!("{}/data/parts/ring_terminal_m5_6mm2.stl", manifest());
    let text = replace_once(&text, &from, "truncated.stl");
    let path = dir.join("cell.yaml");
    std::fs::write(&path, text).unwrap();
    let msg = err_text(Cell::from_path(&path));
    assert!(
        msg.contains("truncated.stl") && msg.contains("part.mesh"),
        "{msg}"
    );

    let text = replace_once(&default_text(), &from, "missing.stl");
    let msg = err_text(build_text("missing-mesh", &text).1);
    assert!(msg.contains("missing.stl"), "{msg}");
}

#[test]
fn part_mesh_in_the_wrong_unit_is_caught() {
    let text = replace_once(
        &default_text(),
        "mesh_scale_to_m: 0.001",
        "mesh_scale_to_m: 1.0",
    );
    let msg = err_text(build_text("mesh-unit", &text).1);
    assert!(
        msg.contains("part.mesh_scale_to_m") && msg.contains("millimetres"),
        "{msg}"
    );
}

#[test]
fn urdf_missing_a_joint_is_caught() {
    let dir = scratch_dir("bad-urdf");
    let urdf =
        std::fs::read_to_string(Path::new(manifest()).join("data/robots/ur10/ur10.urdf")).unwrap();
    let start = urdf.find("<joint name=\"wrist_3_joint\"").unwrap();
    let end = start + urdf[start..].find("</joint>").unwrap() + "</joint>".len();
    let broken = format!("{}{}", &urdf[..start], &urdf[end..]);
    let broken = broken.replace(
        "meshes/",
        &format!("{}/data/robots/ur10/meshes/", manifest()),
    );
    std::fs::write(dir.join("ur10.urdf"), broken).unwrap();
    let from = format!("{}/data/robots/ur10/ur10.urdf", manifest());
    let text = replace_once(&default_text(), &from, "ur10.urdf");
    let path = dir.join("cell.yaml");
    std::fs::write(&path, text).unwrap();
    let msg = err_text(Cell::from_path(&path));
    assert!(
        msg.contains("robot.urdf") && msg.contains("ur10.urdf"),
        "{msg}"
    );
}

#[test]
fn ik_model_that_does_not_match_the_urdf_is_caught() {
    let text = replace_once(&default_text(), "ik_model: ur10", "ik_model: ur5");
    let msg = err_text(build_text("ik-model", &text).1);
    assert!(
        msg.contains("robot.ik_model") && msg.contains("does not match"),
        "{msg}"
    );
    let text = replace_once(&default_text(), "ik_model: ur10", "ik_model: kuka");
    let msg = err_text(build_text("ik-model-unknown", &text).1);
    assert!(
        msg.contains("robot.ik_model") && msg.contains("kuka"),
        "{msg}"
    );
}

#[test]
fn unreachable_image_capture_pose_fails_the_self_check() {
    let text = replace_once(
        &default_text(),
        "image_capture_pose: { xyz_m: [0.615, 0.15, 0.66]",
        "image_capture_pose: { xyz_m: [2.5, 0.15, 0.66]",
    );
    let (_, result) = build_text("unreachable", &text);
    let report = check_cell(&result.unwrap()).unwrap();
    let p = report
        .problems
        .iter()
        .find(|p| p.key == "image_capture_pose")
        .expect("no problem reported");
    assert!(p.reason.contains("cannot reach"), "{p}");
}

#[test]
fn gripper_opening_outside_the_stroke_is_caught() {
    let text = replace_once(
        &default_text(),
        "travel_opening_mm: 40.0",
        "travel_opening_mm: 120.0",
    );
    let msg = err_text(build_text("stroke", &text).1);
    assert!(
        msg.contains("gripper.travel_opening_mm") && msg.contains("stroke"),
        "{msg}"
    );
}

#[test]
fn wrong_format_version_truncated_and_empty_files_are_errors() {
    let text = replace_once(&default_text(), "format_version: 1", "format_version: 7");
    assert!(matches!(
        load_cell_file(&text, "x.yaml"),
        Err(ConfigError::Version { found: 7, .. })
    ));
    let full = default_text();
    // every cut before the last required key leaves a file that must not load
    let last_required = full.find("image_capture_pose:").unwrap();
    for cut in [0, 10, full.len() / 3, full.len() / 2, last_required + 25] {
        let msg = match load_cell_file(&full[..cut], "cut.yaml") {
            Ok(_) => panic!("a truncated file at {cut} loaded"),
            Err(e) => e.to_string(),
        };
        assert!(msg.starts_with("cut.yaml"), "{msg}");
    }
    let (path, result) = build_text("missing-file", "");
    std::fs::remove_file(&path).unwrap();
    let _ = result;
    let msg = err_text(Cell::from_path(&path));
    assert!(msg.contains("cell.yaml"), "{msg}");
}

#[test]
fn random_bytes_and_mutations_never_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let base = default_text();
    for i in 0..300 {
        let text = if i % 2 == 0 {
            let n = rng.random_range(0..400);
            (0..n)
                .map(|_| rng.random_range(0u8..128) as char)
                .collect::<String>()
        } else {
            // flip a few characters of the real file
            let mut bytes = base.clone().into_bytes();
            for _ in 0..rng.random_range(1..6) {
                let at = rng.random_range(0..bytes.len());
                bytes[at] = b" :-[]{}0.9x\n"[rng.random_range(0..12)];
            }
            String::from_utf8_lossy(&bytes).into_owned()
        };
        let _ = load_cell_file(&text, "random.yaml");
    }
}
