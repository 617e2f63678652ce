//! The reference database (paper 5.2) against independent references.

use pickcell::cell::Cell;
use pickcell::vision::PinholeCamera;
use pickcell::vision::reference::{cell_inputs, cell_stable_poses};
use pickcell::vision::render::Renderer;

#[test]
fn timing() {
    let cell = Cell::default_cell().unwrap();
    let poses = cell_stable_poses(&cell).unwrap();
    let r = Renderer::new(&PinholeCamera::from_spec(&cell.file.camera));
    let inputs = cell_inputs(&cell, &r, &poses);
    let sil = pickcell::vision::reference::SilhouetteRenderer {
        renderer: &r,
        mesh: &cell.part.mesh,
        t_camera_table: inputs.t_base_camera.inverse() * inputs.t_base_table,
        t_table_part: poses.iter().map(|p| p.t_table_part).collect(),
    };
    let t = std::time::Instant::now();
    let mut a = 0;
    let n: usize = std::env::var("NSIL").ok().and_then(|s| s.parse().ok()).unwrap_or(500);
    for k in 0..n {
        a += sil.render(k % 9, 0.01, 0.02, k as f64 * 0.1).area_px;
    }
    println!("{:.1} us per silhouette, {a}", t.elapsed().as_secs_f64() / n as f64 * 1e6);
}
