//! The simulated light table against independent facts: the stable poses' probabilities,
//! the geometry of `Cell::part_at`, the table view's projection of the markers, the label
//! image the states are read from, and the files the CLI writes.

use std::sync::OnceLock;

use nalgebra::{Isometry3, Matrix4, Point3, Vector3};
use pickcell::cell::Cell;
use pickcell::cell::collision::distance;
use pickcell::cell::shape::pose_from_iso;
use pickcell::sim::light_table::{
    Arranger, GroundTruth, LightTableSim, PartState, Placement, SimParams, iso_from_mat4,
};
use pickcell::vision::{PinholeCamera, TableView};

fn cell() -> &'static Cell {
    static CELL: OnceLock<Cell> = OnceLock::new();
    CELL.get_or_init(|| Cell::default_cell().expect("default cell"))
}

/// One simulator for every rendering test (its supersampled ray LUT takes a while).
fn sim() -> &'static LightTableSim {
    static SIM: OnceLock<LightTableSim> = OnceLock::new();
    SIM.get_or_init(|| LightTableSim::new(cell(), SimParams::default()).expect("simulator"))
}

fn iso(m: &[[f64; 4]; 4]) -> Isometry3<f64> {
    let h = Matrix4::from_fn(|i, j| m[i][j]);
    let back = iso_from_mat4(m).expect("finite");
    assert!(
        (back.to_homogeneous() - h).abs().max() < 1e-12,
        "not a rigid transform"
    );
    back
}

/// Table-frame mesh vertices of a part.
fn vertices(t_table_part: &Isometry3<f64>) -> Vec<Point3<f64>> {
    cell()
        .part
        .mesh
        .vertices
        .iter()
        .map(|v| t_table_part * v)
        .collect()
}

fn lowest(t: &Isometry3<f64>) -> f64 {
    vertices(t)
        .iter()
        .map(|p| p.z)
        .fold(f64::INFINITY, f64::min)
}

/// The smallest angle (degrees) between the part's downward direction and a resting normal.
fn degrees_from_stable(t: &Isometry3<f64>) -> f64 {
    let down = t.rotation.inverse() * -Vector3::z();
    cell()
        .part
        .stable_poses
        .iter()
        .map(|p| down.angle(&p.down_normal_part).to_degrees())
        .fold(f64::INFINITY, f64::min)
}

/// Whether `t_table_part` is `Cell::part_at` of stable pose `pose` at some place and yaw.
fn is_part_at(t: &Isometry3<f64>, pose: usize) -> bool {
    let k = &cell().part.stable_poses[pose].t_table_part;
    // T = Tr(x, y, 0) Rz(yaw) T_k  <=>  T T_k^-1 is a turn about z and a horizontal shift
    let place = t * k.inverse();
    let z_kept = (place.rotation * Vector3::z() - Vector3::z()).norm() < 1e-9;
    let yaw = place.rotation.euler_angles().2;
    let rebuilt = cell().t_base_table.inverse()
        * cell().part_at(place.translation.x, place.translation.y, yaw, pose);
    z_kept
        && place.translation.z.abs() < 1e-9
        && (rebuilt.to_homogeneous() - t.to_homogeneous()).abs().max() < 1e-9
}

#[test]
fn the_same_seed_and_index_give_the_same_image_in_any_order() {
    let s = sim();
    let a = s.image(7, 3);
    let b = s.image(7, 4);
    let again = s.image(7, 3);
    assert_eq!(a, again);
    assert_ne!(a.pixels, b.pixels);
    assert_ne!(a.truth.parts, b.truth.parts);
    assert_ne!(a.truth.t_base_camera, b.truth.t_base_camera);
    assert_eq!((a.width_px, a.height_px), (2448, 2048));
    assert_eq!(a.pixels.len(), 2448 * 2048);
    assert_eq!(a.truth.parts.len(), 10);
    assert_eq!((a.truth.seed, a.truth.index), (7, 3));
    // an arrangement of its own is the one the image shows
    let arr = s.arrangement(7, 3);
    for (p, t) in arr.parts.iter().zip(&a.truth.parts) {
        let shown = cell().t_base_table.inverse() * iso(&t.t_base_part);
        assert!(
            (shown.to_homogeneous() - p.t_table_part.to_homogeneous())
                .abs()
                .max()
                < 1e-12
        );
    }
}

#[test]
fn stable_pose_frequencies_follow_the_probabilities() {
    let arranger = Arranger::new(cell(), &SimParams::default()).unwrap();
    let poses = &cell().part.stable_poses;
    let mut counts = vec![0usize; poses.len()];
    for i in 0..2000 {
        for p in arranger.arrangement(11, i).parts {
            if let Placement::Flat { pose } = p.placement {
                counts[pose] += 1;
            }
        }
    }
    let n: usize = counts.iter().sum();
    assert!(n > 15_000, "{n} flat drops");
    let chi2: f64 = poses
        .iter()
        .zip(&counts)
        .map(|(p, &c)| {
            let e = p.probability * n as f64;
            (c as f64 - e).powi(2) / e
        })
        .sum();
    // 99.9 % quantile of chi-square with 8 degrees of freedom (9 poses)
    assert_eq!(poses.len(), 9);
    assert!(chi2 < 26.12, "chi2 {chi2:.1}: counts {counts:?} of {n}");
}

#[test]
fn arrangements_rest_on_the_table_walls_and_each_other_as_placed() {
    let arranger = Arranger::new(cell(), &SimParams::default()).unwrap();
    let lt = &cell().file.light_table;
    let half = [lt.inner_size_mm[0] * 0.5e-3, lt.inner_size_mm[1] * 0.5e-3];
    let (mut on_table, mut stacked, mut leaning, mut unsettled, mut across) = (0, 0, 0, 0, 0);
    for i in 0..300 {
        let arr = arranger.arrangement(5, i);
        for (k, p) in arr.parts.iter().enumerate() {
            let t = &p.t_table_part;
            let pts = vertices(t);
            // inside the walls, never below the table
            for q in &pts {
                assert!(
                    q.x.abs() <= half[0] + 1e-9 && q.y.abs() <= half[1] + 1e-9,
                    "{q}"
                );
                assert!(q.z >= -1e-9);
            }
            // no two hulls interpenetrate (parry's GJK, tested on its own in tests/collision.rs)
            let hull = cell().part.hull.support_map();
            for (j, q) in arr.parts.iter().enumerate().take(k) {
                let d = distance(
                    &pose_from_iso(t),
                    hull,
                    &pose_from_iso(&q.t_table_part),
                    hull,
                );
                assert!(
                    d > 0.0,
                    "part {k} sinks into part {j} of arrangement {i}: {d}"
                );
            }
            // a part resting on others has one end on the table, or lies above them all
            if !p.rests_on.is_empty() {
                let top = p
                    .rests_on
                    .iter()
                    .flat_map(|&j| vertices(&arr.parts[j].t_table_part))
                    .map(|q| q.z)
                    .fold(f64::NEG_INFINITY, f64::max);
                if lowest(t).abs() < 1e-9 {
                    across += 1;
                } else {
                    assert!(lowest(t) >= top - 1e-9, "part {k} floats");
                }
            }
            match p.placement {
                Placement::Flat { pose } if p.rests_on.is_empty() => {
                    on_table += 1;
                    assert!(is_part_at(t, pose), "flat part {k} of arrangement {i}");
                    assert!(lowest(t).abs() < 1e-9);
                }
                Placement::Flat { pose } => {
                    stacked += 1;
                    assert!(!is_part_at(t, pose), "a stacked part is tilted");
                }
                Placement::Leaning { wall } => {
                    leaning += 1;
                    assert!(p.rests_on.is_empty() && p.near_wall);
                    assert!(lowest(t).abs() < 1e-9, "low end on the table");
                    let deg = degrees_from_stable(t);
                    assert!((10.0 - 1e-9..=90.0).contains(&deg), "tilt {deg}");
                    // the high end touches the wall's inner face
                    let n = wall.inward();
                    let reach = pts
                        .iter()
                        .map(|q| -n.dot(&q.coords))
                        .fold(f64::MIN, f64::max);
                    let face = if n.x != 0.0 { half[0] } else { half[1] };
                    assert!((reach - face).abs() < 1e-6, "{reach} vs {face}");
                    let top = pts.iter().map(|q| q.z).fold(f64::MIN, f64::max);
                    assert!(top > 2e-3 && top <= lt.wall_height_mm * 1e-3 + 1e-9);
                }
                Placement::Unsettled => {
                    unsettled += 1;
                    assert!(degrees_from_stable(t) >= 10.0 - 1e-9);
                    assert!(lowest(t).abs() < 1e-9, "touches the table");
                }
            }
        }
    }
    let total = f64::from(on_table + stacked + leaning + unsettled);
    let share = |n: i32| f64::from(n) / total;
    assert!(
        (0.06..0.14).contains(&share(leaning)),
        "leaning {}",
        share(leaning)
    );
    assert!(
        (0.02..0.08).contains(&share(unsettled)),
        "unsettled {}",
        share(unsettled)
    );
    assert!(
        (0.05..0.4).contains(&share(stacked)),
        "stacked {}",
        share(stacked)
    );
    // most stacked parts tip over the part below rather than float above it
    assert!(
        across * 2 > stacked,
        "{across} of {stacked} stacked parts rest across"
    );
    eprintln!(
        "{on_table} on the table, {stacked} stacked ({across} across), {leaning} leaning, {unsettled} unsettled"
    );
}

#[test]
fn markers_are_projected_through_the_actual_camera_and_seen_dark_on_bright_backlight() {
    let s = sim();
    let (img, labels) = s.image_with_labels(3, 0);
    let t = &img.truth;
    let t_base_camera = iso(&t.t_base_camera);
    let nominal = cell().t_base_tool0_icp * cell().t_tool0_camera;
    let err = nominal.inverse() * t_base_camera;
    let e = err.translation.vector.abs().max();
    assert!(e > 1e-6 && e <= 2e-3 + 1e-12, "mount error {e} m");
    assert!(err.rotation.angle() <= (0.5f64 * 3f64.sqrt()).to_radians() + 1e-9);
    let view = TableView {
        camera: PinholeCamera::from_spec(&cell().file.camera),
        t_table_camera: iso(&t.t_base_table).inverse() * t_base_camera,
    };
    let w = img.width_px as usize;
    let at = |u: f64, v: f64| img.pixels[v.floor() as usize * w + u.floor() as usize];
    for (m, px) in cell().file.light_table.markers_mm.iter().zip(&t.markers_px) {
        let want = view
            .table_to_pixel([m[0] * 1e-3, m[1] * 1e-3, 0.0])
            .unwrap();
        assert!((want[0] - px[0]).abs() < 1e-9 && (want[1] - px[1]).abs() < 1e-9);
        assert!(at(px[0], px[1]) < 70, "marker pixel {}", at(px[0], px[1]));
    }
    // open backlight: pixels whose 7x7 neighbourhood of labels is all backlight
    let (cx, cy) = (w / 2, img.height_px as usize / 2);
    let mut bright = 0;
    for v in (cy - 300..cy + 300).step_by(37) {
        for u in (cx - 400..cx + 400).step_by(41) {
            let open = (v - 3..=v + 3).all(|vv| (u - 3..=u + 3).all(|uu| labels[vv * w + uu] == 0));
            if open {
                assert!(
                    img.pixels[v * w + u] > 130,
                    "backlight {}",
                    img.pixels[v * w + u]
                );
                bright += 1;
            }
        }
    }
    assert!(bright > 100, "{bright} open pixels");
    // and a part's pixel well inside it is dark
    let deep = (3..img.height_px as usize - 3)
        .flat_map(|v| (3..w - 3).map(move |u| (u, v)))
        .find(|&(u, v)| {
            (v - 2..=v + 2)
                .all(|vv| (u - 2..=u + 2).all(|uu| (1..=10).contains(&labels[vv * w + uu])))
        })
        .expect("a part's interior pixel");
    assert!(img.pixels[deep.1 * w + deep.0] < 70);
}

#[test]
fn states_agree_with_the_label_image_and_the_stable_poses() {
    let s = sim();
    let mut seen = std::collections::HashMap::new();
    for index in 0..4 {
        let (img, labels) = s.image_with_labels(21, index);
        let arr = s.arrangement(21, index);
        let (w, h) = (img.width_px as usize, img.height_px as usize);
        // per part, the labels of other parts within `r` pixels of its own (Chebyshev)
        let near_other = |i: usize, r: usize| {
            let me = 1 + i as u16;
            (0..h).any(|v| {
                (0..w).any(|u| {
                    labels[v * w + u] == me
                        && (v.saturating_sub(r)..(v + r + 1).min(h)).any(|vv| {
                            (u.saturating_sub(r)..(u + r + 1).min(w)).any(|uu| {
                                let l = labels[vv * w + uu];
                                l != me && (1..=10).contains(&l)
                            })
                        })
                })
            })
        };
        for (i, p) in img.truth.parts.iter().enumerate() {
            *seen.entry(p.state).or_insert(0) += 1;
            let area = labels.iter().filter(|&&l| l == 1 + i as u16).count() as u64;
            // labels keep every pixel a part touches, so they hold at least its area
            assert!(
                area >= p.pixel_area && area <= 2 * p.pixel_area + 200,
                "{area} {}",
                p.pixel_area
            );
            match p.state {
                PartState::Settled => {
                    assert!(
                        !near_other(i, 1),
                        "settled part {i} of image {index} touches another"
                    );
                    assert!(!arr.stacked(i));
                    let pose = p.stable_pose.expect("a settled part has its pose");
                    let t = cell().t_base_table.inverse() * iso(&p.t_base_part);
                    assert!(is_part_at(&t, pose));
                    assert!(lowest(&t).abs() < 1e-9);
                }
                PartState::Overlapping => {
                    assert!(p.stable_pose.is_none());
                    assert!(
                        arr.stacked(i) || near_other(i, 2),
                        "part {i} of image {index}"
                    );
                }
                PartState::Leaning | PartState::Unsettled => assert!(p.stable_pose.is_none()),
            }
        }
    }
    assert!(
        seen.get(&PartState::Settled).copied().unwrap_or(0) >= 15,
        "{seen:?}"
    );
}

#[test]
fn the_cli_writes_grey_pngs_and_parseable_truth() {
    let dir = std::env::temp_dir().join(format!("pickcell-sim-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_pickcell"))
        .args([
            "sim-images",
            "--count",
            "2",
            "--seed",
            "9",
            "--parts",
            "4",
            "--out",
        ])
        .arg(dir.join("sub"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in ["sim_0000", "sim_0001"] {
        let png = image::open(dir.join("sub").join(format!("{name}.png"))).unwrap();
        assert_eq!(png.color(), image::ColorType::L8);
        assert_eq!((png.width(), png.height()), (2448, 2048));
        let text = std::fs::read_to_string(dir.join("sub").join(format!("{name}.json"))).unwrap();
        let truth: GroundTruth = serde_json::from_str(&text).unwrap();
        assert_eq!(truth.parts.len(), 4);
        assert_eq!(truth.seed, 9);
        let raw: serde_json::Value = serde_json::from_str(&text).unwrap();
        for key in [
            "T_base_camera",
            "T_base_table",
            "markers_px",
            "exposure_gain",
            "width_px",
        ] {
            assert!(raw.get(key).is_some(), "{key}");
        }
        let part = &raw["parts"][0];
        for key in [
            "stable_pose",
            "T_base_part",
            "state",
            "near_wall",
            "in_view",
            "pixel_area",
        ] {
            assert!(part.get(key).is_some(), "{key}");
        }
    }
    // an output path under a file: a clear error naming it, no panic
    let file = dir.join("a_file");
    std::fs::write(&file, b"x").unwrap();
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_pickcell"))
        .args(["sim-images", "--count", "1", "--out"])
        .arg(file.join("images"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        !bad.status.success() && err.contains("a_file") && !err.contains("panicked"),
        "{err}"
    );
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_pickcell"))
        .args([
            "sim-images",
            "--count",
            "1",
            "--config",
            "/nonexistent/cell.yaml",
            "--out",
        ])
        .arg(dir.join("x"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        !bad.status.success() && err.contains("/nonexistent/cell.yaml"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// State shares over many images (run with `--ignored --nocapture`; a minute or so).
#[test]
#[ignore]
fn state_frequencies_over_200_images() {
    let s = sim();
    let mut n = std::collections::BTreeMap::new();
    let (mut near_wall, mut out_of_view, mut total) = (0, 0, 0);
    let mut times = Vec::new();
    for index in 0..200 {
        let started = std::time::Instant::now();
        let img = s.image(1, index);
        times.push(started.elapsed().as_secs_f64());
        for p in img.truth.parts {
            *n.entry(format!("{:?}", p.state)).or_insert(0usize) += 1;
            near_wall += usize::from(p.near_wall);
            out_of_view += usize::from(!p.in_view);
            total += 1;
        }
    }
    for (k, v) in &n {
        println!("{k}: {v} ({:.1} %)", 100.0 * *v as f64 / total as f64);
    }
    println!("near a wall {near_wall}, not fully in view {out_of_view}, of {total}",);
    times.sort_by(f64::total_cmp);
    println!(
        "per image: min {:.3} s, median {:.3} s, max {:.3} s",
        times[0],
        times[times.len() / 2],
        times[times.len() - 1]
    );
    assert!(n["Settled"] > total / 2);
}
