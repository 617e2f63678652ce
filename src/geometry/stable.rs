//! Stable resting poses of a rigid part on a horizontal table (paper section 5.1).
//!
//! A part dropped on the vibrating table comes to rest on its convex hull, so only the hull
//! matters (holes and pockets do not). The steps, and why each exists:
//! 1. **Convex hull** of the mesh and the CoG strictly inside it (a CoG outside the hull is a
//!    wrong density or unit and is an error: no pose would be stable).
//! 2. **Toppling graph over hull triangles** (quasi-static, as trimesh's
//!    `compute_stable_poses`): each triangle's landing probability is the solid angle it
//!    subtends from the CoG over 4 pi; a triangle whose CoG projection falls outside rolls to
//!    its neighbour across the edge the projection is beyond, until a stable triangle is
//!    reached. Working on triangles, not on merged facets, keeps the graph exact (a facet
//!    merged by a tolerance has no single plane) and comparable with trimesh.
//! 3. **Merge sinks into poses**: stable triangles on one planar facet, and sinks whose basins
//!    touch and whose normals lie within `normal_tolerance_rad` (or between which the CoG
//!    rises by no more than `min_margin_m`), are one pose. Without this a finely tessellated
//!    round feature (the ring terminal's 64-gon rim, a cylinder's side) breaks into dozens of
//!    "poses" with sub-millimetre margins that no camera or gripper can tell apart.
//! 4. **Validate by perturbation**: tilt each pose by `perturbation_rad` in 8 directions; the
//!    ray from the CoG in the tilted down direction lands on a hull triangle whose toppling
//!    path must lead back to the pose. A pose that fails, or whose margin is below
//!    `min_margin_m`, is a numerical artefact or so marginal that vibration shakes it out; it
//!    is dropped and its probability goes where its tilts drain, so the kept probabilities
//!    still sum to 1.
//! 5. **Transform**: trimesh's canonical one (`pose_from_normal`), so transforms compare
//!    entry for entry with the reference.

mod group;
mod topple;

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::{ConvexHull, GeometryError, TriMesh, convex_hull};

/// Tolerances of [`stable_poses`]. Lengths in metres, angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StablePoseParams {
    /// Sinks whose normals differ by at most this (chained over touching basins) are one pose.
    /// 2.5 degrees: the sinks along the ring terminal's 64-gon rim lie 1.5-1.95 degrees apart
    /// (at 1.5 degrees its "upside down" pose splits into a mirror pair), while distinct flat
    /// faces of the three reference parts are at least 6 degrees apart. Planar facets (for
    /// areas and margins) are found with a fixed 1e-6 rad instead, so a box's margin is exact.
    pub normal_tolerance_rad: f64,
    /// Poses whose CoG projection lies closer than this to the support polygon's edge are
    /// dropped (vibration shakes a part out of them); also the CoG rise below which adjacent
    /// stable facets are one pose. A negative value (the default) means 1e-3 times the hull's
    /// bounding-box diagonal, which depends on the mesh and so cannot be a fixed default.
    pub min_margin_m: f64,
    /// Tilt of the perturbation test. 1 degree: well above rounding, well below any real
    /// pose's basin.
    pub perturbation_rad: f64,
}

impl Default for StablePoseParams {
    fn default() -> Self {
        StablePoseParams {
            normal_tolerance_rad: 2.5f64.to_radians(),
            min_margin_m: -1.0,
            perturbation_rad: 1f64.to_radians(),
        }
    }
}

/// One resting pose of a part on the table.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StablePose {
    /// Part frame -> table frame: z up, resting facet on z = 0, yaw canonical as trimesh's
    /// `compute_stable_poses` (rows of the rotation: x = normalised (-z_y, z_x, 0), y = z x x,
    /// z = -down normal; translation (0, 0, -lowest hull z)).
    pub t_table_part: Isometry3<f64>,
    /// Outward unit normal, part frame, of the resting facet (maps to -z).
    pub down_normal_part: Vector3<f64>,
    /// Distance from the CoG's projection to the edge of the support polygon, metres.
    pub margin_m: f64,
    /// Height of the CoG above the table, metres.
    pub cog_height_m: f64,
    /// Quasi-static probability of coming to rest in this pose from a random drop.
    pub probability: f64,
    /// Area of the hull facets the pose rests on (all merged facets), m^2.
    pub facet_area_m2: f64,
}

/// The stable resting poses of `mesh` with centre of gravity `cog`, most probable first.
///
/// Probabilities sum to 1 (within 1e-9) over the poses returned. Errors, never panics, for a
/// mesh whose hull has no volume, a non-finite CoG, a CoG not strictly inside the hull, and
/// out-of-range parameters.
///
/// ```
/// use pickcell::geometry::{StablePoseParams, TriMesh, stable_poses};
/// use nalgebra::Point3;
/// // A 10 x 20 x 30 mm box: 6 poses; the most likely is resting on the 20 x 30 face.
/// let v = (0..8)
///     .map(|i| Point3::new(0.01 * (i & 1) as f64, 0.02 * (i >> 1 & 1) as f64, 0.03 * (i >> 2) as f64))
///     .collect();
/// let mesh = TriMesh { vertices: v, triangles: vec![] };
/// let poses = stable_poses(&mesh, &Point3::new(0.005, 0.01, 0.015), &StablePoseParams::default()).unwrap();
/// assert_eq!(poses.len(), 6);
/// assert!((poses[0].down_normal_part.x.abs() - 1.0).abs() < 1e-12);
/// assert!((poses[0].margin_m - 0.01).abs() < 1e-12); // half the 20 mm side
/// ```
///
/// A mesh with triangles contributes only the vertices they use; a mesh without triangles
/// (as above) is taken as a point cloud.
pub fn stable_poses(
    mesh: &TriMesh,
    cog: &Point3<f64>,
    params: &StablePoseParams,
) -> Result<Vec<StablePose>, GeometryError> {
    let points = used_points(mesh)?;
    if !cog.coords.iter().all(|c| c.is_finite()) {
        return Err(GeometryError::NonFiniteCog);
    }
    let hull = convex_hull(&points)?;
    let (lo, hi) = bounds(&hull.vertices);
    let diag = (hi - lo).norm();
    let p = resolve_params(params, diag)?;
    let g = topple::build(&hull, cog);
    let outside = g.heights.iter().copied().fold(f64::INFINITY, f64::min);
    if outside.is_nan() || outside <= 1e-9 * diag {
        return Err(GeometryError::CogOutsideHull {
            distance_m: -outside,
        });
    }
    let total: f64 = g.solid_angles.iter().sum();
    if !(total.is_finite() && (total / (4.0 * std::f64::consts::PI) - 1.0).abs() < 1e-6) {
        return Err(GeometryError::CogOutsideHull { distance_m: 0.0 });
    }
    let facets = hull.coplanar_facets(1e-6);
    let mut facet_of = vec![0; hull.triangles.len()];
    for (k, f) in facets.iter().enumerate() {
        for &t in f {
            if let Some(slot) = facet_of.get_mut(t) {
                *slot = k;
            }
        }
    }
    let groups = group::group_sinks(
        &hull,
        &g,
        &facet_of,
        cog,
        p.normal_tolerance_rad,
        p.min_margin_m,
    );
    let margins: Vec<f64> = groups
        .iter()
        .map(|gr| {
            group::support_margin(
                &hull,
                &g,
                &facets,
                &facet_of,
                gr,
                cog,
                p.normal_tolerance_rad,
            )
        })
        .collect();
    let probs = validate(&g, &groups, &margins, &p);
    let mut poses = Vec::new();
    for (k, gr) in groups.iter().enumerate() {
        let Some(prob) = probs[k] else { continue };
        let n = g.normals[gr.rep];
        let mut fs: Vec<usize> = gr.sinks.iter().map(|&s| facet_of[s]).collect();
        fs.sort_unstable();
        fs.dedup();
        let area = fs
            .iter()
            .flat_map(|&f| facets[f].iter())
            .map(|&t| triangle_area(&hull, t, cog))
            .sum();
        poses.push(StablePose {
            t_table_part: pose_from_normal(&n, &hull),
            down_normal_part: n,
            margin_m: margins[k],
            cog_height_m: g.heights[gr.rep],
            probability: prob / total,
            facet_area_m2: area,
        });
    }
    poses.sort_by(|a, b| b.probability.total_cmp(&a.probability));
    Ok(poses)
}

/// Step 4: returns each group's final solid angle, `None` for groups dropped.
///
/// Groups are checked repeatedly; each round drops the least probable failing group, so a
/// cluster of marginal sinks collapses into its most robust member rather than all at once.
/// A dropped group's solid angle is shared among the groups its leaving tilts reach (tilts
/// are doubled until one leaves, for a group that fails on margin alone).
fn validate(
    g: &topple::ToppleGraph,
    groups: &[group::Group],
    margins: &[f64],
    p: &StablePoseParams,
) -> Vec<Option<f64>> {
    let m = groups.len();
    let mut group_of_sink = vec![usize::MAX; g.sink.len()];
    for (k, gr) in groups.iter().enumerate() {
        for &s in &gr.sinks {
            group_of_sink[s] = k;
        }
    }
    // redirect[k]: where a dropped group's probability goes (over groups alive at its drop).
    let mut redirect: Vec<Option<Vec<(usize, f64)>>> = vec![None; m];
    let mut order = Vec::new();
    loop {
        let alive: Vec<usize> = (0..m).filter(|&k| redirect[k].is_none()).collect();
        if alive.len() <= 1 {
            break;
        }
        let mut worst: Option<(usize, Vec<(usize, f64)>)> = None;
        for &k in &alive {
            if worst
                .as_ref()
                .is_some_and(|(w, _)| groups[*w].solid_angle <= groups[k].solid_angle)
            {
                continue;
            }
            let mut angle = p.perturbation_rad;
            let mut leave = tilt_outcomes(g, &groups[k], k, angle, &group_of_sink, &redirect);
            if leave.is_empty() && margins[k] >= p.min_margin_m {
                continue;
            }
            while leave.is_empty() && angle < 1.0 {
                angle *= 2.0;
                leave = tilt_outcomes(g, &groups[k], k, angle, &group_of_sink, &redirect);
            }
            if !leave.is_empty() {
                worst = Some((k, leave));
            }
        }
        let Some((k, leave)) = worst else { break };
        redirect[k] = Some(leave);
        order.push(k);
    }
    let mut mass: Vec<f64> = groups.iter().map(|gr| gr.solid_angle).collect();
    for &k in &order {
        let give = std::mem::take(&mut mass[k]);
        for &(j, w) in redirect[k].as_deref().unwrap_or(&[]) {
            mass[j] += give * w;
        }
    }
    (0..m)
        .map(|k| redirect[k].is_none().then_some(mass[k]))
        .collect()
}

/// The normalised distribution over other alive groups reached by the 8 tilts of group `k`
/// that do not come back (empty: all come back).
fn tilt_outcomes(
    g: &topple::ToppleGraph,
    gr: &group::Group,
    k: usize,
    angle: f64,
    group_of_sink: &[usize],
    redirect: &[Option<Vec<(usize, f64)>>],
) -> Vec<(usize, f64)> {
    let n = g.normals[gr.rep];
    let (u, w) = group::plane_basis(&n);
    let mut out: Vec<(usize, f64)> = Vec::new();
    for i in 0..8 {
        let phi = i as f64 * std::f64::consts::FRAC_PI_4;
        let d = n * angle.cos() + (u * phi.cos() + w * phi.sin()) * angle.sin();
        let Some(t) = g.pierced(&d) else { continue };
        let mut dist = vec![(group_of_sink[g.sink[t]], 1.0)];
        // Resolve through groups already dropped (each points only at groups alive then).
        for _ in 0..=redirect.len() {
            if dist
                .iter()
                .all(|&(j, _)| j >= redirect.len() || redirect[j].is_none())
            {
                break;
            }
            dist = dist
                .into_iter()
                .flat_map(|(j, wt)| match redirect.get(j).and_then(|r| r.as_ref()) {
                    Some(r) => r.iter().map(|&(jj, ww)| (jj, wt * ww)).collect::<Vec<_>>(),
                    None => vec![(j, wt)],
                })
                .collect();
        }
        for (j, wt) in dist {
            if j != k && j < redirect.len() {
                out.push((j, wt / 8.0));
            }
        }
    }
    let sum: f64 = out.iter().map(|x| x.1).sum();
    if sum > 0.0 {
        for x in &mut out {
            x.1 /= sum;
        }
    }
    out
}

/// trimesh's canonical transform for down-normal `n` (part frame), so that our transforms
/// compare with `compute_stable_poses` entry for entry.
fn pose_from_normal(n: &Vector3<f64>, hull: &ConvexHull) -> Isometry3<f64> {
    let z = -n;
    let x = Vector3::new(-z.y, z.x, 0.0);
    let x = if x.norm() < 1e-12 {
        Vector3::x()
    } else {
        x.normalize()
    };
    let y = z.cross(&x).normalize();
    let r = Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    let zmin = hull
        .vertices
        .iter()
        .map(|v| (rot * v).z)
        .fold(f64::INFINITY, f64::min);
    Isometry3::from_parts(Translation3::new(0.0, 0.0, -zmin), rot)
}

fn triangle_area(hull: &ConvexHull, t: usize, fallback: &Point3<f64>) -> f64 {
    let [a, b, c] = hull.triangles[t].map(|i| group::vertex(hull, i, fallback));
    0.5 * (b - a).cross(&(c - a)).norm()
}

fn used_points(mesh: &TriMesh) -> Result<Vec<Point3<f64>>, GeometryError> {
    if mesh.triangles.is_empty() {
        return Ok(mesh.vertices.clone());
    }
    let mut used = vec![false; mesh.vertices.len()];
    for (triangle, t) in mesh.triangles.iter().enumerate() {
        for &index in t {
            match used.get_mut(index as usize) {
                Some(u) => *u = true,
                None => {
                    return Err(GeometryError::InvalidIndex {
                        triangle,
                        index,
                        vertex_count: mesh.vertices.len(),
                    });
                }
            }
        }
    }
    Ok(mesh
        .vertices
        .iter()
        .zip(used)
        .filter_map(|(v, u)| u.then_some(*v))
        .collect())
}

fn bounds(points: &[Point3<f64>]) -> (Point3<f64>, Point3<f64>) {
    let mut lo = Point3::from(Vector3::repeat(f64::INFINITY));
    let mut hi = Point3::from(Vector3::repeat(f64::NEG_INFINITY));
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

fn resolve_params(p: &StablePoseParams, diag: f64) -> Result<StablePoseParams, GeometryError> {
    let ok_angle = |a: f64| a.is_finite() && a > 0.0 && a < std::f64::consts::FRAC_PI_4;
    if !ok_angle(p.normal_tolerance_rad) || !ok_angle(p.perturbation_rad) || p.min_margin_m.is_nan()
    {
        return Err(GeometryError::InvalidStableParams {
            reason: format!("angles must be in (0, pi/4) rad and min_margin_m a number, got {p:?}"),
        });
    }
    let min_margin_m = if p.min_margin_m < 0.0 {
        1e-3 * diag
    } else {
        p.min_margin_m
    };
    Ok(StablePoseParams { min_margin_m, ..*p })
}
