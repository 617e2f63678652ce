//! The cell bundle: round trips, and refusal of bundles made for another cell or format, or
//! damaged in any way, always with an error and never a panic.

use std::process::Command;

use pickcell::cell::Cell;
use pickcell::config::{DEFAULT_CELL_FILE, EmbeddedResources, default_cell_file};
use pickcell::grasp::DropParams;
use pickcell::precompute::{BundleError, CellBundle, PrecomputeParams, precompute};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The default cell with a small roadmap, two precomputed cases and a coarse reference grid,
/// so that a bundle is made in a second or two.
fn small_file() -> pickcell::config::CellFile {
    let mut file = default_cell_file().unwrap();
    file.planning.roadmap_nodes = 60;
    file.planning.roadmap_neighbours = 4;
    file.planning.precomputed_grid = [1, 1, 2];
    file.reference_db.position_step_mm = 150.0;
    file.reference_db.yaw_step_deg = 45.0;
    file
}

fn small_cell() -> Cell {
    Cell::build(&small_file(), DEFAULT_CELL_FILE, &EmbeddedResources).unwrap()
}

/// The small cell's settings as YAML lines replacing the default file's.
fn small_yaml() -> String {
    pickcell::config::EmbeddedResources::default_cell_text()
        .replace("roadmap_nodes: 2000", "roadmap_nodes: 60")
        .replace("roadmap_neighbours: 5", "roadmap_neighbours: 4")
        .replace("precomputed_grid: [4, 5, 8]", "precomputed_grid: [1, 1, 2]")
        .replace("position_step_mm: 40.0", "position_step_mm: 150.0")
        .replace("yaw_step_deg: 2.0", "yaw_step_deg: 45.0")
        .replace("../data/", concat!(env!("CARGO_MANIFEST_DIR"), "/data/"))
}

fn small_bundle(cell: &Cell) -> CellBundle {
    let params = PrecomputeParams {
        drops: DropParams {
            scenes: 10,
            ..Default::default()
        },
    };
    let mut stages = Vec::new();
    let b = precompute(cell, &params, &mut |stage, done, total| {
        assert!(done <= total);
        if stages.last() != Some(&stage.to_string()) {
            stages.push(stage.to_string());
        }
    })
    .unwrap();
    assert!(stages.len() >= 2, "{stages:?}");
    b
}

#[test]
fn a_bundle_round_trips_through_bytes_and_files() {
    let cell = small_cell();
    let bundle = small_bundle(&cell);
    assert_eq!(bundle.content.roadmap.params.nodes, 60);
    assert!(bundle.content.roadmap.nodes.len() >= 60);
    assert!(!bundle.content.reference.entries.is_empty());
    assert_eq!(bundle.content.stable_poses, cell.part.stable_poses);
    assert_eq!(bundle.content.pick_statistics.total, 100);
    let bytes = bundle.to_bytes().unwrap();
    let back = CellBundle::from_bytes(&bytes, &cell.digest, "mem").unwrap();
    assert_eq!(back, bundle);
    let dir = std::env::temp_dir().join(format!("pickcell-bundle-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cell.bundle");
    bundle.write(&path).unwrap();
    assert!(!dir.join("cell.bundle.partial").exists());
    assert_eq!(CellBundle::read(&path, &cell.digest).unwrap(), bundle);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_digest_follows_the_content_not_the_place_of_the_files() {
    let embedded = Cell::default_cell().unwrap();
    let on_disk = Cell::from_path(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/default_cell.yaml"
    )))
    .unwrap();
    assert_eq!(embedded.digest, on_disk.digest);
    let mut file = default_cell_file().unwrap();
    file.safety_distance_mm = 5.0;
    let changed = Cell::build(&file, DEFAULT_CELL_FILE, &EmbeddedResources).unwrap();
    assert_ne!(changed.digest, embedded.digest);

    // a bundle of one cell is refused for another, naming both digests
    let small = small_cell();
    let bytes = small_bundle(&small).to_bytes().unwrap();
    assert_ne!(small.digest, changed.digest);
    let err = CellBundle::from_bytes(&bytes, &changed.digest, "old.bundle").unwrap_err();
    assert!(matches!(err, BundleError::OtherCell { .. }), "{err}");
    let text = err.to_string();
    assert!(
        text.starts_with("old.bundle: made for another cell configuration"),
        "{text}"
    );
    assert!(text.contains(&pickcell::config::digest_hex(&changed.digest)));
}

#[test]
fn another_format_version_is_refused() {
    let cell = small_cell();
    let mut bytes = small_bundle(&cell).to_bytes().unwrap();
    bytes[16..20].copy_from_slice(&7u32.to_le_bytes());
    let err = CellBundle::from_bytes(&bytes, &cell.digest, "b").unwrap_err();
    assert!(
        matches!(err, BundleError::Version { found: 7, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("pickcell precompute"));
}

#[test]
fn every_truncation_and_every_flipped_byte_is_an_error() {
    let cell = small_cell();
    let bytes = small_bundle(&cell).to_bytes().unwrap();
    // every length through the header and a little beyond, then seeded lengths anywhere
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut lengths: Vec<usize> = (0..200.min(bytes.len())).collect();
    lengths.extend((0..200).map(|_| rng.random_range(0..bytes.len())));
    for len in lengths {
        let err = CellBundle::from_bytes(&bytes[..len], &cell.digest, "b");
        assert!(err.is_err(), "truncated to {len} bytes and accepted");
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(matches!(
        CellBundle::from_bytes(&longer, &cell.digest, "b"),
        Err(BundleError::Corrupt { .. })
    ));
    // every byte of the header and the start of the content, then seeded places anywhere
    let mut places: Vec<usize> = (0..200.min(bytes.len())).collect();
    places.extend((0..300).map(|_| rng.random_range(0..bytes.len())));
    for at in places {
        let mut bad = bytes.clone();
        bad[at] ^= 0x5a;
        assert!(
            CellBundle::from_bytes(&bad, &cell.digest, "b").is_err(),
            "byte {at} flipped and accepted"
        );
    }
    for _ in 0..200 {
        let n = rng.random_range(0..400);
        let junk: Vec<u8> = (0..n).map(|_| rng.random()).collect();
        assert!(CellBundle::from_bytes(&junk, &cell.digest, "junk").is_err());
    }
    let missing = CellBundle::read(std::path::Path::new("/nonexistent/x.bundle"), &cell.digest);
    assert!(matches!(missing, Err(BundleError::Io { .. })));
}

#[test]
fn precompute_then_check_config_accepts_its_bundle_and_refuses_a_stale_one() {
    let dir = std::env::temp_dir().join(format!("pickcell-bundle-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("default.bundle");
    let bin = env!("CARGO_BIN_EXE_pickcell");
    let run = |args: &[&str]| {
        let o = Command::new(bin).args(args).output().unwrap();
        (
            o.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&o.stdout).to_string(),
        )
    };
    let out_s = out.to_str().unwrap();
    let cell_file = dir.join("cell.yaml");
    std::fs::write(&cell_file, small_yaml()).unwrap();
    let cell_s = cell_file.to_str().unwrap();
    let (code, text) = run(&[
        "precompute",
        "--config",
        cell_s,
        "--scenes",
        "5",
        "--out",
        out_s,
    ]);
    assert_eq!(code, 0, "{text}");
    let (code, text) = run(&["check-config", cell_s, "--bundle", out_s]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("valid and current"), "{text}");

    // the same cell with another safety distance: the bundle is stale
    std::fs::write(
        &cell_file,
        small_yaml().replace("safety_distance_mm: 4.0", "safety_distance_mm: 4.5"),
    )
    .unwrap();
    let (code, text) = run(&["check-config", cell_s, "--bundle", out_s]);
    assert_eq!(code, 1, "{text}");
    assert!(
        text.contains("made for another cell configuration"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
