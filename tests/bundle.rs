//! The cell bundle: round trips, and refusal of bundles made for another cell or format, or
//! damaged in any way, always with an error and never a panic.

use std::process::Command;

use pickcell::cell::Cell;
use pickcell::config::{DEFAULT_CELL_FILE, EmbeddedResources, default_cell_file};
use pickcell::grasp::DropParams;
use pickcell::precompute::{BundleError, CellBundle, PrecomputeParams, precompute};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn small_bundle(cell: &Cell) -> CellBundle {
    let params = PrecomputeParams {
        drops: DropParams {
            scenes: 10,
            ..Default::default()
        },
        ..Default::default()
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
    let cell = Cell::default_cell().unwrap();
    let bundle = small_bundle(&cell);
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

    // a bundle of the default cell is refused for the changed one, naming both digests
    let bytes = small_bundle(&embedded).to_bytes().unwrap();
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
    let cell = Cell::default_cell().unwrap();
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
    let cell = Cell::default_cell().unwrap();
    let bytes = small_bundle(&cell).to_bytes().unwrap();
    for len in 0..bytes.len() {
        let err = CellBundle::from_bytes(&bytes[..len], &cell.digest, "b");
        assert!(err.is_err(), "truncated to {len} bytes and accepted");
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(matches!(
        CellBundle::from_bytes(&longer, &cell.digest, "b"),
        Err(BundleError::Corrupt { .. })
    ));
    for at in 0..bytes.len() {
        let mut bad = bytes.clone();
        bad[at] ^= 0x5a;
        assert!(
            CellBundle::from_bytes(&bad, &cell.digest, "b").is_err(),
            "byte {at} flipped and accepted"
        );
    }
    let mut rng = ChaCha8Rng::seed_from_u64(3);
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
    let (code, text) = run(&["precompute", "--scenes", "5", "--out", out_s]);
    assert_eq!(code, 0, "{text}");
    let (code, text) = run(&["check-config", "--bundle", out_s]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("valid and current"), "{text}");

    // the same cell with another safety distance: the bundle is stale
    let cell_file = dir.join("cell.yaml");
    let yaml = pickcell::config::EmbeddedResources::default_cell_text()
        .replace("safety_distance_mm: 4.0", "safety_distance_mm: 4.5")
        .replace("../data/", concat!(env!("CARGO_MANIFEST_DIR"), "/data/"));
    std::fs::write(&cell_file, yaml).unwrap();
    let (code, text) = run(&[
        "check-config",
        cell_file.to_str().unwrap(),
        "--bundle",
        out_s,
    ]);
    assert_eq!(code, 1, "{text}");
    assert!(
        text.contains("made for another cell configuration"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
