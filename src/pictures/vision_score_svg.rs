//! The perception evaluation as a picture (`pickcell evaluate-vision --plot OUT.svg`): what
//! became of the parts (the paper's Table IV rows as bars) and the histograms of the
//! localisation errors of the correct identifications, with their p50 / p99 and the issue's
//! 0.5 mm / 0.5 deg bounds marked.

use std::fmt::Write;

use crate::sim::vision_score::VisionScore;

const W: f64 = 960.0;
const PANEL_H: f64 = 260.0;
const MARGIN: f64 = 60.0;
const BINS: usize = 40;

/// The SVG text of `score` (after [`VisionScore::finish`]).
pub fn vision_score_svg(score: &VisionScore) -> String {
    let mut s = String::new();
    let h = 3.0 * PANEL_H + 40.0;
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{MARGIN}" y="24" font-size="16">{} images, {} parts: {} identified, {} false, recall over settled {:.2} %</text>"#,
        score.images,
        score.parts,
        score.identified,
        score.false_identifications,
        100.0 * score.recall()
    );
    outcome_bars(&mut s, score, 40.0);
    let mm: Vec<f64> = score.position_errors_m.iter().map(|v| v * 1e3).collect();
    let deg: Vec<f64> = score
        .yaw_errors_rad
        .iter()
        .map(|v| v.to_degrees())
        .collect();
    histogram(
        &mut s,
        &mm,
        "position error, mm",
        0.5,
        40.0 + PANEL_H,
        (score.position_mm.p50, score.position_mm.p99),
    );
    histogram(
        &mut s,
        &deg,
        "yaw error, deg",
        0.5,
        40.0 + 2.0 * PANEL_H,
        (score.yaw_deg.p50, score.yaw_deg.p99),
    );
    s.push_str("</svg>\n");
    s
}

fn outcome_bars(s: &mut String, score: &VisionScore, top: f64) {
    let rows: Vec<(&str, usize)> = score
        .by_outcome
        .iter()
        .map(|(k, v)| (k.as_str(), *v))
        .collect();
    let max = rows.iter().map(|r| r.1).max().unwrap_or(1).max(1) as f64;
    let bar_h = ((PANEL_H - 40.0) / rows.len().max(1) as f64).min(24.0);
    let x0 = MARGIN + 140.0;
    let span = W - x0 - MARGIN - 80.0;
    for (i, (name, n)) in rows.iter().enumerate() {
        let y = top + 20.0 + i as f64 * bar_h;
        let w = span * *n as f64 / max;
        let colour = match *name {
            "identified" => "#28b43c",
            "false" => "#e02020",
            _ => "#8a8a8a",
        };
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="end">{name}</text><rect x="{x0}" y="{}" width="{w:.1}" height="{:.1}" fill="{colour}"/><text x="{}" y="{}">{n}</text>"#,
            x0 - 6.0,
            y + bar_h * 0.7,
            y + 2.0,
            bar_h - 4.0,
            x0 + w + 6.0,
            y + bar_h * 0.7
        );
    }
}

fn histogram(s: &mut String, values: &[f64], label: &str, bound: f64, top: f64, p: (f64, f64)) {
    let hi = values.iter().copied().fold(bound, f64::max).max(1e-9) * 1.05;
    let mut bins = [0usize; BINS];
    for v in values {
        let k = ((v / hi) * BINS as f64).floor() as usize;
        bins[k.min(BINS - 1)] += 1;
    }
    let max = bins.iter().copied().max().unwrap_or(1).max(1) as f64;
    let (x0, y0) = (MARGIN, top + PANEL_H - 40.0);
    let (pw, ph) = (W - 2.0 * MARGIN, PANEL_H - 70.0);
    let bw = pw / BINS as f64;
    for (k, n) in bins.iter().enumerate() {
        let bh = ph * *n as f64 / max;
        let _ = writeln!(
            s,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{bh:.1}" fill="#3c78d8"/>"##,
            x0 + k as f64 * bw,
            y0 - bh,
            (bw - 1.0).max(0.5)
        );
    }
    let x = |v: f64| x0 + pw * v / hi;
    let _ = writeln!(
        s,
        r#"<line x1="{x0}" y1="{y0}" x2="{}" y2="{y0}" stroke="black"/><text x="{x0}" y="{}">{label}: {} values, p50 {:.3}, p99 {:.3}; 0 to {hi:.3}</text>"#,
        x0 + pw,
        y0 + 20.0,
        values.len(),
        p.0,
        p.1
    );
    for (v, colour, name) in [
        (p.0, "#555555", "p50"),
        (p.1, "#000000", "p99"),
        (bound, "#e02020", "bound"),
    ] {
        if v.is_finite() {
            let _ = writeln!(
                s,
                r#"<line x1="{0:.1}" y1="{1}" x2="{0:.1}" y2="{y0}" stroke="{colour}" stroke-dasharray="4 3"/><text x="{0:.1}" y="{2}" fill="{colour}">{name}</text>"#,
                x(v),
                y0 - ph,
                y0 - ph - 4.0
            );
        }
    }
}
