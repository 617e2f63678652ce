//! The table, markers and walls seen along each pixel's ray, mostly without a division.

use super::{LABEL_BACKLIGHT, LABEL_MARKER, LABEL_OUTSIDE, LABEL_WALL, Scene};

/// The table seen from one camera pose. For a camera-frame ray `d = (x, y, 1)`, with the
/// table-frame direction `R d` and camera position `o`, the floor point is
/// `p = o - o_z (R d) / g` with `g = (R d)_z`: so `p_x g = o_x g - o_z (R d)_x` is linear in
/// `(x, y)`, and "inside the inner area" is `|p_x g| <= hx |g|`, tested without a division.
/// The same holds at the wall-top height. Only rays near the walls go through
/// [`Walls::cast`].
pub(crate) struct Background {
    pub(crate) finite: bool,
    /// Rows of `R` (table from camera) and the camera position in the table frame.
    pub(crate) r: [[f64; 3]; 3],
    pub(crate) o: [f64; 3],
    walls: Walls,
    above: bool,
    pub(crate) markers: Vec<[f64; 2]>,
    pub(crate) mr2: f64,
}

impl Background {
    pub(crate) fn new(scene: &Scene) -> Background {
        let t = &scene.table;
        let t_table_camera = t.t_base_table.inverse() * scene.t_base_camera;
        let m = t_table_camera.rotation.to_rotation_matrix().into_inner();
        let o = t_table_camera.translation.vector;
        let (hx, hy) = (0.5 * t.inner_size_m[0], 0.5 * t.inner_size_m[1]);
        let top = t.wall_height_m.max(0.0);
        let th = t.wall_thickness_m.max(0.0);
        let finite = m.iter().all(|v| v.is_finite()) && o.iter().all(|v| v.is_finite());
        Background {
            finite,
            r: [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]),
            o: [o.x, o.y, o.z],
            walls: Walls {
                hx,
                hy,
                ox: hx + th,
                oy: hy + th,
                top,
            },
            above: o.z > top,
            markers: t.markers_m.clone(),
            mr2: t.marker_radius_m * t.marker_radius_m,
        }
    }

    #[inline(always)]
    pub(crate) fn dir(&self, x: f64, y: f64) -> [f64; 3] {
        let r = &self.r;
        [
            r[0][0] * x + r[0][1] * y + r[0][2],
            r[1][0] * x + r[1][1] * y + r[1][2],
            r[2][0] * x + r[2][1] * y + r[2][2],
        ]
    }

    /// Whether the floor point along the ray `(x, y, 1)` is on a marker disc.
    #[inline]
    pub(crate) fn on_marker(&self, x: f64, y: f64) -> bool {
        let d = self.dir(x, y);
        let t = -self.o[2] / d[2];
        let (px, py) = (self.o[0] + t * d[0], self.o[1] + t * d[1]);
        t > 0.0
            && self
                .markers
                .iter()
                .any(|m| (px - m[0]).powi(2) + (py - m[1]).powi(2) <= self.mr2)
    }

    /// Labels every pixel of a LUT: a branch-free `f32` pass (vectorised) settles the rays
    /// that surely see the inner floor or surely miss the walls' box, then the others (near
    /// the walls) go through [`Self::classify`] in `f64`. The `f32` tests err by ~1e-7 of
    /// the distances, far below a pixel.
    pub(crate) fn fill(&self, lut: &[[f32; 2]], labels: &mut [u16]) {
        const UNSURE: u16 = LABEL_MARKER - 1;
        if self.above {
            let r = self.r.map(|row| row.map(|v| v as f32));
            let w = &self.walls;
            let (o0, o1, o2) = (self.o[0] as f32, self.o[1] as f32, self.o[2] as f32);
            let hz = (self.o[2] - w.top) as f32;
            let (hx, hy, ox, oy) = (w.hx as f32, w.hy as f32, w.ox as f32, w.oy as f32);
            for (label, &[x, y]) in labels.iter_mut().zip(lut) {
                let d0 = r[0][0] * x + r[0][1] * y + r[0][2];
                let d1 = r[1][0] * x + r[1][1] * y + r[1][2];
                let d2 = r[2][0] * x + r[2][1] * y + r[2][2];
                let ng = -d2;
                let (fx, fy) = (o0 * d2 - o2 * d0, o1 * d2 - o2 * d1);
                let (qx, qy) = (o0 * d2 - hz * d0, o1 * d2 - hz * d1);
                let (bx, by, ax, ay) = (hx * ng, hy * ng, ox * ng, oy * ng);
                let floor = (ng > 0.0)
                    & (fx.abs() <= bx)
                    & (fy.abs() <= by)
                    & (qx.abs() <= bx)
                    & (qy.abs() <= by);
                let miss = (ng <= 0.0)
                    | ((-fx > ax) & (-qx > ax))
                    | ((fx > ax) & (qx > ax))
                    | ((-fy > ay) & (-qy > ay))
                    | ((fy > ay) & (qy > ay));
                *label = if floor {
                    LABEL_BACKLIGHT
                } else if miss {
                    LABEL_OUTSIDE
                } else {
                    UNSURE
                };
            }
        } else {
            labels.fill(UNSURE);
        }
        for (label, &[x, y]) in labels.iter_mut().zip(lut) {
            if *label == UNSURE {
                *label = self.classify(f64::from(x), f64::from(y));
            }
        }
    }

    /// The label of the background seen along the camera ray `(x, y, 1)`.
    #[inline]
    pub(crate) fn classify(&self, x: f64, y: f64) -> u16 {
        let d = self.dir(x, y);
        let (o, w) = (&self.o, &self.walls);
        if self.above {
            if d[2] >= 0.0 {
                return LABEL_OUTSIDE; // never comes down to the walls
            }
            let ng = -d[2];
            // p g at the floor and q g at the wall tops (g < 0, so compare with -g)
            let (fx, fy) = (o[0] * d[2] - o[2] * d[0], o[1] * d[2] - o[2] * d[1]);
            let hz = o[2] - w.top;
            let (qx, qy) = (o[0] * d[2] - hz * d[0], o[1] * d[2] - hz * d[1]);
            // (signs flip: p_x = -fx / ng... p_x * g = fx, so p_x = -fx / ng)
            if fx.abs() <= w.hx * ng
                && fy.abs() <= w.hy * ng
                && qx.abs() <= w.hx * ng
                && qy.abs() <= w.hy * ng
            {
                return LABEL_BACKLIGHT; // markers are added afterwards, in their boxes
            }
            // both beyond the same outer side: the ray misses the walls' box
            let (ax, ay) = (w.ox * ng, w.oy * ng);
            if (-fx > ax && -qx > ax)
                || (fx > ax && qx > ax)
                || (-fy > ay && -qy > ay)
                || (fy > ay && qy > ay)
            {
                return LABEL_OUTSIDE;
            }
        }
        w.cast(o, &d).0
    }

    /// The optical depth of the background of a given label along the ray `(x, y, 1)`.
    pub(crate) fn depth(&self, label: u16, x: f64, y: f64) -> f64 {
        if !self.finite {
            return f64::INFINITY;
        }
        let d = self.dir(x, y);
        match label {
            LABEL_BACKLIGHT | LABEL_MARKER => -self.o[2] / d[2],
            LABEL_WALL => self.walls.cast(&self.o, &d).1,
            _ => f64::INFINITY,
        }
    }
}

/// The inner area `|x| <= hx, |y| <= hy` at z = 0, and the wall ring out to `ox, oy`, from
/// z = 0 up to `top`.
struct Walls {
    hx: f64,
    hy: f64,
    ox: f64,
    oy: f64,
    top: f64,
}

impl Walls {
    /// What a ray `o + t d` (t > 0) hits first, and the `t` of it.
    fn cast(&self, o: &[f64; 3], d: &[f64; 3]) -> (u16, f64) {
        // interval of the ray inside the outer box [-ox, ox] x [-oy, oy] x [0, top]
        let mut t0 = 0.0f64;
        let mut t1 = f64::INFINITY;
        let lo = [-self.ox, -self.oy, 0.0];
        let hi = [self.ox, self.oy, self.top];
        for a in 0..3 {
            if d[a] == 0.0 {
                if o[a] < lo[a] || o[a] > hi[a] {
                    return (LABEL_OUTSIDE, f64::INFINITY);
                }
            } else {
                let (ta, tb) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
            }
        }
        if t0.is_nan() || t1.is_nan() || t0 > t1 {
            return (LABEL_OUTSIDE, f64::INFINITY);
        }
        let (ex, ey) = (o[0] + t0 * d[0], o[1] + t0 * d[1]);
        if ex.abs() > self.hx || ey.abs() > self.hy {
            return (LABEL_WALL, t0); // entered through a wall top or outer side
        }
        // inside the air column over the inner area: the floor, or an inner wall side
        let t_floor = if d[2] < 0.0 {
            -o[2] / d[2]
        } else {
            f64::INFINITY
        };
        let exit = |oa: f64, da: f64, half: f64| {
            if da > 0.0 {
                (half - oa) / da
            } else if da < 0.0 {
                (-half - oa) / da
            } else {
                f64::INFINITY
            }
        };
        let t_side = exit(o[0], d[0], self.hx).min(exit(o[1], d[1], self.hy));
        if t_floor <= t_side {
            (LABEL_BACKLIGHT, t_floor)
        } else if t_side <= t1 {
            (LABEL_WALL, t_side.max(t0)) // an inner side, below the wall top
        } else {
            (LABEL_OUTSIDE, f64::INFINITY)
        }
    }
}
