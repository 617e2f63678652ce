//! The planning-scene export (`examples/export_planning_scene.rs`) against pickcell itself: the
//! exported chain, evaluated here with plain 4x4 matrices and Rodrigues' formula (no
//! `SerialChain`), puts every body where `CollisionWorld::body_poses` does, in both worlds, at
//! seeded configurations and at the check set's; the pair indices are in range; the check
//! set's verdicts are pickcell's.

#[allow(dead_code)]
#[path = "../examples/export_planning_scene.rs"]
mod export;

use pickcell::cell::{Cell, CollisionWorld};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

type M4 = [[f64; 4]; 4];

fn m4(v: &Value) -> M4 {
    let mut m = [[0.0; 4]; 4];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = v[i][j].as_f64().expect("a number");
        }
    }
    m
}

fn mul(a: &M4, b: &M4) -> M4 {
    let mut c = [[0.0; 4]; 4];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// Rotation by `angle` about the unit `axis` (Rodrigues), as a 4x4.
fn rot(axis: [f64; 3], angle: f64) -> M4 {
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let [x, y, z] = [axis[0] / n, axis[1] / n, axis[2] / n];
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y, 0.0],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x, 0.0],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

const IDENTITY: M4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

/// `T_base_link` of every chain link at `q`, from the exported chain alone.
fn links_fk(chain: &Value, q: &[f64; 6]) -> Vec<M4> {
    let mut out: Vec<M4> = Vec::new();
    for (i, link) in chain["links"].as_array().unwrap().iter().enumerate() {
        let parent = link["parent"].as_i64().unwrap();
        assert!(parent < i as i64, "link {i}'s parent comes before it");
        let base = if parent < 0 {
            IDENTITY
        } else {
            out[parent as usize]
        };
        let mut t = mul(&base, &m4(&link["origin"]));
        if let Some(k) = link["joint"].as_u64() {
            let a = &link["axis"];
            let axis = [0, 1, 2].map(|j| a[j].as_f64().unwrap());
            t = mul(&t, &rot(axis, q[k as usize]));
        }
        out.push(t);
    }
    out
}

fn worst_pose_error(scene: &Value, world_key: &str, world: &CollisionWorld, q: &[f64; 6]) -> f64 {
    let links = links_fk(&scene["chain"], q);
    let bodies = scene["worlds"][world_key]["bodies"].as_array().unwrap();
    let expected = world.body_poses(q);
    assert_eq!(bodies.len(), expected.len());
    let mut worst = 0.0f64;
    for (b, want) in bodies.iter().zip(&expected) {
        let got = links[b["link"].as_u64().unwrap() as usize];
        let want = want.to_homogeneous();
        for (i, row) in got.iter().enumerate().take(3) {
            for (j, x) in row.iter().enumerate() {
                worst = worst.max((x - want[(i, j)]).abs());
            }
        }
    }
    worst
}

#[test]
fn exported_chain_reproduces_every_body_pose_and_the_check_set_is_pickcells() {
    let cell = Cell::default_cell().unwrap();
    let scene = export::scene_json(&cell);
    let (empty, carrying, _) = export::worlds(&cell);
    let worlds = [("empty", &empty), ("carrying", &carrying)];
    let chain = &scene["chain"];
    assert_eq!(
        chain["links"].as_array().unwrap().len(),
        cell.robot.chain.link_names().len()
    );
    let joints: Vec<u64> = chain["links"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|l| l["joint"].as_u64())
        .collect();
    assert_eq!(
        joints,
        vec![0, 1, 2, 3, 4, 5],
        "each joint moves one link, in order"
    );

    // seeded configurations, some beyond the limits (the chain does not care)
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut worst = 0.0f64;
    for _ in 0..100 {
        let q: [f64; 6] = std::array::from_fn(|_| rng.random_range(-7.0..7.0));
        for (key, w) in worlds {
            worst = worst.max(worst_pose_error(&scene, key, w, &q));
        }
    }
    assert!(worst <= 1e-9, "exported chain off by {worst:e} m");

    for (key, _) in worlds {
        let wj = &scene["worlds"][key];
        let nb = wj["bodies"].as_array().unwrap().len() as u64;
        let no = wj["obstacles"].as_array().unwrap().len() as u64;
        for p in wj["body_obstacle_pairs"].as_array().unwrap() {
            assert!(p[0].as_u64().unwrap() < nb && p[1].as_u64().unwrap() < no);
        }
        for p in wj["body_body_pairs"].as_array().unwrap() {
            assert!(p[0].as_u64().unwrap() < nb && p[1].as_u64().unwrap() < nb);
        }
    }

    // the check set: its poses are the chain's, its verdicts pickcell's, and it has free
    // configurations in both worlds and free task configurations
    let margin = scene["margin_m"].as_f64().unwrap();
    assert_eq!(margin, 0.004);
    let mut free = [0usize; 2];
    for entry in scene["check_set"].as_array().unwrap() {
        let q: [f64; 6] = std::array::from_fn(|j| entry["q"][j].as_f64().unwrap());
        for (n, (key, w)) in worlds.iter().enumerate() {
            let e = &entry["worlds"][key];
            let collides = e["pickcell_collides"].as_bool().unwrap();
            assert_eq!(collides, w.first_collision(&q, margin).is_some());
            free[n] += usize::from(!collides);
            let links = links_fk(chain, &q);
            let bodies = scene["worlds"][key]["bodies"].as_array().unwrap();
            for (b, pose) in bodies.iter().zip(e["body_poses"].as_array().unwrap()) {
                let got = links[b["link"].as_u64().unwrap() as usize];
                let want = m4(pose);
                for i in 0..3 {
                    for j in 0..4 {
                        assert!((got[i][j] - want[i][j]).abs() <= 1e-9);
                    }
                }
            }
        }
    }
    assert!(free[0] >= export::N_FREE_EMPTY && free[1] >= export::N_FREE_CARRYING);
    for tag in ["icp", "gp_near/0", "pp_near"] {
        assert!(
            scene["check_set"]
                .as_array()
                .unwrap()
                .iter()
                .any(|e| e["tag"] == tag
                    && !e["worlds"]["empty"]["pickcell_collides"].as_bool().unwrap()),
            "no free {tag} configuration"
        );
    }
}
