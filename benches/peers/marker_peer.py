#!/usr/bin/env python3
"""OpenCV peer of pickcell's segment + vision::markers::find_markers on the frames of
`examples/write_marker_frames.rs` (camera mount off its nominal pose, anti-aliased, blurred,
exposure 0.7-1.2, vignetting and noise; 10 parts).

Per DIR/frame_K.png, with DIR/frame_K.markers.json (camera K and D, marker layout, the
priors pickcell uses too: each marker's nominal projection, search radius and expected area,
and the truth: the true projections of the marker centres and the true T_table_camera):

  1. cv2.calcHist + the same backlight level rule as vision_peer.py (numpy),
  2. cv2.threshold(THRESH_BINARY_INV) + cv2.connectedComponentsWithStats(8),
  3. the marker step: per marker, the nearest component within the search radius that is not
     on the border, has the expected area (+-30 %), a box aspect <= 1.3 and fills
     >= 0.7 of its box (a disc fills pi/4); its sub-pixel centre by cv2.moments of the
     coverage (B - I) / (B - D) clipped to [0, 1] over its box grown by 8 px (B = median of
     the ROI's border, D = median of the component's pixels);
     then cv2.undistortPoints + cv2.findHomography (4 points, DLT + LM) and the camera pose
     by cv2.solvePnP(SOLVEPNP_IPPE) + cv2.solvePnPRefineLM through the distortion.

Reports OpenCV's centre accuracy (grey-level moments, and the plain component centroid)
against the truth, next to pickcell's (from the JSON), the reprojection error of OpenCV's pose
over table points at 0-20 mm, and times steps 1-3 single-threaded (best of 5 repeats).

usage: marker_peer.py [DIR] [--reps 20] [--threads 1]
"""
import argparse, glob, json, os, sys, time
import numpy as np, cv2

ap = argparse.ArgumentParser()
ap.add_argument("dir", nargs="?", default="target/marker_frames")
ap.add_argument("--reps", type=int, default=20)
ap.add_argument("--threads", type=int, default=1)
a = ap.parse_args()
cv2.setNumThreads(a.threads)


def level_from_hist(hist):
    """vision_peer.py's rule: Otsu split, 5-level box-smoothed mode above it, half of it."""
    hist = np.asarray(hist, dtype=np.float64).ravel()
    lv = np.arange(256.0)
    n0 = np.cumsum(hist)[:255]; s0 = np.cumsum(hist * lv)[:255]
    n1 = hist.sum() - n0; s1 = (hist * lv).sum() - s0
    ok = (n0 > 0) & (n1 > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        var = np.where(ok, n0 * n1 * (s0 / n0 - s1 / n1) ** 2, -1.0)
    split = int(np.argmax(var)) if ok.any() else -1
    smooth = np.convolve(hist, np.ones(5), mode="same")
    cand = np.where((np.arange(256) > split) & (hist > 0), smooth, -1.0)
    backlight = int(np.argmax(cand))
    return backlight, int(np.floor(0.5 * backlight))


def components(img):
    h = cv2.calcHist([img], [0], None, [256], [0, 256])
    _, level = level_from_hist(h)
    _, bw = cv2.threshold(img, level, 255, cv2.THRESH_BINARY_INV)
    return cv2.connectedComponentsWithStats(bw, connectivity=8, ltype=cv2.CV_32S)


def markers(img, cc, meta):
    n, lab, st, cen = cc
    H, W = img.shape
    x, y, w, h, area = st[:, 0], st[:, 1], st[:, 2], st[:, 3], st[:, 4]
    border = (x == 0) | (y == 0) | (x + w == W) | (y + h == H)
    out, cc_out = [], []
    for p in meta["priors"]:
        q = np.array(p["nominal_px"]); d = np.hypot(cen[:, 0] + 0.5 - q[0], cen[:, 1] + 0.5 - q[1])
        ok = ((d <= p["search_radius_px"]) & ~border & (np.abs(area / p["area_px"] - 1) <= 0.3)
              & (np.maximum(w, h) <= 1.3 * np.minimum(w, h)) & (area >= 0.7 * w * h))
        ok[0] = False
        if not ok.any():
            return None
        i = int(np.argmin(np.where(ok, d, np.inf)))
        m = 8
        x0, y0 = max(x[i] - m, 0), max(y[i] - m, 0)
        x1, y1 = min(x[i] + w[i] + m, W), min(y[i] + h[i] + m, H)
        roi = img[y0:y1, x0:x1].astype(np.float32)
        ring = np.concatenate([roi[0], roi[-1], roi[:, 0], roi[:, -1]])
        B = float(np.median(ring)); D = float(np.median(roi[lab[y0:y1, x0:x1] == i]))
        cov = np.clip((B - roi) / (B - D), 0.0, 1.0)
        mo = cv2.moments(cov)
        out.append((x0 + mo["m10"] / mo["m00"] + 0.5, y0 + mo["m01"] / mo["m00"] + 0.5))
        cc_out.append((cen[i, 0] + 0.5, cen[i, 1] + 0.5))
    return np.array(out), np.array(cc_out)


def pose(centres, meta):
    K = np.array(meta["k"]).reshape(3, 3); Dd = np.array(meta["d"])
    tbl = np.array(meta["markers_table_m"], np.float64)
    # the centres are in pickcell's pixel coordinates (pixel u's centre at u + 0.5), the ones
    # K was written for: cv2's formulas are the same, so they go in unchanged (OpenCV's own
    # component centroids and moments, centre at u, got + 0.5 above)
    px = centres.reshape(-1, 1, 2).astype(np.float64)
    und = cv2.undistortPoints(px, K, Dd, P=K).reshape(-1, 2)
    Hm, _ = cv2.findHomography(und, tbl, 0)
    obj = np.hstack([tbl, np.zeros((4, 1))])
    ok, rvec, tvec = cv2.solvePnP(obj, px, K, Dd, flags=cv2.SOLVEPNP_IPPE)
    rvec, tvec = cv2.solvePnPRefineLM(obj, px, K, Dd, rvec, tvec)
    return Hm, rvec, tvec


def step(img, meta):
    cc = components(img)
    found = markers(img, cc, meta)
    if found is None:
        return None
    return found, pose(found[0], meta)


frames = sorted(glob.glob(os.path.join(a.dir, "frame_*.png")))
if not frames:
    sys.exit(f"no frames in {a.dir}: cargo run --release --example write_marker_frames -- {a.dir}")
print(f"cv2 {cv2.__version__}, threads {cv2.getNumThreads()}, {len(frames)} frames")
imgs = [cv2.imread(f, cv2.IMREAD_UNCHANGED) for f in frames]
metas = [json.load(open(f[:-4] + ".markers.json")) for f in frames]

grid = np.array([[-0.19 + 0.38 * i / 8, -0.14 + 0.28 * j / 6, z]
                 for i in range(9) for j in range(7) for z in (0.0, 0.01, 0.02)])
errs = {"opencv moments": [], "opencv CC centroid": [], "pickcell": []}
reproj = []
for f, img, meta in zip(frames, imgs, metas):
    r = step(img, meta)
    if r is None:
        print(f"{os.path.basename(f)}: OpenCV found no four markers"); continue
    (cm, cc), (Hm, rvec, tvec) = r
    truth = np.array(meta["true_markers_px"])
    for name, c in [("opencv moments", cm), ("opencv CC centroid", cc),
                    ("pickcell", np.array(meta["pickcell"]["markers_px"]))]:
        errs[name] += list(np.hypot(*(c - truth).T))
    K = np.array(meta["k"]).reshape(3, 3); Dd = np.array(meta["d"])
    T = np.linalg.inv(np.array(meta["true_t_table_camera"]))  # camera from table
    rt, _ = cv2.Rodrigues(T[:3, :3])
    pt, _ = cv2.projectPoints(grid, rt, T[:3, 3], K, Dd)
    pe, _ = cv2.projectPoints(grid, rvec, tvec, K, Dd)
    reproj.append(float(np.hypot(*(pt - pe).reshape(-1, 2).T).max()))
    print(f"{os.path.basename(f)}: max centre error opencv moments "
          f"{max(errs['opencv moments'][-4:]):.4f} px, CC centroid {max(errs['opencv CC centroid'][-4:]):.4f} px, "
          f"pickcell {max(errs['pickcell'][-4:]):.4f} px; opencv pose reprojection {reproj[-1]:.4f} px")
for name, e in errs.items():
    e = np.array(e)
    print(f"centre error {name:20s}: max {e.max():.4f} px, rms {np.sqrt((e ** 2).mean()):.4f} px over {len(e)} markers")
print(f"opencv pose (IPPE + LM) reprojection over table points 0-20 mm: max {max(reproj):.4f} px")


def best_of(fn):
    for img, meta in zip(imgs, metas):
        fn(img, meta)
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(a.reps):
            for img, meta in zip(imgs, metas):
                fn(img, meta)
        best = min(best, (time.perf_counter() - t) / (a.reps * len(imgs)))
    return best


ccs = [components(im) for im in imgs]
lv = {id(im): level_from_hist(np.bincount(im.ravel(), minlength=256))[1] for im in imgs}
cc_of = {id(im): c for im, c in zip(imgs, ccs)}
t_all = best_of(step)
t_hist = best_of(lambda im, m: level_from_hist(cv2.calcHist([im], [0], None, [256], [0, 256])))
t_cc = best_of(lambda im, m: cv2.connectedComponentsWithStats(
    cv2.threshold(im, lv[id(im)], 255, cv2.THRESH_BINARY_INV)[1], connectivity=8, ltype=cv2.CV_32S))
t_mk = best_of(lambda im, m: pose(markers(im, cc_of[id(im)], m)[0], m))
print(f"opencv calcHist+level+threshold+CC stats+markers+homography+pose: {t_all * 1e3:.3f} ms per frame "
      f"(best of 5 x {a.reps} x {len(imgs)} frames)")
print(f"opencv   calcHist+level: {t_hist * 1e3:.3f} ms; threshold+CC stats: {t_cc * 1e3:.3f} ms; "
      f"markers+homography+pose: {t_mk * 1e3:.3f} ms")
