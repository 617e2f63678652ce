//! Checks on the values of a cell file that need no other file: finite numbers, positive sizes,
//! units that look right, consistent markers and grasps. Every problem is collected (not only
//! the first), each with the dotted key it is about, so one run shows everything to fix.

use std::collections::BTreeSet;

use super::error::Problem;
use super::schema::{BoxSpec, CellFile, PoseSpec, ReferenceDbSpec};

/// Revolute limits beyond this are almost certainly degrees typed into a `_rad` key.
const MAX_PLAUSIBLE_JOINT_RAD: f64 = 4.0 * std::f64::consts::PI;
/// Anything in the cell lies within this distance of the robot base.
const MAX_PLAUSIBLE_CELL_M: f64 = 10.0;
/// The most reference-database entries (positions x yaws) one stable pose may have: at
/// about 1.1 KB and 0.7 ms of CPU each for the ring terminal, 200 000 entries are 220 MB and
/// 2.5 CPU minutes per pose, far finer than the resolution study finds useful (see
/// `vision::reference`).
pub const MAX_REFERENCE_ENTRIES_PER_POSE: usize = 200_000;

struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    fn fail(&mut self, key: impl Into<String>, reason: impl Into<String>) {
        self.problems.push(Problem {
            key: key.into(),
            reason: reason.into(),
        });
    }

    /// A finite number; returns whether it was.
    fn finite(&mut self, key: &str, v: f64) -> bool {
        if v.is_finite() {
            true
        } else {
            self.fail(key, format!("{v} is not a finite number"));
            false
        }
    }

    fn pose(&mut self, key: &str, pose: &PoseSpec) {
        for (i, v) in pose.xyz_m.iter().enumerate() {
            let k = format!("{key}.xyz_m[{i}]");
            if self.finite(&k, *v) && v.abs() > MAX_PLAUSIBLE_CELL_M {
                self.fail(
                    k,
                    format!("{v} m is outside any cell (did you give millimetres?)"),
                );
            }
        }
        for (i, v) in pose.rpy_deg.iter().enumerate() {
            self.finite(&format!("{key}.rpy_deg[{i}]"), *v);
        }
    }

    /// A strictly positive length in millimetres. `min_mm` is the smallest plausible value:
    /// below it the number was probably written in metres.
    fn length_mm(&mut self, key: &str, v: f64, min_mm: f64) {
        if !self.finite(key, v) {
            return;
        }
        if v <= 0.0 {
            self.fail(key, format!("{v} mm must be > 0"));
        } else if v < min_mm {
            self.fail(
                key,
                format!("{v} mm is implausibly small (did you give metres?)"),
            );
        }
    }

    fn size_mm(&mut self, key: &str, size: &[f64]) {
        for (i, v) in size.iter().enumerate() {
            self.length_mm(&format!("{key}[{i}]"), *v, 0.1);
        }
        if size.iter().all(|v| *v > 0.0 && *v < 2.0) {
            self.fail(
                key,
                format!(
                    "{size:?} mm is smaller than 2 mm in every direction (did you give metres?)"
                ),
            );
        }
    }

    fn boxes(&mut self, key: &str, boxes: &[BoxSpec], names: &mut BTreeSet<String>) {
        for (i, b) in boxes.iter().enumerate() {
            let k = format!("{key}[{i}]");
            self.named_box(&k, b, names);
        }
    }

    fn named_box(&mut self, key: &str, b: &BoxSpec, names: &mut BTreeSet<String>) {
        if b.name.trim().is_empty() {
            self.fail(format!("{key}.name"), "must not be empty");
        } else if !names.insert(b.name.clone()) {
            self.fail(
                format!("{key}.name"),
                format!(
                    "`{}` is used by another obstacle: names must be unique",
                    b.name
                ),
            );
        }
        self.pose(&format!("{key}.pose"), &b.pose);
        self.size_mm(&format!("{key}.size_mm"), &b.size_mm);
    }
}

/// Every problem found in `cell`; empty when the values are usable.
pub fn check_values(cell: &CellFile) -> Vec<Problem> {
    let mut c = Checker {
        problems: Vec::new(),
    };
    check_robot(&mut c, cell);
    check_gripper(&mut c, cell);
    check_camera(&mut c, cell);
    check_light_table(&mut c, cell);

    let mut names = BTreeSet::new();
    c.named_box("worktable", &cell.worktable, &mut names);
    c.named_box("obstacle_wall", &cell.obstacle_wall, &mut names);
    c.boxes("obstacles", &cell.obstacles, &mut names);
    c.pose("press.pose", &cell.press.pose);
    c.boxes("press.body", &cell.press.body, &mut names);
    c.pose("press.fixture_pose", &cell.press.fixture_pose);
    c.boxes("press.fixture", &cell.press.fixture, &mut names);
    c.pose("press.placing_pose", &cell.press.placing_pose);
    if cell.press.fixture.is_empty() {
        c.fail("press.fixture", "needs at least one block");
    }
    for reserved in ["light_table", "gripper", "camera", "part"] {
        if names.iter().any(|n| n.starts_with(reserved)) {
            c.fail(
                "obstacles",
                format!("obstacle names must not start with `{reserved}` (reserved)"),
            );
        }
    }

    check_part(&mut c, cell);
    check_grasps(&mut c, cell);
    check_reference_db(&mut c, cell);
    check_planning(&mut c, cell);
    c.pose("image_capture_pose", &cell.image_capture_pose);

    let s = cell.safety_distance_mm;
    if c.finite("safety_distance_mm", s) {
        if !(0.0..=100.0).contains(&s) {
            c.fail("safety_distance_mm", format!("{s} mm must lie in [0, 100]"));
        } else if s > 0.0 && s < 0.1 {
            c.fail(
                "safety_distance_mm",
                format!("{s} mm is implausibly small (did you give metres?)"),
            );
        }
    }
    let cc = cell.contact_clearance_mm;
    if c.finite("contact_clearance_mm", cc) && !(0.0..=s.max(0.0)).contains(&cc) {
        c.fail(
            "contact_clearance_mm",
            format!("{cc} mm must lie in [0, safety_distance_mm]"),
        );
    }
    c.problems
}

fn check_robot(c: &mut Checker, cell: &CellFile) {
    let r = &cell.robot;
    if r.urdf.trim().is_empty() {
        c.fail("robot.urdf", "must name a URDF file");
    }
    speed_and_acceleration(c, "robot", r.vmax_rad_s, r.amax_rad_s2);
    for (name, j) in &r.joints {
        let key = format!("robot.joints.{name}");
        for (field, v) in [("lower_rad", j.lower_rad), ("upper_rad", j.upper_rad)] {
            if let Some(v) = v {
                let k = format!("{key}.{field}");
                if c.finite(&k, v) && v.abs() > MAX_PLAUSIBLE_JOINT_RAD {
                    c.fail(
                        k,
                        format!("{v} rad is more than two turns (did you give degrees?)"),
                    );
                }
            }
        }
        if let (Some(lo), Some(hi)) = (j.lower_rad, j.upper_rad)
            && lo >= hi
        {
            c.fail(
                key.clone(),
                format!("lower_rad {lo} must be below upper_rad {hi}"),
            );
        }
        speed_and_acceleration(
            c,
            &key,
            j.vmax_rad_s.unwrap_or(1.0),
            j.amax_rad_s2.unwrap_or(1.0),
        );
    }
}

fn speed_and_acceleration(c: &mut Checker, key: &str, vmax: f64, amax: f64) {
    let kv = format!("{key}.vmax_rad_s");
    if c.finite(&kv, vmax) {
        if vmax <= 0.0 {
            c.fail(kv, format!("{vmax} rad/s must be > 0"));
        } else if vmax > 10.0 {
            c.fail(
                kv,
                format!("{vmax} rad/s is beyond any arm (did you give degrees/s?)"),
            );
        }
    }
    let ka = format!("{key}.amax_rad_s2");
    if c.finite(&ka, amax) {
        if amax <= 0.0 {
            c.fail(ka, format!("{amax} rad/s^2 must be > 0"));
        } else if amax > 100.0 {
            c.fail(
                ka,
                format!("{amax} rad/s^2 is beyond any arm (did you give degrees/s^2?)"),
            );
        }
    }
}

fn check_gripper(c: &mut Checker, cell: &CellFile) {
    let g = &cell.gripper;
    c.pose("gripper.mount", &g.mount);
    c.pose("gripper.tcp", &g.tcp);
    c.length_mm("gripper.pad_thickness_mm", g.pad_thickness_mm, 0.1);
    c.length_mm("gripper.travel_opening_mm", g.travel_opening_mm, 0.5);
    if g.pad_links[0] == g.pad_links[1] {
        c.fail("gripper.pad_links", "must name two different links");
    }
}

fn check_camera(c: &mut Checker, cell: &CellFile) {
    let cam = &cell.camera;
    for (key, v) in [
        ("camera.width_px", cam.width_px),
        ("camera.height_px", cam.height_px),
    ] {
        if v == 0 || v > 32768 {
            c.fail(key, format!("{v} px must lie in [1, 32768]"));
        }
    }
    let k = cam.k_px;
    for (i, v) in k.iter().enumerate() {
        c.finite(&format!("camera.k_px[{i}]"), *v);
    }
    if k[0] <= 0.0 || k[4] <= 0.0 {
        c.fail("camera.k_px", "fx (k_px[0]) and fy (k_px[4]) must be > 0");
    }
    if k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0 {
        c.fail(
            "camera.k_px",
            "must have the CameraInfo layout [fx, s, cx, 0, fy, cy, 0, 0, 1]",
        );
    }
    if !(0.0..=f64::from(cam.width_px)).contains(&k[2])
        || !(0.0..=f64::from(cam.height_px)).contains(&k[5])
    {
        c.fail(
            "camera.k_px",
            "the principal point (cx, cy) must lie inside the image",
        );
    }
    if cam.distortion_model != "plumb_bob" {
        c.fail(
            "camera.distortion_model",
            format!(
                "`{}` is not supported (only plumb_bob)",
                cam.distortion_model
            ),
        );
    }
    for (i, v) in cam.d.iter().enumerate() {
        c.finite(&format!("camera.d[{i}]"), *v);
    }
    c.pose("camera.mount", &cam.mount);
    c.pose("camera.body_centre", &cam.body_centre);
    c.size_mm("camera.body_size_mm", &cam.body_size_mm);
}

fn check_light_table(c: &mut Checker, cell: &CellFile) {
    let t = &cell.light_table;
    c.pose("light_table.pose", &t.pose);
    c.size_mm("light_table.inner_size_mm", &t.inner_size_mm);
    c.length_mm("light_table.wall_height_mm", t.wall_height_mm, 1.0);
    c.length_mm("light_table.wall_thickness_mm", t.wall_thickness_mm, 0.5);
    c.length_mm("light_table.body_height_mm", t.body_height_mm, 1.0);
    c.length_mm("light_table.marker_diameter_mm", t.marker_diameter_mm, 0.5);
    let half = [t.inner_size_mm[0] / 2.0, t.inner_size_mm[1] / 2.0];
    let r = t.marker_diameter_mm / 2.0;
    for (i, m) in t.markers_mm.iter().enumerate() {
        let key = format!("light_table.markers_mm[{i}]");
        if !(c.finite(&key, m[0]) && c.finite(&key, m[1])) {
            continue;
        }
        if m[0].abs() + r > half[0] || m[1].abs() + r > half[1] {
            c.fail(
                key.clone(),
                format!("marker at {m:?} mm does not lie inside the {half:?} mm half-size surface"),
            );
        }
        for (j, n) in t.markers_mm.iter().enumerate().skip(i + 1) {
            if ((m[0] - n[0]).powi(2) + (m[1] - n[1]).powi(2)).sqrt() < 2.0 * r {
                c.fail(key.clone(), format!("overlaps marker {j}"));
            }
        }
    }
}

fn check_part(c: &mut Checker, cell: &CellFile) {
    let p = &cell.part;
    if p.mesh.trim().is_empty() {
        c.fail("part.mesh", "must name a mesh file");
    }
    if c.finite("part.mesh_scale_to_m", p.mesh_scale_to_m) && p.mesh_scale_to_m <= 0.0 {
        c.fail(
            "part.mesh_scale_to_m",
            "must be > 0 (0.001 for a mesh in mm)",
        );
    }
    match (p.density_kg_m3, p.mass_kg) {
        (Some(_), Some(_)) => c.fail("part", "give density_kg_m3 or mass_kg, not both"),
        (None, None) => c.fail("part", "give density_kg_m3 or mass_kg"),
        (Some(d), None) => {
            if c.finite("part.density_kg_m3", d) && !(1.0..=25_000.0).contains(&d) {
                c.fail(
                    "part.density_kg_m3",
                    format!("{d} kg/m^3 is no solid material (copper is 8960)"),
                );
            }
        }
        (None, Some(m)) => {
            if c.finite("part.mass_kg", m) && !(m > 0.0 && m < 20.0) {
                c.fail("part.mass_kg", format!("{m} kg must lie in (0, 20)"));
            }
        }
    }
}

fn check_grasps(c: &mut Checker, cell: &CellFile) {
    let mut names = BTreeSet::new();
    for (i, g) in cell.grasps.iter().enumerate() {
        let key = format!("grasps[{i}]");
        if !names.insert(g.name.clone()) {
            c.fail(format!("{key}.name"), format!("`{}` is used twice", g.name));
        }
        let n = g.rest_normal_part;
        let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if !norm.is_finite() || norm < 1e-6 {
            c.fail(
                format!("{key}.rest_normal_part"),
                "must be a non-zero vector",
            );
        }
        c.pose(&format!("{key}.t_part_tcp"), &g.t_part_tcp);
        c.length_mm(&format!("{key}.grasp_opening_mm"), g.grasp_opening_mm, 0.1);
        c.length_mm(
            &format!("{key}.pregrasp_opening_mm"),
            g.pregrasp_opening_mm,
            0.1,
        );
        if g.grasp_opening_mm > g.pregrasp_opening_mm {
            c.fail(
                format!("{key}.grasp_opening_mm"),
                "must not exceed pregrasp_opening_mm (the fingers close on the part)",
            );
        }
        for (field, v) in [
            ("pick_retreat_mm", g.pick_retreat_mm),
            ("place_retreat_mm", g.place_retreat_mm),
        ] {
            for (j, x) in v.iter().enumerate() {
                c.finite(&format!("{key}.{field}[{j}]"), *x);
            }
            let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if len > 0.0 && len < 1.0 {
                c.fail(
                    format!("{key}.{field}"),
                    format!("{len:.4} mm is implausibly short (did you give metres?)"),
                );
            }
        }
    }
}

/// The reference grid on a table of `inner_size_mm`: positions along x, along y, and yaws per
/// turn. Positions are centred on the table, `position_step_mm` apart, and keep
/// `wall_margin_mm` from the walls; yaws are `360 / n` degrees apart with the smallest `n`
/// that makes the step no coarser than `yaw_step_deg`. `None` when the values make no grid
/// (non-finite, not positive, no room inside the margin).
pub fn reference_grid_counts(
    spec: &ReferenceDbSpec,
    inner_size_mm: [f64; 2],
) -> Option<[usize; 3]> {
    let (step, yaw) = (spec.position_step_mm, spec.yaw_step_deg);
    if !(step.is_finite() && step > 0.0 && yaw.is_finite() && yaw > 0.0) {
        return None;
    }
    let along = |size: f64| {
        let usable = size - 2.0 * spec.wall_margin_mm;
        // 1e-9: a step that divides the usable length exactly gives both ends
        (usable.is_finite() && usable >= 0.0).then(|| (usable / step + 1e-9).floor() + 1.0)
    };
    let (nx, ny) = (along(inner_size_mm[0])?, along(inner_size_mm[1])?);
    let nyaw = (360.0 / yaw - 1e-9).ceil().max(1.0);
    // as f64 first: a tiny step must not overflow the product
    let limit = 1e12;
    (nx * ny * nyaw <= limit).then_some([nx as usize, ny as usize, nyaw as usize])
}

fn check_reference_db(c: &mut Checker, cell: &CellFile) {
    let r = &cell.reference_db;
    c.length_mm("reference_db.position_step_mm", r.position_step_mm, 0.1);
    let y = r.yaw_step_deg;
    if c.finite("reference_db.yaw_step_deg", y) && !(y > 0.0 && y <= 90.0) {
        c.fail(
            "reference_db.yaw_step_deg",
            format!("{y} deg must lie in (0, 90]"),
        );
    } else if y > 0.0 && y < 0.01 {
        c.fail(
            "reference_db.yaw_step_deg",
            format!("{y} deg is implausibly small (did you give radians?)"),
        );
    }
    let m = r.wall_margin_mm;
    if c.finite("reference_db.wall_margin_mm", m) && m < 0.0 {
        c.fail(
            "reference_db.wall_margin_mm",
            format!("{m} mm must be >= 0"),
        );
    }
    let inner = cell.light_table.inner_size_mm;
    if m >= 0.0 && inner.iter().all(|v| v.is_finite()) && 2.0 * m >= inner[0].min(inner[1]) {
        c.fail(
            "reference_db.wall_margin_mm",
            format!("{m} mm on each side leaves no room on the {inner:?} mm table"),
        );
    }
    c.length_mm(
        "reference_db.feature_resolution_mm",
        r.feature_resolution_mm,
        0.001,
    );
    if r.feature_resolution_mm > 1.0 {
        c.fail(
            "reference_db.feature_resolution_mm",
            format!(
                "{} mm is too coarse to measure holes and axes (at most 1 mm)",
                r.feature_resolution_mm
            ),
        );
    }
    for (key, v) in [
        ("reference_db.lookup_box_slack_px", r.lookup_box_slack_px),
        (
            "reference_db.lookup_centre_slack_px",
            r.lookup_centre_slack_px,
        ),
    ] {
        if c.finite(key, v) && v < 0.0 {
            c.fail(key, format!("{v} px must be >= 0"));
        }
    }
    if c.problems.iter().any(|p| p.key.starts_with("reference_db")) {
        return;
    }
    match reference_grid_counts(r, inner) {
        Some([nx, ny, nyaw]) if nx * ny * nyaw <= MAX_REFERENCE_ENTRIES_PER_POSE => {}
        Some([nx, ny, nyaw]) => c.fail(
            "reference_db",
            format!(
                "{nx} x {ny} positions x {nyaw} yaws = {} entries per stable pose, more than \
                 {MAX_REFERENCE_ENTRIES_PER_POSE}: make position_step_mm or yaw_step_deg coarser",
                nx * ny * nyaw
            ),
        ),
        None => c.fail(
            "reference_db",
            "position_step_mm, yaw_step_deg and wall_margin_mm make no grid",
        ),
    }
}

fn check_planning(c: &mut Checker, cell: &CellFile) {
    let p = &cell.planning;
    if p.roadmap_nodes > 200_000 {
        c.fail(
            "planning.roadmap_nodes",
            format!("{} nodes: at most 200000 are supported", p.roadmap_nodes),
        );
    }
    if !(1..=50).contains(&p.roadmap_neighbours) {
        c.fail(
            "planning.roadmap_neighbours",
            format!("{} must lie in 1..=50", p.roadmap_neighbours),
        );
    }
    if p.precomputed_grid.iter().product::<usize>() > 10_000 {
        c.fail(
            "planning.precomputed_grid",
            format!("{:?} makes more than 10000 cases", p.precomputed_grid),
        );
    }
    let m = p.precomputed_wall_margin_mm;
    if c.finite("planning.precomputed_wall_margin_mm", m) && m < 0.0 {
        c.fail(
            "planning.precomputed_wall_margin_mm",
            format!("{m} mm must be >= 0"),
        );
    }
    let inner = cell.light_table.inner_size_mm;
    if m >= 0.0 && inner.iter().all(|v| v.is_finite()) && 2.0 * m >= inner[0].min(inner[1]) {
        c.fail(
            "planning.precomputed_wall_margin_mm",
            format!("{m} mm on each side leaves no room on the {inner:?} mm table"),
        );
    }
}
