#!/usr/bin/env python3
"""OpenCV peer of pickcell's vision::segment on the frames of `examples/write_frames.rs`.

For each DIR/frame_K.png: recomputes the threshold rule independently in numpy (Otsu split of
the histogram, 5-level box-smoothed mode above it = backlight, level = floor(0.5 * backlight),
dark <=> grey <= level), also with OpenCV's own Otsu level as the split, then runs
cv2.threshold(THRESH_BINARY_INV) + cv2.connectedComponentsWithStats (8-connectivity) and
checks against DIR/frame_K.blobs.json (written by pickcell): same level, same blob count,
and per blob the same area, inclusive box and centroid (OpenCV's + 0.5, pixel centres) to
1e-9. Then times the OpenCV pipeline (calcHist, level, threshold, components with stats).

usage: vision_peer.py [DIR] [--reps 20] [--threads 1]
"""
import argparse, glob, json, os, sys, time
import numpy as np, cv2

ap = argparse.ArgumentParser()
ap.add_argument("dir", nargs="?", default="target/frames")
ap.add_argument("--reps", type=int, default=20)
ap.add_argument("--threads", type=int, default=1)
a = ap.parse_args()
cv2.setNumThreads(a.threads)


def level_from_hist(hist, split=None):
    hist = np.asarray(hist, dtype=np.float64).ravel()
    if split is None:  # Otsu, first maximum of the between-class variance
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


def ocv(img, level):
    _, bw = cv2.threshold(img, level, 255, cv2.THRESH_BINARY_INV)
    return cv2.connectedComponentsWithStats(bw, connectivity=8, ltype=cv2.CV_32S)


frames = sorted(glob.glob(os.path.join(a.dir, "frame_*.png")))
if not frames:
    sys.exit(f"no frames in {a.dir}: cargo run --release --example write_frames -- {a.dir}")
print(f"cv2 {cv2.__version__}, threads {cv2.getNumThreads()}, {len(frames)} frames")
all_ok = True
for f in frames:
    img = cv2.imread(f, cv2.IMREAD_UNCHANGED)
    ours = json.load(open(f[:-4] + ".blobs.json"))
    hist = np.bincount(img.ravel(), minlength=256)
    backlight, level = level_from_hist(hist)
    otsu_cv, _ = cv2.threshold(img, 0, 255, cv2.THRESH_BINARY_INV | cv2.THRESH_OTSU)
    b2, level2 = level_from_hist(hist, split=int(otsu_cv))
    n, lab, st, cen = ocv(img, level)
    theirs = sorted(
        (int(st[i, cv2.CC_STAT_AREA]),
         (int(st[i, 0]), int(st[i, 1]), int(st[i, 0] + st[i, 2] - 1), int(st[i, 1] + st[i, 3] - 1)),
         (cen[i, 0] + 0.5, cen[i, 1] + 0.5))
        for i in range(1, n))
    mine = sorted((b["area"], tuple(b["bbox"]), tuple(b["centroid"])) for b in ours["blobs"])
    same_count = len(theirs) == len(mine)
    max_dc, bad = 0.0, 0
    for t, m in zip(theirs, mine):
        if t[0] != m[0] or t[1] != m[1]:
            bad += 1
        max_dc = max(max_dc, abs(t[2][0] - m[2][0]), abs(t[2][1] - m[2][1]))
    ok = (level == ours["level"] and backlight == ours["backlight"] and level2 == level
          and same_count and bad == 0 and max_dc <= 1e-9)
    all_ok &= ok
    print(f"{os.path.basename(f)}: backlight ours {ours['backlight']} numpy {backlight} "
          f"(cv2-Otsu split {int(otsu_cv)} -> {b2}), level ours {ours['level']} numpy {level}; "
          f"blobs ours {len(mine)} cv2 {len(theirs)}, area/box mismatches {bad}, "
          f"max |centroid diff| {max_dc:.2e} px -> {'AGREE' if ok else 'DIFFER'}")

imgs = [cv2.imread(f, cv2.IMREAD_UNCHANGED) for f in frames]
levels = {id(im): level_from_hist(np.bincount(im.ravel(), minlength=256))[1] for im in imgs}


def pipeline(img):
    h = cv2.calcHist([img], [0], None, [256], [0, 256])
    _, level = level_from_hist(h)
    return ocv(img, level)


for name, fn in [("calcHist+level+threshold+connectedComponentsWithStats(8)", pipeline),
                 ("threshold+connectedComponentsWithStats(8) only", lambda im: ocv(im, levels[id(im)]))]:
    for im in imgs:
        fn(im)
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(a.reps):
            for im in imgs:
                fn(im)
        best = min(best, (time.perf_counter() - t) / (a.reps * len(imgs)))
    print(f"opencv {name}: {best * 1e3:.3f} ms per frame (best of 5 x {a.reps} x {len(imgs)} frames)")
sys.exit(0 if all_ok else 1)
