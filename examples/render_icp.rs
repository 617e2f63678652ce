//! Renders what the camera sees from the default cell's image capture pose, with parts
//! dropped on the table at seeded random places, to a PNG a person can look at.
//!
//! `cargo run --release --example render_icp -- OUT.png [PARTS] [SEED]`

use image::GrayImage;
use pickcell::cell::Cell;
use pickcell::vision::PinholeCamera;
use pickcell::vision::render::{Renderer, Scene, Shading, TableGeometry};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn main() {
    let mut args = std::env::args().skip(1);
    let out = args.next().unwrap_or_else(|| "icp.png".into());
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(10);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    println!("seed {seed}");
    let cell = Cell::default_cell().expect("default cell");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = nalgebra::Vector3::from(cell.file.grasps[0].rest_normal_part);
    let half = cell
        .file
        .light_table
        .inner_size_mm
        .map(|v| v * 0.5e-3 - 0.015);
    let poses: Vec<_> = (0..n)
        .map(|_| {
            cell.part_on_table(
                rng.random_range(-half[0]..half[0]),
                rng.random_range(-half[1]..half[1]),
                rng.random_range(0.0..std::f64::consts::TAU),
                &normal,
            )
        })
        .collect();
    let camera = PinholeCamera::from_spec(&cell.file.camera);
    let scene = Scene {
        t_base_camera: cell.t_base_tool0_icp * cell.t_tool0_camera,
        camera,
        table: TableGeometry::from_spec(&cell.file.light_table, cell.t_base_table),
        parts: poses.iter().map(|p| (&cell.part.mesh, *p)).collect(),
    };
    let pixels = Renderer::new(&camera).render_mono8(&scene, &Shading::default());
    let img = GrayImage::from_raw(camera.width_px, camera.height_px, pixels).expect("frame size");
    img.save(&out).expect("write the PNG");
    println!("wrote {out}");
}
