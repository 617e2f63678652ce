//! Stable resting poses (paper 5.1): closed-form cases, the three part meshes against the
//! trimesh / pybullet reference in tests/data/stable_poses_reference.json (made by
//! tests/reference/stable_poses_reference.sh; no Python runs here), and bad input.

use std::f64::consts::PI;
use std::path::Path;

use nalgebra::{Point3, Vector3};
use pickcell::geometry::{
    GeometryError, StablePose, StablePoseParams, TriMesh, load_mesh, mass_properties, stable_poses,
};
use serde_json::Value;

fn cloud(points: Vec<Point3<f64>>) -> TriMesh {
    TriMesh {
        vertices: points,
        triangles: vec![],
    }
}

fn box_mesh(a: f64, b: f64, c: f64) -> TriMesh {
    cloud(
        (0..8)
            .map(|i| {
                let s = |bit: u32| if i >> bit & 1 == 1 { 0.5 } else { -0.5 };
                Point3::new(a * s(0), b * s(1), c * s(2))
            })
            .collect(),
    )
}

fn defaults() -> StablePoseParams {
    StablePoseParams::default()
}

fn angle_deg(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.normalize()
        .dot(&b.normalize())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

fn assert_sum_one(poses: &[StablePose]) {
    let s: f64 = poses.iter().map(|p| p.probability).sum();
    assert!((s - 1.0).abs() < 1e-9, "probabilities sum to {s}");
}

/// Solid angle of the face with sides (s, t) of a box, seen from the centre, the face at
/// distance h: 4 arcsin(s t / sqrt((s^2 + 4h^2)(t^2 + 4h^2))).
fn face_solid_angle(s: f64, t: f64, h: f64) -> f64 {
    4.0 * (s * t / ((s * s + 4.0 * h * h) * (t * t + 4.0 * h * h)).sqrt()).asin()
}

/// A box has 6 poses; each has probability equal to its face's solid angle from the centre
/// over 4 pi (opposite faces equal), the margin is half the face's shorter side, the CoG
/// height half the third side, and the pose puts the box on z = 0.
#[test]
fn box_probabilities_match_the_solid_angle_formula() {
    let (a, b, c) = (0.01, 0.02, 0.035);
    let poses = stable_poses(&box_mesh(a, b, c), &Point3::origin(), &defaults()).unwrap();
    assert_eq!(poses.len(), 6);
    assert_sum_one(&poses);
    let dims = [a, b, c];
    let mut total = 0.0;
    for p in &poses {
        let axis = p.down_normal_part.iamax();
        assert!((p.down_normal_part[axis].abs() - 1.0).abs() < 1e-12);
        let (s, t) = (dims[(axis + 1) % 3], dims[(axis + 2) % 3]);
        let h = dims[axis] / 2.0;
        let expect = face_solid_angle(s, t, h) / (4.0 * PI);
        total += expect;
        assert!((p.probability - expect).abs() < 1e-12, "{p:?} vs {expect}");
        assert!((p.margin_m - s.min(t) / 2.0).abs() < 1e-12, "{p:?}");
        assert!((p.cog_height_m - h).abs() < 1e-12);
        assert!((p.facet_area_m2 - s * t).abs() < 1e-15);
        // Transform: the resting face goes to z = 0, the CoG straight above it at h.
        let cog_table = p.t_table_part * Point3::origin();
        assert!((cog_table.z - h).abs() < 1e-12);
        let down = p.t_table_part.rotation * p.down_normal_part;
        assert!((down + Vector3::z()).norm() < 1e-12);
    }
    assert!(
        (total - 1.0).abs() < 1e-12,
        "the formula itself sums to {total}"
    );
    // Opposite faces are equally likely (sorted, so they are neighbours).
    for pair in poses.chunks(2) {
        assert!((pair[0].probability - pair[1].probability).abs() < 1e-12);
        assert!(angle_deg(&pair[0].down_normal_part, &-pair[1].down_normal_part) < 1e-9);
    }
}

#[test]
fn cube_poses_are_all_one_sixth() {
    let poses = stable_poses(&box_mesh(0.02, 0.02, 0.02), &Point3::origin(), &defaults()).unwrap();
    assert_eq!(poses.len(), 6);
    for p in &poses {
        assert!((p.probability - 1.0 / 6.0).abs() < 1e-12, "{p:?}");
        assert!((p.margin_m - 0.01).abs() < 1e-12);
    }
}

/// A 64-gon prism: two end caps of equal probability (close to the disc's solid angle
/// 2 pi (1 - h / sqrt(h^2 + r^2)) over 4 pi) and ONE side pose, not 64: the 64 side facets
/// are 5.6 degrees apart, but rolling between neighbours lifts the CoG by only
/// r (1 - cos(pi/64)), below the minimum margin, so they merge.
#[test]
fn cylinder_64_gives_two_ends_and_one_side_pose() {
    let (r, len, n) = (0.005, 0.02, 64);
    let poses = stable_poses(&prism(r, len, n), &Point3::origin(), &defaults()).unwrap();
    assert_eq!(poses.len(), 3, "{poses:#?}");
    assert_sum_one(&poses);
    let ends: Vec<&StablePose> = poses
        .iter()
        .filter(|p| p.down_normal_part.z.abs() > 0.999)
        .collect();
    assert_eq!(ends.len(), 2);
    assert!((ends[0].probability - ends[1].probability).abs() < 1e-9);
    let h = len / 2.0;
    let disc = (1.0 - h / (h * h + r * r).sqrt()) / 2.0;
    assert!(
        (ends[0].probability - disc).abs() < 2e-3 * disc,
        "{} vs {disc}",
        ends[0].probability
    );
    let side = poses
        .iter()
        .find(|p| p.down_normal_part.z.abs() < 1e-9)
        .expect("a side pose");
    assert!((side.probability - (1.0 - 2.0 * ends[0].probability)).abs() < 1e-9);
    assert!((side.cog_height_m - r * (PI / 64.0).cos()).abs() < 1e-12);
    // With merging by the normal tolerance alone (no rolling barrier) the side splits: this is
    // what the merge step prevents.
    let strict = StablePoseParams {
        min_margin_m: 0.0,
        ..defaults()
    };
    assert_eq!(
        stable_poses(&prism(r, len, n), &Point3::origin(), &strict)
            .unwrap()
            .len(),
        66
    );
}

/// A regular n-gon prism of circumradius r along z, centred on the origin.
fn prism(r: f64, len: f64, n: usize) -> TriMesh {
    let mut pts = vec![];
    for k in 0..n {
        let phi = 2.0 * PI * k as f64 / n as f64;
        for z in [-len / 2.0, len / 2.0] {
            pts.push(Point3::new(r * phi.cos(), r * phi.sin(), z));
        }
    }
    cloud(pts)
}

/// A hexagonal prism's side facets are 60 degrees apart with a real barrier: 6 side poses.
#[test]
fn hexagonal_prism_keeps_its_six_sides() {
    let poses = stable_poses(&prism(0.005, 0.02, 6), &Point3::origin(), &defaults()).unwrap();
    assert_eq!(poses.len(), 8);
    assert_sum_one(&poses);
}

// ---------------------------------------------------------------- the three parts

struct Part {
    file: String,
    poses: Vec<StablePose>,
    reference: Value,
}

fn parts() -> Vec<Part> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("tests/data/stable_poses_reference.json"))
        .expect("reference JSON");
    let json: Value = serde_json::from_str(&text).expect("valid JSON");
    let mut out = vec![];
    for part in json["parts"].as_array().expect("parts") {
        let file = part["mesh"].as_str().expect("mesh").to_string();
        let scale = part["scale_to_m"].as_f64().expect("scale");
        let mesh = load_mesh(&root.join(&file), scale).expect("load");
        let cog = mass_properties(&mesh, 1000.0)
            .expect("mass")
            .centre_of_gravity;
        let com = vec3(&part["com"]);
        assert!(
            (cog.coords - com).norm() < 1e-9,
            "{file}: CoG differs from trimesh's"
        );
        let poses = stable_poses(&mesh, &cog, &defaults()).expect("poses");
        out.push(Part {
            file,
            poses,
            reference: part.clone(),
        });
    }
    out
}

fn vec3(v: &Value) -> Vector3<f64> {
    let a: Vec<f64> = v
        .as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect();
    Vector3::new(a[0], a[1], a[2])
}

/// (normal, probability, 4x4) of trimesh's poses.
fn trimesh_poses(part: &Part) -> Vec<(Vector3<f64>, f64, Value)> {
    part.reference["trimesh"]
        .as_array()
        .expect("trimesh")
        .iter()
        .map(|p| {
            (
                vec3(&p["down_normal"]),
                p["prob"].as_f64().expect("prob"),
                p["T"].clone(),
            )
        })
        .collect()
}

/// Index of our pose nearest to `n`, if within `deg`.
fn nearest(poses: &[StablePose], n: &Vector3<f64>, deg: f64) -> Option<usize> {
    (0..poses.len())
        .map(|k| (k, angle_deg(&poses[k].down_normal_part, n)))
        .filter(|&(_, a)| a <= deg)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
}

/// The same set of poses as trimesh after merging: each of ours is one of trimesh's (same
/// hull triangle normal, same 4x4 transform to 1e-9), and each trimesh pose of >= 1 %
/// lies within 6 degrees of one of ours (the merged rim pose of the ring terminal spans
/// +-2.7 degrees: its mirror-image members are 5.4 degrees apart).
#[test]
fn parts_have_the_same_poses_as_trimesh_after_merging() {
    for part in parts() {
        assert_sum_one(&part.poses);
        let tm = trimesh_poses(&part);
        for p in &part.poses {
            let (_, _, t) = tm
                .iter()
                .find(|(n, _, _)| angle_deg(n, &p.down_normal_part) < 1e-6)
                .unwrap_or_else(|| panic!("{}: our pose {p:?} is not one of trimesh's", part.file));
            let m = p.t_table_part.to_homogeneous();
            // For a vertical normal trimesh's yaw comes from rounding noise in its normal
            // (x = normalised (-n_y, n_x, 0) of a ~1e-17 vector): compare only the z row.
            let n = p.down_normal_part;
            let first_row = if n.x.hypot(n.y) > 1e-6 { 0 } else { 2 };
            for r in first_row..4 {
                for c in 0..4 {
                    let want = t[r][c].as_f64().expect("number");
                    assert!(
                        (m[(r, c)] - want).abs() < 1e-9,
                        "{}: T[{r}][{c}] {} vs {want}",
                        part.file,
                        m[(r, c)]
                    );
                }
            }
        }
        for (n, prob, _) in &tm {
            if *prob >= 0.01 {
                assert!(
                    nearest(&part.poses, n, 6.0).is_some(),
                    "{}: trimesh pose {n:?} ({prob}) has no match",
                    part.file
                );
            }
        }
    }
}

/// Probabilities of the dominant poses (>= 10 %) within 5 percentage points of trimesh's
/// quasi-static probabilities, summed over the trimesh poses merged into each of ours (the
/// quasi-static model is what we implement; the drop test is compared in the next test).
#[test]
fn dominant_probabilities_match_trimesh_within_5_points() {
    for part in parts() {
        let tm = trimesh_poses(&part);
        let mut merged = vec![0.0; part.poses.len()];
        for (n, prob, _) in &tm {
            if let Some(k) = nearest(&part.poses, n, 6.0) {
                merged[k] += prob;
            }
        }
        for (p, want) in part.poses.iter().zip(&merged) {
            if p.probability >= 0.10 {
                assert!(
                    (p.probability - want).abs() <= 0.05,
                    "{}: {p:?} vs trimesh {want}",
                    part.file
                );
            }
        }
    }
}

/// Against the pybullet drop test (1000 drops). Where the two disagree we follow the
/// quasi-static model (trimesh's), and this test says where they may disagree:
/// - poses with a deep basin (margin >= 0.25 x CoG height, i.e. a tilt of 14 degrees or more
///   to topple) and >= 10 % probability: the drop frequency within 5 percentage points plus
///   3 binomial standard errors (large flat faces win a few points in the drop test because a
///   bouncing part loses its energy there);
/// - shallow poses (the ring terminal's "on the side" and "upside down", margins 0.2-0.35 mm
///   at 3.4 mm CoG height, nearly the same CoG height as each other) are not compared
///   pose by pose: a dropped part carries momentum across their low barriers, so the drop
///   test moves probability from "upside down" (quasi-static 16 %, drop 9 % spread along the
///   rim) to "on the side" (15 % each, drop 20-22 % each). Their total is checked instead.
#[test]
fn dominant_probabilities_match_the_drop_test() {
    for part in parts() {
        let Some(drops) = part.reference["drop"]["drops"].as_f64() else {
            continue; // reference made without physics
        };
        let facets = part.reference["facets"].as_array().expect("facets");
        let mut freq = vec![0.0; part.poses.len()];
        let mut total_drop = 0.0;
        for f in facets {
            let df = f["drop_freq"].as_f64().unwrap_or(0.0);
            total_drop += df;
            if let Some(k) = nearest(&part.poses, &vec3(&f["down_normal"]), 6.0) {
                freq[k] += df;
            }
        }
        println!("{}", part.file);
        let (mut shallow_ours, mut deep_drop) = (0.0, 0.0);
        for (p, df) in part.poses.iter().zip(&freq) {
            let n = p.down_normal_part;
            println!(
                "  [{:+.4} {:+.4} {:+.4}] ours {:.4} drop {:.3} margin {:.3e} m",
                n.x, n.y, n.z, p.probability, df, p.margin_m
            );
            let deep = p.margin_m >= 0.25 * p.cog_height_m;
            if deep {
                deep_drop += df;
            } else {
                shallow_ours += p.probability;
            }
            if p.probability >= 0.10 && deep {
                let sigma = (p.probability * (1.0 - p.probability) / drops).sqrt();
                assert!(
                    (p.probability - df).abs() <= 0.05 + 3.0 * sigma,
                    "{}: {p:?} vs drop {df}",
                    part.file
                );
            }
        }
        // Everything the drop test did not put on a deep pose went to the shallow ones.
        let shallow_drop = total_drop - deep_drop;
        let sigma = (shallow_ours * (1.0 - shallow_ours) / drops).sqrt();
        assert!(
            (shallow_ours - shallow_drop).abs() <= 0.05 + 3.0 * sigma,
            "{}: shallow poses {shallow_ours} vs drop {shallow_drop}",
            part.file
        );
    }
}

/// Margins and CoG heights of our poses against the reference facet check.
#[test]
fn margins_match_the_facet_check() {
    for part in parts() {
        for f in part.reference["facets"].as_array().expect("facets") {
            let n = vec3(&f["down_normal"]);
            let Some(p) = part
                .poses
                .iter()
                .find(|p| angle_deg(&p.down_normal_part, &n) < 0.5)
            else {
                continue;
            };
            let margin = f["margin"].as_f64().expect("margin");
            // A merged pose's support polygon includes the corners a tilt within the
            // tolerance brings down, so its margin is at least the single facet's.
            assert!(
                p.margin_m >= margin - 1e-9,
                "{}: {p:?} vs {margin}",
                part.file
            );
            if (f["area"].as_f64().expect("area") - p.facet_area_m2).abs() < 1e-12 {
                assert!(
                    (p.margin_m - margin).abs() < 1e-9,
                    "{}: {p:?} vs {margin}",
                    part.file
                );
            }
        }
    }
}

/// The ring terminal's "upside down" pose (barrel top + 64-gon ring rim, ~15 degrees) is
/// one pose, not a cluster of slivers.
#[test]
fn ring_terminal_upside_down_is_one_pose() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mesh = load_mesh(&root.join("data/parts/ring_terminal_m5_6mm2.stl"), 0.001).unwrap();
    let cog = mass_properties(&mesh, 1000.0).unwrap().centre_of_gravity;
    let poses = stable_poses(&mesh, &cog, &defaults()).unwrap();
    let up = Vector3::new(-0.264, 0.0, 0.964);
    let near: Vec<_> = poses
        .iter()
        .filter(|p| angle_deg(&p.down_normal_part, &up) < 8.0)
        .collect();
    assert_eq!(near.len(), 1, "{near:#?}");
    assert!(near[0].probability > 0.14);
    // Not a knife-edge choice of tolerance: the same 9 poses from 2.5 to 5 degrees.
    for deg in [2.5f64, 3.0, 5.0] {
        let p = StablePoseParams {
            normal_tolerance_rad: deg.to_radians(),
            ..defaults()
        };
        let other = stable_poses(&mesh, &cog, &p).unwrap();
        assert_eq!(other.len(), 9, "{deg} deg");
        assert!((other[1].probability - near[0].probability).abs() < 1e-12);
    }
    // Speed is measured by `cargo bench --bench stable_poses`, not here.
}

// ---------------------------------------------------------------- bad input

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let p = defaults();
    let o = Point3::origin();
    assert!(matches!(
        stable_poses(&TriMesh::default(), &o, &p),
        Err(GeometryError::HullTooFewPoints { .. })
    ));
    let flat = cloud(vec![
        Point3::new(0., 0., 0.),
        Point3::new(1., 0., 0.),
        Point3::new(0., 1., 0.),
        Point3::new(1., 1., 0.),
    ]);
    assert!(matches!(
        stable_poses(&flat, &o, &p),
        Err(GeometryError::HullDegenerate { .. })
    ));
    let cube = box_mesh(1.0, 1.0, 1.0);
    assert!(matches!(
        stable_poses(&cube, &Point3::new(f64::NAN, 0., 0.), &p),
        Err(GeometryError::NonFiniteCog)
    ));
    assert!(matches!(
        stable_poses(&cube, &Point3::new(0.7, 0., 0.), &p),
        Err(GeometryError::CogOutsideHull { .. })
    ));
    assert!(matches!(
        stable_poses(&cube, &Point3::new(0.5, 0., 0.), &p),
        Err(GeometryError::CogOutsideHull { .. })
    ));
    let mut nan = box_mesh(1.0, 1.0, 1.0);
    nan.vertices[3].y = f64::INFINITY;
    assert!(matches!(
        stable_poses(&nan, &o, &p),
        Err(GeometryError::NonFinitePoint { .. })
    ));
    let bad_index = TriMesh {
        vertices: cube.vertices.clone(),
        triangles: vec![[0, 1, 99]],
    };
    assert!(matches!(
        stable_poses(&bad_index, &o, &p),
        Err(GeometryError::InvalidIndex { .. })
    ));
    for bad in [
        StablePoseParams {
            normal_tolerance_rad: f64::NAN,
            ..p
        },
        StablePoseParams {
            perturbation_rad: 0.0,
            ..p
        },
        StablePoseParams {
            min_margin_m: f64::NAN,
            ..p
        },
    ] {
        assert!(matches!(
            stable_poses(&cube, &o, &bad),
            Err(GeometryError::InvalidStableParams { .. })
        ));
    }
}

/// The perturbation check: trimesh keeps every stable hull triangle, including slivers a 1
/// degree tilt rolls out of (the idler riser's four 0.07 % poses on its rounded end, margins
/// 0.15-0.46 mm under a 44 mm high CoG; the ring terminal's rim slivers). We drop them and
/// hand their probability on, so the count falls but the sum stays 1 and every pose left
/// survives its own test: margin at least the minimum.
#[test]
fn perturbation_drops_sliver_poses_and_keeps_the_sum() {
    let counts: Vec<(usize, usize)> = parts()
        .iter()
        .map(|p| (trimesh_poses(p).len(), p.poses.len()))
        .collect();
    // ring terminal, featuretype, idler riser
    assert_eq!(counts, vec![(18, 9), (6, 6), (9, 5)]);
    for part in parts() {
        assert_sum_one(&part.poses);
        let mesh_diag = {
            let root = Path::new(env!("CARGO_MANIFEST_DIR"));
            let scale = part.reference["scale_to_m"].as_f64().expect("scale");
            let (lo, hi) = load_mesh(&root.join(&part.file), scale)
                .expect("load")
                .aabb();
            (hi - lo).norm()
        };
        for p in &part.poses {
            assert!(p.margin_m >= 1e-3 * mesh_diag, "{}: {p:?}", part.file);
        }
    }
    let idler = &parts()[2];
    for n in [
        Vector3::new(0.0524, 0.9986, 0.0),
        Vector3::new(0.1566, 0.9877, 0.0),
    ] {
        assert!(nearest(&idler.poses, &n, 1.0).is_none());
    }
}

/// Random convex clouds (some nearly flat) with a CoG anywhere inside: never a panic, and
/// when poses come back their probabilities sum to 1 and each has a positive margin.
#[test]
fn random_clouds_never_panic() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut ok = 0;
    for case in 0..300 {
        let n = rng.random_range(4..60);
        let flat = if case % 5 == 0 { 1e-6 } else { 1.0 };
        let pts: Vec<Point3<f64>> = (0..n)
            .map(|_| {
                Point3::new(
                    rng.random_range(-0.01..0.01),
                    rng.random_range(-0.01..0.01),
                    flat * rng.random_range(-0.01..0.01),
                )
            })
            .collect();
        let w: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..1.0)).collect();
        let sw: f64 = w.iter().sum();
        let cog = Point3::from(
            pts.iter()
                .zip(&w)
                .fold(Vector3::zeros(), |acc, (p, wi)| acc + p.coords * (wi / sw)),
        );
        if let Ok(poses) = stable_poses(&cloud(pts), &cog, &defaults()) {
            assert!(!poses.is_empty());
            assert_sum_one(&poses);
            assert!(
                poses
                    .iter()
                    .all(|p| p.margin_m > 0.0 && p.probability > 0.0)
            );
            ok += 1;
        }
    }
    assert!(ok >= 200, "only {ok} of 300 random clouds gave poses");
}
