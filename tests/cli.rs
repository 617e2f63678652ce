//! The `pickcell` binary as a user runs it: exit codes, what it prints, errors that name the
//! file at fault.

use std::process::Command;

fn pickcell(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_pickcell"))
        .args(args)
        .output()
        .expect("run pickcell");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn check_config_on_the_embedded_cell_passes_and_summarises() {
    let (code, out, err) = pickcell(&["check-config"]);
    assert_eq!(code, 0, "{out}\n{err}");
    for expected in [
        "robot: 6 joints",
        "gripper:",
        "camera: 2448x2048",
        "light table:",
        "press:",
        "ICP",
        "PP (",
        "self-checks: all passed",
    ] {
        assert!(out.contains(expected), "missing `{expected}` in:\n{out}");
    }
}

#[test]
fn check_config_names_the_bad_file_and_fails() {
    let dir = std::env::temp_dir().join(format!("pickcell-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.yaml");
    std::fs::write(
        &bad,
        "format_version: 1\nname: x\nrobot: {urdf: nowhere.urdf, ik_model: ur10, colour: red}\n",
    )
    .unwrap();
    let (code, _, err) = pickcell(&["check-config", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("bad.yaml") && err.contains("colour"), "{err}");
    let (code, _, err) = pickcell(&["check-config", dir.join("missing.yaml").to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("missing.yaml"), "{err}");
}

#[test]
fn default_config_prints_a_file_that_checks() {
    let (code, out, _) = pickcell(&["default-config"]);
    assert_eq!(code, 0);
    assert!(out.starts_with("# The default pickcell cell"));
    pickcell::config::load_cell_file(&out, "printed").unwrap();
}

#[test]
fn stable_poses_json_is_a_set_of_rigid_transforms_with_probabilities() {
    let mesh = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/parts/ring_terminal_m5_6mm2.stl"
    );
    let (code, out, err) = pickcell(&["stable-poses", mesh, "--scale", "0.001", "--json"]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let poses = doc["poses"].as_array().unwrap();
    assert!(!poses.is_empty());
    let total: f64 = poses
        .iter()
        .map(|p| p["probability"].as_f64().unwrap())
        .sum();
    assert!((total - 1.0).abs() < 1e-9, "{total}");
    for p in poses {
        let t = |i: usize, j: usize| p["T_table_part"][i][j].as_f64().unwrap();
        // rotation rows orthonormal, last row [0 0 0 1]
        for i in 0..3 {
            for k in 0..3 {
                let dot: f64 = (0..3).map(|j| t(i, j) * t(k, j)).sum();
                assert!((dot - if i == k { 1.0 } else { 0.0 }).abs() < 1e-9);
            }
        }
        assert_eq!((t(3, 0), t(3, 1), t(3, 2), t(3, 3)), (0.0, 0.0, 0.0, 1.0));
        assert!(p["margin_m"].as_f64().unwrap() > 0.0);
    }
    let (code, _, err) = pickcell(&["stable-poses", "/nonexistent/part.stl"]);
    assert_eq!(code, 1);
    assert!(err.contains("/nonexistent/part.stl"), "{err}");
}

#[test]
fn stable_poses_png_has_one_panel_per_pose_each_showing_the_part() {
    let mesh = concat!(env!("CARGO_MANIFEST_DIR"), "/data/parts/featuretype.STL");
    let out = std::env::temp_dir().join(format!("pickcell-poses-{}.png", std::process::id()));
    let (code, json, err) = pickcell(&[
        "stable-poses",
        mesh,
        "--scale",
        "0.0254",
        "--json",
        "--png",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let n = serde_json::from_str::<serde_json::Value>(&json).unwrap()["poses"]
        .as_array()
        .unwrap()
        .len() as u32;
    let img = image::open(&out).unwrap().to_rgb8();
    let (cols, rows) = (n.min(4), n.div_ceil(4));
    assert_eq!((img.width(), img.height()), (cols * 300, rows * 340));
    // every panel holds copper-coloured part pixels (red well above blue)
    for k in 0..n {
        let (x0, y0) = ((k % 4) * 300, (k / 4) * 340);
        let copper = (y0..y0 + 300)
            .flat_map(|y| (x0..x0 + 300).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let p = img.get_pixel(x, y).0;
                p[0] > 60 && i32::from(p[0]) - i32::from(p[2]) > 40
            });
        assert!(copper.count() > 500, "panel {k} shows no part");
    }
}
