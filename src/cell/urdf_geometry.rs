//! Reading a URDF and the collision geometry of its links as point clouds, whose convex hulls
//! become the collision solids.

use std::collections::HashMap;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};

use super::CellError;
use crate::config::{Resources, join_relative};
use crate::geometry::{MeshFormat, parse_mesh};

/// Points per circle when a cylinder, capsule or sphere is turned into a point cloud. The
/// points are pushed out by 1/cos(pi/n) so that their hull contains the round solid.
const ROUND_SEGMENTS: usize = 24;

/// Parses the URDF at `path` (a key of `resources`).
pub fn read_urdf(resources: &dyn Resources, path: &str) -> Result<urdf_rs::Robot, CellError> {
    let bytes = resources.read(path)?;
    let text = std::str::from_utf8(&bytes).map_err(|_| CellError::Urdf {
        file: resources.display(path),
        message: "not UTF-8 text".into(),
    })?;
    // urdf-rs is a serde XML reader; guard against it panicking on hostile input.
    let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(text));
    match parsed {
        Ok(Ok(robot)) => Ok(robot),
        Ok(Err(e)) => Err(CellError::Urdf {
            file: resources.display(path),
            message: e.to_string(),
        }),
        Err(_) => Err(CellError::Urdf {
            file: resources.display(path),
            message: "the URDF reader failed on this file".into(),
        }),
    }
}

fn iso_from_urdf(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(pose.xyz[0], pose.xyz[1], pose.xyz[2]),
        UnitQuaternion::from_euler_angles(pose.rpy[0], pose.rpy[1], pose.rpy[2]),
    )
}

/// For every link with collision geometry, all the points of that geometry in the link's
/// frame (metres). Mesh paths are resolved against `urdf_path`.
pub fn collision_points(
    robot: &urdf_rs::Robot,
    urdf_path: &str,
    resources: &dyn Resources,
) -> Result<HashMap<String, Vec<Point3<f64>>>, CellError> {
    let mut out: HashMap<String, Vec<Point3<f64>>> = HashMap::new();
    let mut mesh_cache: HashMap<String, Vec<Point3<f64>>> = HashMap::new();
    for link in &robot.links {
        for (i, c) in link.collision.iter().enumerate() {
            let key = format!(
                "{}: link {} collision {}",
                resources.display(urdf_path),
                link.name,
                i
            );
            let origin = iso_from_urdf(&c.origin);
            if origin.translation.vector.iter().any(|v| !v.is_finite())
                || c.origin.rpy.iter().any(|v| !v.is_finite())
            {
                return Err(CellError::invalid(key, "non-finite origin"));
            }
            let local = geometry_points(&c.geometry, urdf_path, resources, &mut mesh_cache, &key)?;
            out.entry(link.name.clone())
                .or_default()
                .extend(local.iter().map(|p| origin * p));
        }
    }
    Ok(out)
}

fn geometry_points(
    geometry: &urdf_rs::Geometry,
    urdf_path: &str,
    resources: &dyn Resources,
    cache: &mut HashMap<String, Vec<Point3<f64>>>,
    key: &str,
) -> Result<Vec<Point3<f64>>, CellError> {
    let positive = |v: f64, what: &str| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(CellError::invalid(
                key,
                format!("{what} {v} must be finite and > 0"),
            ))
        }
    };
    Ok(match geometry {
        urdf_rs::Geometry::Box { size } => {
            let h = [
                positive(size[0], "box size")? / 2.0,
                positive(size[1], "box size")? / 2.0,
                positive(size[2], "box size")? / 2.0,
            ];
            (0..8)
                .map(|i| {
                    Point3::new(
                        if i & 1 == 0 { -h[0] } else { h[0] },
                        if i & 2 == 0 { -h[1] } else { h[1] },
                        if i & 4 == 0 { -h[2] } else { h[2] },
                    )
                })
                .collect()
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            let r = positive(*radius, "cylinder radius")?;
            let h = positive(*length, "cylinder length")? / 2.0;
            circle(r)
                .flat_map(|(x, y)| [Point3::new(x, y, -h), Point3::new(x, y, h)])
                .collect()
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            let r = positive(*radius, "capsule radius")?;
            let h = positive(*length, "capsule length")? / 2.0;
            sphere(r)
                .flat_map(|p| {
                    [
                        p + nalgebra::Vector3::z() * h,
                        p - nalgebra::Vector3::z() * h,
                    ]
                })
                .collect()
        }
        urdf_rs::Geometry::Sphere { radius } => {
            sphere(positive(*radius, "sphere radius")?).collect()
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let path = join_relative(
                urdf_path,
                filename.strip_prefix("package://").unwrap_or(filename),
            );
            let s = scale.as_ref().map(|v| v.0).unwrap_or([1.0; 3]);
            for v in s {
                positive(v, "mesh scale")?;
            }
            if !cache.contains_key(&path) {
                let bytes = resources.read(&path)?;
                let format =
                    MeshFormat::from_path(std::path::Path::new(&path)).map_err(|source| {
                        CellError::Geometry {
                            key: key.to_string(),
                            source,
                        }
                    })?;
                let mesh = parse_mesh(&bytes, format, &resources.display(&path), 1.0).map_err(
                    |source| CellError::Geometry {
                        key: key.to_string(),
                        source,
                    },
                )?;
                cache.insert(path.clone(), mesh.vertices);
            }
            cache[&path]
                .iter()
                .map(|p| Point3::new(p.x * s[0], p.y * s[1], p.z * s[2]))
                .collect()
        }
    })
}

fn circle(r: f64) -> impl Iterator<Item = (f64, f64)> {
    let r_out = r / (std::f64::consts::PI / ROUND_SEGMENTS as f64).cos();
    (0..ROUND_SEGMENTS).map(move |i| {
        let a = 2.0 * std::f64::consts::PI * i as f64 / ROUND_SEGMENTS as f64;
        (r_out * a.cos(), r_out * a.sin())
    })
}

fn sphere(r: f64) -> impl Iterator<Item = Point3<f64>> {
    // latitude rings; the outward push covers both the ring and the meridian discretisation
    let rings = ROUND_SEGMENTS / 2;
    let r_out = r / (std::f64::consts::PI / ROUND_SEGMENTS as f64).cos().powi(2);
    (0..=rings).flat_map(move |k| {
        let lat = std::f64::consts::PI * (k as f64 / rings as f64 - 0.5);
        circle(1.0).map(move |(x, y)| {
            Point3::new(
                r_out * lat.cos() * x,
                r_out * lat.cos() * y,
                r_out * lat.sin(),
            )
        })
    })
}
