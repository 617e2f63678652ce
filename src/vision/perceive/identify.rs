//! Which stable pose a blob shows, and where (paper 6.1, "match silhouettes" and "localise").
//!
//! 1. **Filter.** The blob's centre and box, carried into the reference camera's image, select
//!    the database entries of similar place and size ([`ReferenceDb::candidates`]).
//! 2. **Coarse match.** The blob, resampled into the reference image, is compared with each
//!    candidate by XOR after aligning centroids; each stable pose keeps its best entry.
//! 3. **Localise.** For each pose still plausible, the place follows from the blob's moments
//!    on the plane of the pose's outline: the yaw from the principal axis (or, for a compact
//!    silhouette, from a search of the aligned XOR), the position from the centroid, both
//!    relative to the reference entry nearest to the estimate (found again once).
//! 4. **Verify.** The blob is laid exactly over that entry through the estimated place and
//!    the XOR counted again: the deviation that remains is the sub-pixel floor for the right
//!    pose, and the true difference for a wrong one. The through-holes must agree too (count,
//!    place, area, roundness): upside-down poses of a flat part differ mostly there.
//! 5. **Decide.** A pose is accepted below its maximum deviation with its holes agreeing.
//!    Exactly one accepted pose identifies the part; two or more (or a second yaw of the same
//!    pose) are similar-looking poses and the object is an obstacle, never a guess.
//! 6. **Grey levels.** The identified pose's coverage is fitted to the grey levels around the
//!    blob ([`PhotometricFit::refit`]); where a square of a few pixels misses them by more
//!    than the limit, the shape is not the pose's (a part resting on a vertex can show a
//!    stable pose's outline to within a fifth of a pixel) and the part is "not settled".
//!    Otherwise it is reported at the fitted place.

use super::coverage::floor_i;
use super::local_mask::{LocalMask, Moments};
use super::objects::InnerArea;
use super::photometric::{Alignment, PhotometricFit};
use super::placement::{Affine2, Placement, pixel_map};
use super::plane_moments::{PlaneMoments, axis_difference_rad};
use super::render_check::{RefineGoal, Refined, RenderCheck};
use super::{PerceptionParams, Reason};
use crate::vision::TableView;
use crate::vision::reference::{
    BlobSummary, LookupTolerance, ReferenceDb, ReferenceEntry, Silhouette, centroid_offset,
};

/// Extra pixels around boxes when resampling, so a shifted silhouette is not cut.
const PAD_PX: usize = 3;
/// Below this elongation the principal axis does not fix the yaw.
const MIN_ELONGATION: f64 = 1.3;
/// How far a hole's rim may lie off the render's, pixels (the outline's mean offset reaches
/// 0.2 px for the right pose): with the hole's perimeter, a floor of its area tolerance.
const HOLE_RIM_OFFSET_PX: f64 = 0.3;
/// Holes smaller than this many times the minimum hole area are compared by place only.
const SHAPED_HOLE_FACTOR: f64 = 4.0;
/// Yaw search of the aligned XOR for compact silhouettes: half range and step.
const YAW_SEARCH_HALF_RAD: f64 = 0.035;
const YAW_SEARCH_STEP_RAD: f64 = 0.0025;
/// Largest root-mean-square residual of a photometric yaw fit, in units of coverage: the
/// right pose's is the sensor noise over the contrast (about 0.02) plus the blur model's miss.
const MAX_PHOTOMETRIC_RMS: f64 = 0.1;
/// The photometric fit's best other yaw must leave at least this many times its residual.
const MIN_SECOND_MINIMUM_RATIO: f64 = 4.0;

/// How well one stable pose explains a blob.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseScore {
    pub pose: usize,
    /// Best centroid-aligned XOR over the blob's area among the candidates of the pose.
    pub coarse_deviation: f64,
    /// The localised place.
    pub placement: Placement,
    /// XOR over the blob's area with the nearest entry laid over it.
    pub entry_deviation: f64,
    /// XOR over the blob's area with the part rendered at `placement` by the actual camera
    /// (`entry_deviation` when it was not rendered).
    pub deviation: f64,
    /// The XOR per outline pixel of the render: the outline's mean offset, pixels.
    pub edge_deviation_px: f64,
    /// The share of the render hidden by a wall (outside the table's inner area).
    pub hidden_fraction: f64,
    /// How far the part so placed stays inside the walls, metres (negative: in a wall).
    pub wall_clearance_m: f64,
    /// How far the render's centroid (metres) and axis (radians) are from the blob's.
    pub residual: (f64, f64),
    /// Whether the part was rendered at `placement` (the close contenders are).
    pub rendered: bool,
    /// Whether the through-holes agree (`hole_mismatch <= 1`).
    pub holes_agree: bool,
    /// The largest difference of a hole's area or roundness over its tolerance (0 when no hole
    /// of shape is seen; infinite when the holes do not pair).
    pub hole_mismatch: f64,
    /// Accepted on its own (only a rendered pose can be); the verdict also weighs the others.
    pub accepted: bool,
    /// For a pose whose silhouette does not fix the yaw: the standard error of the yaw the
    /// grey levels gave (radians), when that fit was well defined and the place it gave was
    /// accepted; `None` otherwise (and for the poses whose outline fixes the yaw).
    pub photometric_yaw_sigma_rad: Option<f64>,
}

/// What the matcher made of one blob.
#[derive(Debug, Clone, PartialEq)]
pub enum BlobVerdict {
    Identified {
        pose: usize,
        placement: Placement,
        deviation: f64,
        edge_deviation_px: f64,
    },
    Rejected(Reason),
}

/// The two cameras the matcher relates: the one that took the image (as the markers fixed
/// it) and the one the database was rendered with; and, for a blob cut by a wall or a
/// marker, what of the table is seen (an entry laid over the blob is compared there only).
#[derive(Clone, Copy)]
pub(crate) struct Views<'a> {
    pub actual: TableView,
    pub reference: TableView,
    pub seen: Option<&'a InnerArea>,
}

/// Matches one blob (`mask` in the actual image) against the database.
pub(crate) fn identify(
    db: &ReferenceDb,
    views: &Views,
    params: &PerceptionParams,
    check: &RenderCheck,
    mask: &LocalMask,
    cut: bool,
) -> (BlobVerdict, Vec<PoseScore>, Vec<[f64; 2]>) {
    let Some(m) = mask.moments() else {
        return (
            BlobVerdict::Rejected(Reason::NotSettled),
            Vec::new(),
            Vec::new(),
        );
    };
    let views = &Views {
        seen: cut.then_some(check.area),
        ..*views
    };
    // holes down to half the size that counts, so that one just at the limit still pairs
    let obs_holes = mask.holes(params.min_hole_area_px / 2);
    let holes_px: Vec<[f64; 2]> = obs_holes
        .iter()
        .filter(|h| h.area_px >= params.min_hole_area_px as f64)
        .map(|h| h.centre_px)
        .collect();
    let Some(nominal) = to_reference_image(db, views, mask, &m) else {
        return (
            BlobVerdict::Rejected(Reason::LocalisationFailed),
            Vec::new(),
            holes_px,
        );
    };
    let summary = BlobSummary {
        centre_px: nominal.centre_px,
        width_px: nominal.bbox.width,
        height_px: nominal.bbox.height,
    };
    // best entry per pose by coarse deviation
    let mut best: Vec<Option<(f64, usize)>> = vec![None; db.poses.len()];
    // a blob cut by a wall or a marker is smaller than its part and centred off it: look
    // further, and keep more poses (the coarse match does not know what is hidden; the
    // entries laid over the blob are compared on what is seen)
    let (tolerance, hidden_allowance) = if cut {
        let hidden_px =
            params.max_hidden_fraction * f64::from(summary.width_px.max(summary.height_px));
        let tolerance = LookupTolerance {
            centre_px: db.tolerance.centre_px + 0.5 * hidden_px,
            box_px: db.tolerance.box_px + hidden_px,
        };
        (tolerance, params.max_hidden_fraction)
    } else {
        (db.tolerance, 0.0)
    };
    for id in db.candidates_within(&summary, &tolerance) {
        let e = &db.entries[id];
        let dev = coarse_deviation(&nominal, &e.silhouette);
        let slot = &mut best[usize::from(e.pose)];
        if slot.is_none_or(|(d, _)| dev < d) {
            *slot = Some((dev, id));
        }
    }
    let mut scores = Vec::new();
    for (pose, b) in best.iter().enumerate() {
        let Some((coarse, id)) = *b else { continue };
        if coarse > params.coarse_deviation + hidden_allowance {
            continue;
        }
        if let Some(s) = score_pose(db, views, mask, &m, pose, id, coarse) {
            scores.push(s);
        }
    }
    // the contenders are rendered where they were localised, and refined there
    let best_entry = scores
        .iter()
        .map(|s| s.entry_deviation)
        .fold(f64::INFINITY, f64::min);
    let elongated = PlaneMoments::of(&m, &views.actual, mean_outline_height(db))
        .is_some_and(|p| p.elongation() >= MIN_ELONGATION);
    let yaw_fixed = |pose: usize| {
        elongated && db.poses[pose].features.axis.elongation >= params.min_pose_elongation
    };
    let outline_of = |pose: usize| Outline {
        params,
        obs_holes: &obs_holes,
        view: &views.actual,
        height_m: db.poses[pose].features.outline_height_m,
    };
    // each rendered pose's render at its score's place, for the grey-level fits
    let mut renders: Vec<Option<LocalMask>> = vec![None; db.poses.len()];
    for s in scores.iter_mut() {
        if s.entry_deviation > best_entry + params.render_margin {
            continue;
        }
        let h = db.poses[s.pose].features.outline_height_m;
        let t = &db.poses[s.pose].t_table_part;
        let Some(r) = check.refine(
            t,
            s.placement,
            mask,
            &m,
            &RefineGoal {
                height_m: h,
                fix_yaw: yaw_fixed(s.pose),
                tolerance: (params.converged_m, params.converged_rad),
            },
        ) else {
            continue;
        };
        outline_of(s.pose).apply(s, &r);
        renders[s.pose] = Some(r.mask);
    }
    // a compact silhouette: the yaw of its best pose from the grey levels, if they fix it
    // well (one fit per blob: each costs some twenty renders)
    let compact_best = scores
        .iter_mut()
        .filter(|s| s.rendered && s.holes_agree && !yaw_fixed(s.pose))
        .min_by(|a, b| a.deviation.total_cmp(&b.deviation));
    if let Some(s) = compact_best
        && !cut
    {
        let h = db.poses[s.pose].features.outline_height_m;
        let t = &db.poses[s.pose].t_table_part;
        let fit = photometric_fit(check, cut);
        let pivot = PlaneMoments::of(&m, &views.actual, h).map(|p| p.centre_m);
        if let Some(pivot) = pivot
            && let Some(render) = &renders[s.pose]
            && let Some(a) = fit.align(t, s.placement, mask, render, pivot, h)
            && well_defined(&a, params)
            && let Some(r2) = check.measure(t, a.placement, mask, &m, h)
        {
            outline_of(s.pose).apply(s, &r2);
            s.photometric_yaw_sigma_rad = s.accepted.then_some(a.yaw_sigma_rad);
            renders[s.pose] = Some(r2.mask);
        }
    }
    // a compact silhouette does not fix its yaw: never report a part so unless the grey
    // levels fixed it
    let verdict = match decide(&scores, params) {
        BlobVerdict::Identified { pose, .. }
            if !yaw_fixed(pose)
                && !scores
                    .iter()
                    .any(|s| s.pose == pose && s.photometric_yaw_sigma_rad.is_some()) =>
        {
            BlobVerdict::Rejected(Reason::LocalisationFailed)
        }
        other => other,
    };
    // the grey levels must follow the identified pose's shape: its place fitted to them,
    // the part is reported there
    let verdict = match verdict {
        BlobVerdict::Identified {
            pose,
            placement,
            deviation,
            edge_deviation_px,
        } => {
            let t = &db.poses[pose].t_table_part;
            let h = db.poses[pose].features.outline_height_m;
            let fit = photometric_fit(check, cut);
            match renders[pose]
                .as_ref()
                .and_then(|render| fit.refit(t, placement, mask, render, h, !yaw_fixed(pose)))
            {
                Some(a) if grey_levels_agree(&a, params) => BlobVerdict::Identified {
                    pose,
                    placement: a.placement,
                    deviation,
                    edge_deviation_px,
                },
                _ => BlobVerdict::Rejected(Reason::NotSettled),
            }
        }
        other => other,
    };
    (verdict, scores, holes_px)
}

/// The photometric fit of the blob's grey levels (for a cut blob, on what of the table is
/// seen).
fn photometric_fit<'a>(check: &'a RenderCheck<'a>, cut: bool) -> PhotometricFit<'a> {
    PhotometricFit {
        image: check.image,
        view: &check.view,
        part: check.part,
        dark_level: check.dark_level,
        seen: cut.then_some(check.area),
        lens_blur_px: &check.lens_blur_px,
    }
}

/// Whether the part's shape, fitted to the grey levels, explains them everywhere to within
/// the limit (or the noise).
fn grey_levels_agree(a: &Alignment, params: &PerceptionParams) -> bool {
    let limit = params
        .max_grey_residual
        .max(params.grey_noise_factor * a.noise_rms);
    a.worst_patch_rms <= limit
}

/// Whether a photometric fit's minimum is well defined: converged, with a small standard
/// error of the yaw and the position, and a residual at the level of the sensor noise.
fn well_defined(a: &Alignment, params: &PerceptionParams) -> bool {
    a.converged
        && a.yaw_sigma_rad <= params.max_photometric_yaw_sigma_rad
        && a.position_sigma_m <= 0.2 * params.converged_m
        && a.rms_coverage <= MAX_PHOTOMETRIC_RMS
        && a.second_ratio >= MIN_SECOND_MINIMUM_RATIO
}

/// What a render is checked against: the blob's holes, on the plane of the pose's outline.
struct Outline<'a> {
    params: &'a PerceptionParams,
    obs_holes: &'a [Moments],
    view: &'a TableView,
    height_m: f64,
}

impl Outline<'_> {
    /// Takes the render `r` as the pose's score and decides whether it is accepted on its
    /// own.
    fn apply(&self, s: &mut PoseScore, r: &Refined) {
        let params = self.params;
        s.placement = r.placement;
        s.deviation = r.deviation;
        s.edge_deviation_px = r.edge_deviation_px;
        s.hidden_fraction = r.hidden_fraction;
        s.wall_clearance_m = r.wall_clearance_m;
        s.residual = r.residual;
        s.rendered = true;
        s.hole_mismatch = hole_mismatch(
            params,
            self.obs_holes,
            &r.mask.holes(params.min_hole_area_px / 2),
            self.view,
            self.height_m,
        )
        .unwrap_or(f64::INFINITY);
        s.holes_agree = s.hole_mismatch <= 1.0;
        s.accepted = s.holes_agree
            && r.hidden_fraction <= params.max_hidden_fraction
            && r.wall_clearance_m >= -params.wall_tolerance_m
            && r.deviation <= params.max_deviation_of(s.pose)
            && r.edge_deviation_px <= params.max_edge_deviation_px
            && r.residual.0 <= params.converged_m
            && r.residual.1 <= params.converged_rad;
    }
}

/// The verdict from the pose scores.
fn decide(scores: &[PoseScore], params: &PerceptionParams) -> BlobVerdict {
    let best = scores
        .iter()
        .filter(|s| s.accepted)
        .min_by(|a, b| a.deviation.total_cmp(&b.deviation));
    let Some(best) = best else {
        return BlobVerdict::Rejected(Reason::NotSettled);
    };
    // another pose nearly as good, accepted or not, makes the call unsafe
    let close = scores.iter().any(|s| {
        s.pose != best.pose
            && s.holes_agree
            && s.deviation < best.deviation + params.ambiguity_margin
    });
    if close {
        BlobVerdict::Rejected(Reason::SimilarPoses)
    } else {
        BlobVerdict::Identified {
            pose: best.pose,
            placement: best.placement,
            deviation: best.deviation,
            edge_deviation_px: best.edge_deviation_px,
        }
    }
}

/// The XOR of two silhouettes with their centroids aligned to the nearest pixel, over the
/// first's area: one comparison per candidate (the database's own
/// [`crate::vision::reference::deviation`] also tries the eight neighbouring shifts, which
/// only the localisation that follows needs).
fn coarse_deviation(a: &Silhouette, b: &Silhouette) -> f64 {
    if a.area_px == 0 || b.area_px == 0 {
        return 1.0;
    }
    let [dx, dy] = centroid_offset(a, b);
    f64::from(a.mask.xor_count(&b.mask, dx, dy)) / f64::from(a.area_px)
}

/// The blob resampled into the reference camera's image, as a silhouette there.
fn to_reference_image(
    db: &ReferenceDb,
    views: &Views,
    mask: &LocalMask,
    m: &Moments,
) -> Option<Silhouette> {
    let h = mean_outline_height(db);
    let same = Placement {
        x_m: 0.0,
        y_m: 0.0,
        yaw_rad: 0.0,
    };
    // reference pixel -> actual pixel; where the blob's centre lands in the reference image
    let t = views.actual.pixel_to_table(m.centre_px, h)?;
    let c_ref = views.reference.table_to_pixel([t[0], t[1], h])?;
    let half = (mask.width.max(mask.height) as f64) / 2.0;
    let map = pixel_map(
        &views.reference,
        &same,
        &views.actual,
        &same,
        h,
        c_ref,
        half,
    )?;
    // the blob's own box, moved as its centre moves, with room for the map's small turn
    let pad = PAD_PX + (half * 0.05).ceil() as usize;
    let (w, hgt) = (mask.width + 2 * pad, mask.height + 2 * pad);
    let u0 = (mask.u0 as f64 + c_ref[0] - m.centre_px[0]).floor() - pad as f64;
    let v0 = (mask.v0 as f64 + c_ref[1] - m.centre_px[1]).floor() - pad as f64;
    if u0 < 0.0 || v0 < 0.0 {
        return None;
    }
    let sil = Silhouette::from_window(u0 as u32, v0 as u32, w as u32, hgt as u32, |i, j| {
        let p = map.apply([u0 + f64::from(i) + 0.5, v0 + f64::from(j) + 0.5]);
        mask.get(floor_i(p[0]), floor_i(p[1]))
    });
    (sil.area_px > 0).then_some(sil)
}

fn mean_outline_height(db: &ReferenceDb) -> f64 {
    let n = db.poses.len().max(1) as f64;
    db.poses
        .iter()
        .map(|p| p.features.outline_height_m)
        .sum::<f64>()
        / n
}

fn placement_of(e: &ReferenceEntry) -> Placement {
    Placement {
        x_m: e.x_m,
        y_m: e.y_m,
        yaw_rad: e.yaw_rad,
    }
}

/// Localises and verifies one pose, starting from entry `id`.
fn score_pose(
    db: &ReferenceDb,
    views: &Views,
    mask: &LocalMask,
    m: &Moments,
    pose: usize,
    id: usize,
    coarse: f64,
) -> Option<PoseScore> {
    let h = db.poses[pose].features.outline_height_m;
    let obs = PlaneMoments::of(m, &views.actual, h)?;
    let mut entry = &db.entries[id];
    for _ in 0..2 {
        let e_mask = LocalMask::from_silhouette(&entry.silhouette, 0);
        let e_m = PlaneMoments::of(&e_mask.moments()?, &views.reference, h)?;
        let placement = localise(&obs, &e_m, &placement_of(entry));
        let (ix, iy, iyaw) = db
            .grid
            .nearest(placement.x_m, placement.y_m, placement.yaw_rad);
        match db.entry(pose, ix, iy, iyaw) {
            Some(e) if e.silhouette.area_px > 0 => entry = e,
            _ => return None,
        }
    }
    let e_mask = LocalMask::from_silhouette(&entry.silhouette, PAD_PX);
    let e_m = PlaneMoments::of(&e_mask.moments()?, &views.reference, h)?;
    let mut placement = localise(&obs, &e_m, &placement_of(entry));
    let elongated = obs.elongation() >= MIN_ELONGATION;
    let mut deviation = aligned_deviation(views, entry, &e_mask, &placement, h, mask, m)?;
    if !elongated {
        (placement, deviation) =
            yaw_search(views, entry, &e_mask, &obs, &e_m, placement, h, mask, m);
    }
    Some(PoseScore {
        pose,
        coarse_deviation: coarse,
        placement,
        entry_deviation: deviation,
        deviation,
        edge_deviation_px: f64::INFINITY,
        hidden_fraction: 0.0,
        wall_clearance_m: f64::INFINITY,
        residual: (f64::INFINITY, f64::INFINITY),
        rendered: false,
        // the holes are compared on the rendered silhouette: an entry is seen from up to half
        // a grid step away, which changes what a tilted part's hole shows
        holes_agree: true,
        hole_mismatch: 0.0,
        accepted: false,
        photometric_yaw_sigma_rad: None,
    })
}

/// The place of the observed part from its moments and those of an entry at `at`.
fn localise(obs: &PlaneMoments, entry: &PlaneMoments, at: &Placement) -> Placement {
    let yaw = at.yaw_rad + axis_difference_rad(obs.axis_angle_rad(), entry.axis_angle_rad());
    place_by_centroid(obs, entry, at, yaw)
}

/// The position that puts the entry's centroid (carried with the part) onto the observed one.
fn place_by_centroid(
    obs: &PlaneMoments,
    entry: &PlaneMoments,
    at: &Placement,
    yaw: f64,
) -> Placement {
    let turned = Placement {
        x_m: at.x_m,
        y_m: at.y_m,
        yaw_rad: yaw,
    };
    let c = at.carry(&turned, entry.centre_m);
    Placement {
        x_m: at.x_m + obs.centre_m[0] - c[0],
        y_m: at.y_m + obs.centre_m[1] - c[1],
        yaw_rad: yaw,
    }
}

/// The XOR of the entry with the observed blob laid over it through `placement`, over the
/// observed area. Observed pixels that fall outside the entry's padded box count as
/// differences: their number is the observed area less the box's samples that hit the blob
/// (the map is near-rigid, so each observed pixel is sampled about once). Entry pixels that
/// land where the table is not seen (`views.seen`) are not compared.
fn aligned_deviation(
    views: &Views,
    entry: &ReferenceEntry,
    e_mask: &LocalMask,
    placement: &Placement,
    h: f64,
    mask: &LocalMask,
    m: &Moments,
) -> Option<f64> {
    let map = entry_to_image(views, entry, placement, h)?;
    let (mut xor, mut hits) = (0u64, 0u64);
    // the map is affine: along a row each pixel moves the sample by its first column
    let along_row = [map.a[0][0], map.a[1][0]];
    for (j, row) in e_mask.set.chunks_exact(e_mask.width.max(1)).enumerate() {
        let v = e_mask.v0 + j as i64;
        let mut p = map.apply([e_mask.u0 as f64 + 0.5, v as f64 + 0.5]);
        for &entry_set in row {
            let (pu, pv) = (floor_i(p[0]), floor_i(p[1]));
            p = [p[0] + along_row[0], p[1] + along_row[1]];
            if views.seen.is_some_and(|a| !a.contains(pu, pv)) {
                continue;
            }
            let seen = mask.get(pu, pv);
            hits += u64::from(seen);
            xor += u64::from(seen != entry_set);
        }
    }
    let det = (map.a[0][0] * map.a[1][1] - map.a[0][1] * map.a[1][0]).abs();
    let outside = (m.area_px - hits as f64 * det).max(0.0);
    Some((xor as f64 + outside) / m.area_px)
}

/// The map from reference-image pixels of `entry` to pixels of the actual image showing the
/// part at `placement`.
fn entry_to_image(
    views: &Views,
    entry: &ReferenceEntry,
    placement: &Placement,
    h: f64,
) -> Option<Affine2> {
    let s = &entry.silhouette;
    let half = f64::from(s.bbox.width.max(s.bbox.height)) / 2.0;
    pixel_map(
        &views.reference,
        &placement_of(entry),
        &views.actual,
        placement,
        h,
        s.centre_px,
        half,
    )
}

/// For a compact silhouette: the yaw that minimises the aligned XOR near the estimate (the
/// centroid re-applied at each yaw), refined by a parabola through the best three.
#[allow(clippy::too_many_arguments)]
fn yaw_search(
    views: &Views,
    entry: &ReferenceEntry,
    e_mask: &LocalMask,
    obs: &PlaneMoments,
    e_m: &PlaneMoments,
    start: Placement,
    h: f64,
    mask: &LocalMask,
    m: &Moments,
) -> (Placement, f64) {
    let at = placement_of(entry);
    let n = (YAW_SEARCH_HALF_RAD / YAW_SEARCH_STEP_RAD).round() as i64;
    let eval = |yaw: f64| {
        let p = place_by_centroid(obs, e_m, &at, yaw);
        let d = aligned_deviation(views, entry, e_mask, &p, h, mask, m).unwrap_or(f64::INFINITY);
        (p, d)
    };
    let samples: Vec<(f64, Placement, f64)> = (-n..=n)
        .map(|k| {
            let yaw = start.yaw_rad + k as f64 * YAW_SEARCH_STEP_RAD;
            let (p, d) = eval(yaw);
            (yaw, p, d)
        })
        .collect();
    let Some(k) = (0..samples.len()).min_by(|&a, &b| samples[a].2.total_cmp(&samples[b].2)) else {
        return (start, f64::INFINITY);
    };
    if k == 0 || k + 1 == samples.len() {
        return (samples[k].1, samples[k].2);
    }
    let (a, b, c) = (samples[k - 1].2, samples[k].2, samples[k + 1].2);
    let denom = a - 2.0 * b + c;
    let shift = if denom > 0.0 {
        0.5 * (a - c) / denom
    } else {
        0.0
    };
    let (p, d) = eval(samples[k].0 + shift.clamp(-0.5, 0.5) * YAW_SEARCH_STEP_RAD);
    if d <= b { (p, d) } else { (samples[k].1, b) }
}

/// How far the through-holes seen in the blob (`obs`) are from those of the part rendered
/// where it was localised (`rendered`), both listed down to half the minimum hole area so that
/// a hole just at the limit still pairs: each pairs with one within the position tolerance
/// (on the plane at `h`), and a hole of shape left unpaired on either side is a difference
/// (`None`; a sliver may come and go with a fraction of a pixel). Paired holes of shape (not slivers) give the largest of their area
/// and roundness differences over their tolerances: at most 1 when the holes agree.
fn hole_mismatch(
    params: &PerceptionParams,
    obs: &[Moments],
    rendered: &[Moments],
    view: &TableView,
    h: f64,
) -> Option<f64> {
    let min = params.min_hole_area_px as f64;
    let on_plane = |m: &Moments| PlaneMoments::of(m, view, h);
    let mut used = vec![false; obs.len()];
    let mut worst = 0.0f64;
    for rh in rendered {
        let rp = on_plane(rh)?;
        let found = obs.iter().enumerate().find_map(|(k, oh)| {
            let op = on_plane(oh)?;
            let d = (op.centre_m[0] - rp.centre_m[0]).hypot(op.centre_m[1] - rp.centre_m[1]);
            (!used[k] && d <= params.hole_position_tolerance_m).then_some((k, op))
        });
        let Some((k, op)) = found else {
            if rh.area_px >= SHAPED_HOLE_FACTOR * min {
                return None;
            }
            continue;
        };
        used[k] = true;
        // a sliver (a ring seen edge-on shows one) has a place but no meaningful shape
        if rh.area_px.min(obs[k].area_px) < SHAPED_HOLE_FACTOR * min {
            continue;
        }
        // the rim's sub-pixel noise moves a thin hole's area by more than a round one's
        let area_tolerance = params
            .hole_area_tolerance
            .max(HOLE_RIM_OFFSET_PX * ellipse_perimeter_px(rh) / rh.area_px);
        let area = (op.area_m2 / rp.area_m2 - 1.0).abs() / area_tolerance;
        let round = (op.roundness() - rp.roundness()).abs() / params.hole_roundness_tolerance;
        worst = worst.max(area).max(round);
    }
    obs.iter()
        .zip(&used)
        .all(|(o, u)| *u || o.area_px < SHAPED_HOLE_FACTOR * min)
        .then_some(worst)
}

/// The perimeter of the ellipse with the moments of `m` (Ramanujan's approximation), pixels:
/// a filled ellipse of semi-axes `a`, `b` has principal second moments `a^2 / 4`, `b^2 / 4`.
fn ellipse_perimeter_px(m: &Moments) -> f64 {
    let [uu, uv, vv] = m.cov_px2;
    let mean = 0.5 * (uu + vv);
    let d = (0.25 * (uu - vv) * (uu - vv) + uv * uv).sqrt();
    let (a, b) = (
        2.0 * (mean + d).max(0.0).sqrt(),
        2.0 * (mean - d).max(0.0).sqrt(),
    );
    std::f64::consts::PI * (3.0 * (a + b) - ((3.0 * a + b) * (a + 3.0 * b)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ellipse(a: f64, b: f64) -> Moments {
        Moments {
            area_px: std::f64::consts::PI * a * b,
            centre_px: [0.0, 0.0],
            cov_px2: [a * a / 4.0, 0.0, b * b / 4.0],
        }
    }

    #[test]
    fn the_perimeter_of_a_circle_and_of_an_ellipse_from_their_moments() {
        let r = 7.0;
        assert!((ellipse_perimeter_px(&ellipse(r, r)) - std::f64::consts::TAU * r).abs() < 1e-9);
        // semi-axes 10 and 5: the perimeter is 48.4422 (the complete elliptic integral)
        assert!((ellipse_perimeter_px(&ellipse(10.0, 5.0)) - 48.4422).abs() < 1e-3);
        // turned by 30 degrees, the same
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let (l1, l2) = (25.0, 6.25);
        let turned = Moments {
            cov_px2: [
                c * c * l1 + s * s * l2,
                c * s * (l1 - l2),
                s * s * l1 + c * c * l2,
            ],
            ..ellipse(10.0, 5.0)
        };
        assert!((ellipse_perimeter_px(&turned) - 48.4422).abs() < 1e-3);
    }
}
