//! The human-readable summary of a cell and its self-checks (`pickcell check-config`).

use std::fmt::Write;

use super::Cell;
use super::selfcheck::CellReport;

fn mm(v: f64) -> String {
    format!("{:.1}", v * 1e3)
}

/// The summary: robot, gripper, camera, table, press and fixture, part, solids, and the
/// reachability of the key poses.
pub fn summary_text(cell: &Cell, report: &CellReport) -> String {
    let f = &cell.file;
    let mut s = String::new();
    let _ = writeln!(s, "cell: {} ({})", f.name, cell.source);
    let r = &cell.robot;
    let _ = writeln!(
        s,
        "robot: {} joints {} -> {} of {}, analytic IK `{}`",
        r.chain.dof(),
        r.chain.root_link(),
        r.chain.tip_link(),
        f.robot.urdf,
        r.ik.name
    );
    for l in &r.limits {
        let _ = writeln!(
            s,
            "  {:<20} [{:>7.3}, {:>7.3}] rad  vmax {:.4} rad/s  amax {:.4} rad/s^2",
            l.name, l.lower_rad, l.upper_rad, l.vmax_rad_s, l.amax_rad_s2
        );
    }
    let (lo, hi) = cell
        .gripper
        .opening_range_m()
        .unwrap_or((f64::NAN, f64::NAN));
    let tcp = cell.t_tool0_tcp().translation.vector;
    let _ = writeln!(
        s,
        "gripper: {} stroke {}..{} mm, travel opening {:.1} mm, TCP at ({}, {}, {}) mm from tool0",
        f.gripper.urdf,
        mm(lo),
        mm(hi),
        f.gripper.travel_opening_mm,
        mm(tcp.x),
        mm(tcp.y),
        mm(tcp.z)
    );
    let c = &f.camera;
    let _ = writeln!(
        s,
        "camera: {}x{} px, fx {:.1} fy {:.1} px, {} distortion {:?}",
        c.width_px, c.height_px, c.k_px[0], c.k_px[4], c.distortion_model, c.d
    );
    let t = &f.light_table;
    let tp = cell.t_base_table.translation.vector;
    let _ = writeln!(
        s,
        "light table: {}x{} mm inside, walls {} mm high {} mm thick, surface at ({}, {}, {}) mm",
        t.inner_size_mm[0],
        t.inner_size_mm[1],
        t.wall_height_mm,
        t.wall_thickness_mm,
        mm(tp.x),
        mm(tp.y),
        mm(tp.z)
    );
    let fx = cell.t_base_fixture.translation.vector;
    let _ = writeln!(
        s,
        "press: {} body blocks, fixture ({} blocks) at ({}, {}, {}) mm; obstacle wall `{}` top {} mm above the table",
        f.press.body.len(),
        f.press.fixture.len(),
        mm(fx.x),
        mm(fx.y),
        mm(fx.z),
        f.obstacle_wall.name,
        mm(f.obstacle_wall.pose.xyz_m[2] + f.obstacle_wall.size_mm[2] * 0.5e-3 - tp.z)
    );
    let p = &cell.part;
    let cog = p.mass.centre_of_gravity;
    let _ = writeln!(
        s,
        "part: {} volume {:.1} mm^3, mass {:.2} g, centre of gravity ({:.2}, {:.2}, {:.2}) mm",
        p.name,
        p.mass.volume_m3 * 1e9,
        p.mass.mass_kg * 1e3,
        cog.x * 1e3,
        cog.y * 1e3,
        cog.z * 1e3
    );
    let (n_bo, n_bb) = cell.world.pair_counts();
    let _ = writeln!(
        s,
        "collision: {} moving solids, {} obstacles, {} solid-obstacle and {} self pairs checked, safety distance {} mm, contact clearance {} mm",
        cell.world.bodies().len(),
        cell.world.obstacles().len(),
        n_bo,
        n_bb,
        f.safety_distance_mm,
        f.contact_clearance_mm
    );
    if !cell.auto_allowed.is_empty() {
        let pairs: Vec<String> = cell
            .auto_allowed
            .iter()
            .map(|(a, b)| format!("{a}/{b}"))
            .collect();
        let _ = writeln!(
            s,
            "  always within the safety distance, so allowed: {}",
            pairs.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "key poses (collision-free configurations / IK branches):"
    );
    for pose in &report.poses {
        let free = pose.free();
        let _ = writeln!(
            s,
            "  {:<40} {} / {}  (margin {} mm)",
            pose.name,
            free.len(),
            pose.branches.len(),
            mm(pose.margin_m)
        );
        for (q, hit) in &pose.branches {
            let qs: Vec<String> = q.iter().map(|v| format!("{v:>6.3}")).collect();
            match hit {
                None => {
                    let _ = writeln!(s, "      [{}] free", qs.join(", "));
                }
                Some(pair) => {
                    let _ = writeln!(s, "      [{}] {}", qs.join(", "), pair);
                }
            }
        }
    }
    let markers: Vec<String> = report
        .marker_pixels
        .iter()
        .map(|p| {
            p.map_or("behind the camera".to_string(), |p| {
                format!("({:.0}, {:.0})", p.x, p.y)
            })
        })
        .collect();
    let _ = writeln!(
        s,
        "markers seen from the ICP at pixels {}",
        markers.join(" ")
    );
    if !report.wall_probes.is_empty() {
        let _ = writeln!(
            s,
            "gripper near the table walls (TCP distance to the wall: fits?):"
        );
        for wall in ["y_max", "x_max"] {
            let cells: Vec<String> = report
                .wall_probes
                .iter()
                .filter(|w| w.wall == wall)
                .map(|w| {
                    format!(
                        "{:.0} mm {}",
                        w.distance_mm,
                        if w.collision.is_none() { "yes" } else { "no" }
                    )
                })
                .collect();
            let _ = writeln!(s, "  wall {wall}: {}", cells.join(", "));
        }
    }
    if report.problems.is_empty() {
        let _ = writeln!(s, "self-checks: all passed");
    } else {
        let _ = writeln!(s, "self-checks: {} failed", report.problems.len());
        for p in &report.problems {
            let _ = writeln!(s, "  - {p}");
        }
    }
    s
}
