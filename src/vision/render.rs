//! A renderer of what the camera sees: the backlit table, dark part silhouettes from the
//! parts' full 3D meshes, the four markers and the walls, with perspective and plumb_bob
//! distortion, from any camera pose.
//!
//! **Pixel convention.** Pixel `(u, v)` (column, row) covers `[u, u+1) x [v, v+1)` in the
//! coordinates of [`PinholeCamera::project`], so its centre is `(u + 0.5, v + 0.5)` and a point
//! that projects to `(px, py)` lies in pixel `(floor(px), floor(py))`. A pixel shows what the
//! ray through its centre hits first (exact ray casting, no anti-aliasing).
//!
//! **Method.** [`Renderer::new`] undistorts every pixel centre once into normalised ray
//! coordinates (a LUT, `f32`, about 1e-4 px of error; ~0.5 s for 5 MP). Per frame:
//! - the background: a branch-free, vectorised `f32` pass classifies the rays that surely
//!   see the inner floor or surely miss the walls' box with linear tests in the normalised
//!   plane (no division); the rays near the walls are cast exactly against the wall ring in
//!   `f64`; the markers are then tested only inside the pixel boxes of their projected rims;
//! - every part triangle is transformed to the optical frame, clipped against the plane
//!   `z = NEAR_M` (geometry closer than that to the camera plane is not drawn), bounded in
//!   pixels (corners and edge midpoints through the distortion, padded by 1 px plus twice
//!   the edges' bulge; triangles reaching beyond the field of view where the distortion is
//!   trusted are bounded by a search over 16x16 tiles instead), and each candidate pixel's
//!   ray is tested against it in the normalised plane, where perspective keeps edges
//!   straight. Each hit is kept if nearer than what the pixel shows: the part depth kept
//!   per pixel, or the background's depth recomputed from its label, so the mask gives the
//!   nearest part where parts overlap and a wall hides a part behind it.
//!
//! [`Renderer::render_part`] draws one part alone into the pixel box of its triangles'
//! candidate pixels only (same rays, same tests), for the reference database's thousands of
//! silhouettes; rows of wide triangle boxes are narrowed to the triangle's own span.
//!
//! Wall sides and tops share the label [`LABEL_WALL`] and the grey [`Shading::wall_top`].
//!
//! Bad input never panics: non-finite poses or vertices, out-of-range indices and empty
//! meshes draw nothing; a non-finite camera pose gives an all-`outside` image.

mod background;
mod raster;

use background::Background;

use nalgebra::{Isometry3, Point2, Point3};

use crate::config::schema::LightTableSpec;
use crate::geometry::TriMesh;
use crate::vision::PinholeCamera;

/// Triangles are clipped against this depth (metres, optical frame).
pub const NEAR_M: f64 = 1e-4;
/// Mask label of the backlit surface.
pub const LABEL_BACKLIGHT: u16 = 0;
/// Mask label of a marker disc.
pub const LABEL_MARKER: u16 = 0xFFFD;
/// Mask label of a wall (top or side).
pub const LABEL_WALL: u16 = 0xFFFE;
/// Mask label of everything that is not the light table (worktable, beyond, behind).
pub const LABEL_OUTSIDE: u16 = 0xFFFF;
/// Parts are labelled `1 + index`; at most this many are drawn (the others are skipped).
pub const MAX_PARTS: usize = 0xFFFC;

/// The light table as the renderer sees it (metres, table frame: origin at the centre of
/// the backlit surface, z up). The walls are boxes of `wall_thickness_m` around the inner
/// area, from the surface up to `wall_height_m`.
#[derive(Debug, Clone, PartialEq)]
pub struct TableGeometry {
    pub t_base_table: Isometry3<f64>,
    pub inner_size_m: [f64; 2],
    pub wall_height_m: f64,
    pub wall_thickness_m: f64,
    /// Marker centres on the surface, table frame.
    pub markers_m: Vec<[f64; 2]>,
    pub marker_radius_m: f64,
}

impl TableGeometry {
    pub fn from_spec(spec: &LightTableSpec, t_base_table: Isometry3<f64>) -> TableGeometry {
        TableGeometry {
            t_base_table,
            inner_size_m: [spec.inner_size_mm[0] * 1e-3, spec.inner_size_mm[1] * 1e-3],
            wall_height_m: spec.wall_height_mm * 1e-3,
            wall_thickness_m: spec.wall_thickness_mm * 1e-3,
            markers_m: spec
                .markers_mm
                .iter()
                .map(|m| [m[0] * 1e-3, m[1] * 1e-3])
                .collect(),
            marker_radius_m: spec.marker_diameter_mm * 0.5e-3,
        }
    }
}

/// What is drawn: the camera at `t_base_camera` (optical frame), the table, and parts.
#[derive(Debug, Clone)]
pub struct Scene<'a> {
    pub t_base_camera: Isometry3<f64>,
    pub camera: PinholeCamera,
    pub table: TableGeometry,
    /// Each part's mesh (part frame, metres) and `T_base_part`.
    pub parts: Vec<(&'a TriMesh, Isometry3<f64>)>,
}

/// Grey levels of the mono8 image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shading {
    pub backlight: u8,
    pub part: u8,
    pub marker: u8,
    pub wall_top: u8,
    /// What is not the light table.
    pub outside: u8,
}

impl Default for Shading {
    fn default() -> Self {
        Shading {
            backlight: 235,
            part: 25,
            marker: 20,
            wall_top: 90,
            outside: 60,
        }
    }
}

/// Per-pixel labels (row-major, `width * height`): [`LABEL_BACKLIGHT`], `1 + i` for part
/// `i`, [`LABEL_MARKER`], [`LABEL_WALL`], [`LABEL_OUTSIDE`]; and the depth (optical z,
/// metres) of the part seen at each part pixel (unspecified at other pixels).
#[derive(Debug, Clone, PartialEq)]
pub struct LabelImage {
    pub width: u32,
    pub height: u32,
    pub labels: Vec<u16>,
    pub depth: Vec<f32>,
}

impl LabelImage {
    pub fn label(&self, u: u32, v: u32) -> u16 {
        self.labels[(v as usize) * (self.width as usize) + u as usize]
    }

    /// The mono8 image of these labels.
    pub fn shade(&self, s: &Shading) -> Vec<u8> {
        self.labels
            .iter()
            .map(|&l| match l {
                LABEL_BACKLIGHT => s.backlight,
                LABEL_MARKER => s.marker,
                LABEL_WALL => s.wall_top,
                LABEL_OUTSIDE => s.outside,
                _ => s.part,
            })
            .collect()
    }
}

/// One part drawn alone by [`Renderer::render_part`]: a window of the image, `width` x
/// `height` pixels from pixel `(u0, v0)`, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct PartMask {
    pub u0: u32,
    pub v0: u32,
    pub width: u32,
    pub height: u32,
    /// Whether the ray through the pixel's centre hits the part.
    pub hit: Vec<bool>,
    /// Optical depth (metres) of the nearest hit; infinite where there is none.
    pub depth: Vec<f32>,
}

impl PartMask {
    /// Whether image pixel `(u, v)` sees the part (false outside the window).
    pub fn hit_at(&self, u: u32, v: u32) -> bool {
        u >= self.u0
            && v >= self.v0
            && u - self.u0 < self.width
            && v - self.v0 < self.height
            && self.hit[((v - self.v0) * self.width + (u - self.u0)) as usize]
    }
}

/// The per-camera state reused across frames: the undistorted ray of every pixel centre.
#[derive(Debug, Clone)]
pub struct Renderer {
    camera: PinholeCamera,
    /// `(x, y)` normalised undistorted coordinates of each pixel centre, row-major.
    lut: Vec<[f32; 2]>,
    /// Per tile of `TILE` x `TILE` pixels: min x, max x, min y, max y of its rays.
    tiles: Vec<[f32; 4]>,
    tiles_x: usize,
    /// The union of the tiles' bounds: rays of the whole image.
    field: [f32; 4],
    /// Squared normalised radius within which projecting through the distortion is trusted
    /// for bounding triangles (beyond it, the slow exhaustive tile search is used).
    trusted_r2: f64,
}

const TILE: usize = 16;

impl Renderer {
    /// Builds the ray LUT (about 0.5 s for 5 MP; do it once per camera).
    pub fn new(camera: &PinholeCamera) -> Renderer {
        let (w, h) = (camera.width_px as usize, camera.height_px as usize);
        let mut lut = vec![[0.0f32; 2]; w * h];
        let mut max_r2 = 0.0f64;
        for v in 0..h {
            for u in 0..w {
                let (x, y) = camera.undistort_pixel(&Point2::new(u as f64 + 0.5, v as f64 + 0.5));
                if x.is_finite() && y.is_finite() {
                    max_r2 = max_r2.max(x * x + y * y);
                }
                lut[v * w + u] = [x as f32, y as f32];
            }
        }
        let tiles_x = w.div_ceil(TILE);
        let tiles_y = h.div_ceil(TILE);
        let mut tiles = vec![
            [
                f32::INFINITY,
                f32::NEG_INFINITY,
                f32::INFINITY,
                f32::NEG_INFINITY
            ];
            tiles_x * tiles_y
        ];
        for v in 0..h {
            for u in 0..w {
                let [x, y] = lut[v * w + u];
                let t = &mut tiles[(v / TILE) * tiles_x + u / TILE];
                t[0] = t[0].min(x);
                t[1] = t[1].max(x);
                t[2] = t[2].min(y);
                t[3] = t[3].max(y);
            }
        }
        let field = tiles.iter().fold(
            [
                f32::INFINITY,
                f32::NEG_INFINITY,
                f32::INFINITY,
                f32::NEG_INFINITY,
            ],
            |a, t| {
                [
                    a[0].min(t[0]),
                    a[1].max(t[1]),
                    a[2].min(t[2]),
                    a[3].max(t[3]),
                ]
            },
        );
        Renderer {
            field,
            camera: *camera,
            lut,
            tiles,
            tiles_x,
            trusted_r2: trusted_radius2(camera, max_r2),
        }
    }

    pub fn camera(&self) -> &PinholeCamera {
        &self.camera
    }

    /// The labels and depths of a scene. If `scene.camera` is not this renderer's camera, a
    /// renderer for it is built first (slow).
    pub fn render_mask(&self, scene: &Scene) -> LabelImage {
        let n = (self.camera.width_px as usize) * (self.camera.height_px as usize);
        let mut img = LabelImage {
            width: self.camera.width_px,
            height: self.camera.height_px,
            labels: vec![0; n],
            depth: vec![0.0; n],
        };
        self.render_mask_into(scene, &mut img);
        img
    }

    /// [`Self::render_mask`] into an image reused across frames (saves the allocation).
    pub fn render_mask_into(&self, scene: &Scene, img: &mut LabelImage) {
        if scene.camera != self.camera {
            *img = Renderer::new(&scene.camera).render_mask(scene);
            return;
        }
        let n = self.lut.len();
        img.width = self.camera.width_px;
        img.height = self.camera.height_px;
        img.labels.resize(n, 0);
        img.depth.resize(n, 0.0);
        let bg = Background::new(scene);
        self.background(&bg, img);
        let t_camera_base = scene.t_base_camera.inverse();
        let (w, h) = (
            self.camera.width_px as usize,
            self.camera.height_px as usize,
        );
        if w == 0 || h == 0 {
            return;
        }
        let mut target = raster::Target {
            labels: &mut img.labels,
            depth: &mut img.depth,
            win: [0, w - 1, 0, h - 1],
            bg: Some(&bg),
        };
        for (i, (mesh, t_base_part)) in scene.parts.iter().enumerate().take(MAX_PARTS) {
            raster::draw_part(
                self,
                &mut target,
                mesh,
                &(t_camera_base * t_base_part),
                1 + i as u16,
            );
        }
    }

    /// One part alone (no table, walls or markers), drawn only within the pixel box that
    /// holds every pixel whose ray may hit one of its triangles (the same per-triangle bounds
    /// as a whole frame uses, so the pixels are exactly those [`Self::render_mask`] labels
    /// with this part when nothing hides it). Cost scales with the part's size in the image,
    /// not with the frame: this is what makes thousands of reference silhouettes cheap.
    /// `None` when no pixel can see the part (behind the camera, out of view, bad input).
    pub fn render_part(&self, mesh: &TriMesh, t_camera_part: &Isometry3<f64>) -> Option<PartMask> {
        self.render_alone(mesh, t_camera_part, false)
    }

    /// The pixels of [`Self::render_part`] for a closed mesh (the same hits), drawing only the
    /// triangles wound towards the camera: about half the work. Depths are those of the
    /// drawn side, so use this for silhouettes only.
    pub fn render_silhouette(
        &self,
        mesh: &TriMesh,
        t_camera_part: &Isometry3<f64>,
    ) -> Option<PartMask> {
        self.render_alone(mesh, t_camera_part, true)
    }

    fn render_alone(
        &self,
        mesh: &TriMesh,
        t_camera_part: &Isometry3<f64>,
        one_side: bool,
    ) -> Option<PartMask> {
        let verts = raster::camera_vertices(mesh, t_camera_part)?;
        let mut tris = Vec::with_capacity(mesh.triangles.len());
        let mut b = [usize::MAX, 0, usize::MAX, 0];
        raster::for_each_facing_triangle(self, mesh, &verts, one_side, |t, c| {
            raster::candidate_boxes(self, &c, |[u0, u1, v0, v1]| {
                b = [b[0].min(u0), b[1].max(u1), b[2].min(v0), b[3].max(v1)];
            });
            tris.push((t, c));
        });
        if b[0] > b[1] || b[2] > b[3] {
            return None;
        }
        let n = (b[1] - b[0] + 1) * (b[3] - b[2] + 1);
        let (mut labels, mut depth) = (vec![0u16; n], vec![f32::INFINITY; n]);
        let mut target = raster::Target {
            labels: &mut labels,
            depth: &mut depth,
            win: b,
            bg: None,
        };
        for (t, c) in &tris {
            raster::fill(self, &mut target, t, c, 1);
        }
        Some(PartMask {
            u0: b[0] as u32,
            v0: b[2] as u32,
            width: (b[1] - b[0] + 1) as u32,
            height: (b[3] - b[2] + 1) as u32,
            hit: labels.iter().map(|&l| l != 0).collect(),
            depth,
        })
    }

    /// The mono8 image (row-major, `width * height`) of a scene.
    pub fn render_mono8(&self, scene: &Scene, shading: &Shading) -> Vec<u8> {
        self.render_mask(scene).shade(shading)
    }

    /// Table plane, markers and walls, per pixel (see [`Background`]).
    fn background(&self, bg: &Background, img: &mut LabelImage) {
        if !bg.finite {
            img.labels.fill(LABEL_OUTSIDE);
            return;
        }
        bg.fill(&self.lut, &mut img.labels);
        // the markers, within the pixel boxes of their projected rims
        let w = self.camera.width_px as usize;
        for m in &bg.markers {
            let Some([u0, u1, v0, v1]) = self.marker_box(bg, m) else {
                continue;
            };
            for v in v0..=v1 {
                for k in v * w + u0..=v * w + u1 {
                    if img.labels[k] == LABEL_BACKLIGHT {
                        let [x, y] = self.lut[k];
                        if bg.on_marker(f64::from(x), f64::from(y)) {
                            img.labels[k] = LABEL_MARKER;
                        }
                    }
                }
            }
        }
    }

    /// Inclusive pixel bounds `[u0, u1, v0, v1]` of a marker disc: its rim through the
    /// camera, padded by 2 px; the whole image if the rim leaves the trusted field of view.
    fn marker_box(&self, bg: &Background, m: &[f64; 2]) -> Option<[usize; 4]> {
        let cam = &self.camera;
        let (w, h) = (cam.width_px as usize, cam.height_px as usize);
        if w == 0 || h == 0 {
            return None;
        }
        let whole = Some([0, w - 1, 0, h - 1]);
        let r = bg.mr2.sqrt();
        let (mut b, n) = (
            [
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ],
            64,
        );
        for i in 0..n {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            // table point -> camera frame: R^T (p - o)
            let p = [
                m[0] + r * a.cos() - bg.o[0],
                m[1] + r * a.sin() - bg.o[1],
                -bg.o[2],
            ];
            let c = [0, 1, 2].map(|j| bg.r[0][j] * p[0] + bg.r[1][j] * p[1] + bg.r[2][j] * p[2]);
            if c[2].is_nan() || c[2] <= 0.0 {
                return whole;
            }
            let (x, y) = (c[0] / c[2], c[1] / c[2]);
            if x * x + y * y > self.trusted_r2 {
                return whole;
            }
            let px = cam.project(&Point3::new(x, y, 1.0))?;
            b = [
                b[0].min(px.x),
                b[1].max(px.x),
                b[2].min(px.y),
                b[3].max(px.y),
            ];
        }
        // chords between 64 rim points bulge < 0.2% of the radius; 2 px covers it and the LUT
        let (u0, u1, v0, v1) = (
            (b[0] - 2.0).floor(),
            (b[1] + 2.0).floor(),
            (b[2] - 2.0).floor(),
            (b[3] + 2.0).floor(),
        );
        if u1 < 0.0 || v1 < 0.0 || u0 >= w as f64 || v0 >= h as f64 {
            return None;
        }
        let c = |v: f64, n: usize| v.clamp(0.0, n as f64 - 1.0) as usize;
        Some([c(u0, w), c(u1, w), c(v0, h), c(v1, h)])
    }
}

/// The squared normalised radius up to which the radial distortion stays monotone (its
/// derivative above 0.1), capped at 1.25 times the image's.
fn trusted_radius2(camera: &PinholeCamera, max_r2: f64) -> f64 {
    let [k1, k2, _, _, k3] = camera.d;
    let r_max = 1.25 * max_r2.sqrt();
    let steps = 1000;
    for i in 1..=steps {
        let r = r_max * i as f64 / steps as f64;
        let r2 = r * r;
        if 1.0 + r2 * (3.0 * k1 + r2 * (5.0 * k2 + r2 * 7.0 * k3)) <= 0.1 {
            let rt = r_max * (i - 1) as f64 / steps as f64;
            return rt * rt;
        }
    }
    r_max * r_max
}

/// Renders with a renderer built for this one frame (slow: prefer [`Renderer`]).
pub fn render_mono8(scene: &Scene, shading: &Shading) -> Vec<u8> {
    Renderer::new(&scene.camera).render_mono8(scene, shading)
}

/// Labels with a renderer built for this one frame (slow: prefer [`Renderer`]).
pub fn render_mask(scene: &Scene) -> LabelImage {
    Renderer::new(&scene.camera).render_mask(scene)
}

/// The optical-frame point of a table-frame point, for tests and callers placing things.
pub fn table_point_in_camera(scene: &Scene, p_table: &Point3<f64>) -> Point3<f64> {
    scene.t_base_camera.inverse() * (scene.table.t_base_table * p_table)
}
