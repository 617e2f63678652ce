//! Triangle meshes of parts, grippers and cell fixtures: loading (STL, OBJ), checks, mass
//! properties and convex hulls.
//!
//! Everything is in metres and f64. Mesh files carry no unit, so loading takes a scale
//! (`0.001` for mm, `0.0254` for inches). Mesh files come from users, so every function here
//! returns a [`GeometryError`] naming the file and the fault instead of panicking, whatever
//! the bytes.
//!
//! Why the pieces exist:
//! - [`mass_properties`] gives the centre of gravity and inertia that decide which resting
//!   poses are stable and what the robot's payload is;
//! - [`convex_hull`] gives the facets a part can rest on and a cheap collision proxy;
//! - [`TriMesh::is_closed`] guards both: on an open or inconsistently wound surface the
//!   volume integrals are meaningless.
//!
//! ```
//! use pickcell::geometry::{load_mesh, mass_properties};
//! let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/parts/featuretype.STL");
//! let mesh = load_mesh(&path, 0.0254).unwrap(); // the file is in inches
//! let mp = mass_properties(&mesh, 2700.0).unwrap(); // aluminium
//! assert!(mp.mass_kg > 0.5 && mp.mass_kg < 2.0);
//! assert_eq!(mesh.convex_hull().unwrap().coplanar_facets(1e-6).len(), 11);
//! ```

mod error;
mod hull;
pub mod hull2d;
mod mass;
pub mod mat4;
mod mesh;
mod obj;
mod quickhull;
mod stable;
mod stl;
mod weld;

pub use error::GeometryError;
pub use hull::{ConvexHull, HULL_TOLERANCE_REL, convex_hull};
pub use mass::{MassProperties, mass_properties};
pub use mesh::{
    LoadReport, MeshFormat, NO_NEIGHBOUR, TriMesh, load_mesh, parse_mesh, parse_mesh_with_report,
};
pub use stable::{StablePose, StablePoseParams, stable_poses};
pub use weld::WELD_TOLERANCE_REL;
