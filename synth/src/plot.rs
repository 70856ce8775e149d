//! SVG figures of simulation runs, as in the paper's Figs. 5, 7, 8 and 9: the tip path and
//! the reference in the xy and xz planes, the tracking error over time, and the tendon
//! speeds over time, each controller in its own colour.
//!
//! A small writer of its own (polylines, axes, ticks, labels) rather than a plotting crate:
//! the output is plain SVG 1.1 text, needs no fonts at build time, and is byte-identical
//! for the same runs.

use std::fmt::Write as _;

use crate::sim::Outcome;
use crate::sim::arm::ArmSample;

/// One controller's colour, by index.
const COLOURS: [&str; 8] = [
    "#1f77b4", "#000000", "#17becf", "#e377c2", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
];

const PANEL_W: f64 = 420.0;
const PANEL_H: f64 = 300.0;
const MARGIN: f64 = 55.0;

/// A series: `(x, y)` points, a colour, and whether it is dashed.
type Series = (Vec<(f64, f64)>, &'static str, bool);

/// A panel: a title, axis labels, and its series.
struct Panel<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    series: Vec<Series>,
}

fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

fn fmt_tick(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn panel(out: &mut String, p: &Panel<'_>, ox: f64, oy: f64) {
    let pts = p.series.iter().flat_map(|(s, _, _)| s.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in pts.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    if !(x0.is_finite() && y0.is_finite()) {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad = |a: f64, b: f64| {
        let d = (b - a).abs().max(1e-9) * 0.05;
        (a - d, b + d)
    };
    let ((x0, x1), (y0, y1)) = (pad(x0, x1), pad(y0, y1));
    let (w, h) = (PANEL_W - 1.5 * MARGIN, PANEL_H - 1.6 * MARGIN);
    let (left, top) = (ox + MARGIN, oy + 0.6 * MARGIN);
    let sx = |x: f64| left + (x - x0) / (x1 - x0) * w;
    let sy = |y: f64| top + h - (y - y0) / (y1 - y0) * h;
    let _ = writeln!(
        out,
        r##"<rect x="{left:.1}" y="{top:.1}" width="{w:.1}" height="{h:.1}" fill="none" stroke="#888"/>"##
    );
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="13">{}</text>"#,
        left + w / 2.0,
        top - 8.0,
        escape(p.title)
    );
    for t in nice_ticks(x0, x1) {
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="10">{}</text>"#,
            sx(t),
            top + h + 14.0,
            fmt_tick(t)
        );
    }
    for t in nice_ticks(y0, y1) {
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="end" font-size="10">{}</text>"#,
            left - 4.0,
            sy(t) + 3.0,
            fmt_tick(t)
        );
    }
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="11">{}</text>"#,
        left + w / 2.0,
        top + h + 30.0,
        escape(p.x_label)
    );
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="11" transform="rotate(-90 {:.1} {:.1})">{}</text>"#,
        left - 42.0,
        top + h / 2.0,
        left - 42.0,
        top + h / 2.0,
        escape(p.y_label)
    );
    for (s, colour, dashed) in &p.series {
        let points: Vec<String> = s
            .iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|(x, y)| format!("{:.1},{:.1}", sx(*x), sy(*y)))
            .collect();
        let dash = if *dashed {
            r#" stroke-dasharray="5,4""#
        } else {
            ""
        };
        let _ = writeln!(
            out,
            r#"<polyline fill="none" stroke="{colour}" stroke-width="1.3"{dash} points="{}"/>"#,
            points.join(" ")
        );
    }
}

/// One recorded point of a run as the figure reads it.
#[derive(Debug, Clone, Copy)]
pub struct Point<'a> {
    /// Time (s).
    pub t: f64,
    /// Every section's end, section 1 first (`3 S`; the tip alone for one section).
    pub eta: &'a [f64],
    /// The reference, of the same size.
    pub eta_r: &'a [f64],
    /// The tendon speeds (m/s).
    pub speeds: &'a [f64],
}

/// One controller's run: its name and its recorded points.
#[derive(Debug, Clone)]
pub struct Trace<'a> {
    /// The controller's name (the legend).
    pub name: &'a str,
    /// Its points, in time order.
    pub points: Vec<Point<'a>>,
}

/// The figure for `runs` (each recorded), titled `title`.
pub fn figure(title: &str, runs: &[Outcome]) -> String {
    let traces: Vec<Trace<'_>> = runs
        .iter()
        .map(|o| Trace {
            name: &o.controller,
            points: (o.trajectory.iter())
                .map(|s| Point {
                    t: s.t,
                    eta: &s.eta,
                    eta_r: &s.eta_r,
                    speeds: &s.u_dot,
                })
                .collect(),
        })
        .collect();
    figure_of(title, &traces)
}

/// The figure of an arm's runs, each its name and its ticks, titled `title`.
pub fn arm_figure(title: &str, runs: &[(&str, &[ArmSample])]) -> String {
    let traces: Vec<Trace<'_>> = runs
        .iter()
        .map(|(name, ticks)| Trace {
            name,
            points: (ticks.iter())
                .map(|s| Point {
                    t: s.t,
                    eta: &s.eta,
                    eta_r: &s.eta_r,
                    speeds: &s.speeds,
                })
                .collect(),
        })
        .collect();
    figure_of(title, &traces)
}

/// The paths in the plane of coordinates `a`, `b` of every section's end: each run's in
/// its colour, then (with `reference`) the first run's references dashed.
fn paths(runs: &[Trace<'_>], (a, b): (usize, usize), reference: bool) -> Vec<Series> {
    let ends = runs
        .first()
        .and_then(|r| r.points.first())
        .map_or(1, |p| p.eta.len() / 3);
    // The end's path (`eta`), or its reference's (`eta_r`).
    let along = |r: &Trace<'_>, end: usize, of_reference: bool| -> Vec<(f64, f64)> {
        let at = |p: &Point<'_>, i: usize| {
            let v = if of_reference { p.eta_r } else { p.eta };
            v.get(3 * end + i).copied().unwrap_or(f64::NAN)
        };
        r.points.iter().map(|p| (at(p, a), at(p, b))).collect()
    };
    let mut v: Vec<Series> = Vec::new();
    for (k, r) in runs.iter().enumerate() {
        for end in 0..ends {
            v.push((along(r, end, false), colour(k), false));
        }
    }
    if reference && let Some(r) = runs.first() {
        for end in 0..ends {
            v.push((along(r, end, true), "#2ca02c", true));
        }
    }
    v
}

/// One controller's colour, by index.
fn colour(k: usize) -> &'static str {
    COLOURS[k % COLOURS.len()]
}

/// The figure for `runs`, titled `title`: the paths of every section's end in the xy and
/// xz planes (the tip alone for one section), the tracking error `|eta - eta_r|` over time
/// and every tendon's speed over time.
pub fn figure_of(title: &str, runs: &[Trace<'_>]) -> String {
    let error = runs
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let pts = (r.points.iter())
                .map(|p| {
                    let e: f64 = (p.eta.iter().zip(p.eta_r))
                        .map(|(x, y)| (x - y).powi(2))
                        .sum();
                    (p.t, e.sqrt())
                })
                .collect();
            (pts, colour(k), false)
        })
        .collect();
    let speeds = runs
        .iter()
        .enumerate()
        .flat_map(|(k, r)| {
            let tendons = r.points.first().map_or(0, |p| p.speeds.len());
            (0..tendons).map(move |i| {
                let pts = r.points.iter().map(|p| (p.t, p.speeds[i])).collect();
                (pts, colour(k), i > 0)
            })
        })
        .collect();
    let several = runs
        .first()
        .and_then(|r| r.points.first())
        .is_some_and(|p| p.eta.len() > 3);
    let (xy, xz) = if several {
        (
            "section ends' paths, xy plane (reference dashed)",
            "section ends' paths, xz plane (reference dashed)",
        )
    } else {
        (
            "tip path, xy plane (reference dashed)",
            "tip path, xz plane (reference dashed)",
        )
    };
    let panels = [
        Panel {
            title: xy,
            x_label: "x (m)",
            y_label: "y (m)",
            series: paths(runs, (0, 1), true),
        },
        Panel {
            title: xz,
            x_label: "x (m)",
            y_label: "z (m)",
            series: paths(runs, (0, 2), true),
        },
        Panel {
            title: "tracking error |eta - eta_r|",
            x_label: "t (s)",
            y_label: "error (m)",
            series: error,
        },
        Panel {
            title: "tendon speeds u' (tendon 1 solid)",
            x_label: "t (s)",
            y_label: "u' (m/s)",
            series: speeds,
        },
    ];
    let legend_h = 18.0 * runs.len() as f64 + 10.0;
    let (width, height) = (2.0 * PANEL_W, 2.0 * PANEL_H + 30.0 + legend_h);
    let mut out = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" viewBox=\"0 0 {width:.0} {height:.0}\" font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="20" text-anchor="middle" font-size="15">{}</text>"#,
        width / 2.0,
        escape(title)
    );
    for (k, p) in panels.iter().enumerate() {
        let (ox, oy) = ((k % 2) as f64 * PANEL_W, 30.0 + (k / 2) as f64 * PANEL_H);
        panel(&mut out, p, ox, oy);
    }
    for (k, o) in runs.iter().enumerate() {
        let y = 2.0 * PANEL_H + 40.0 + 18.0 * k as f64;
        let _ = writeln!(
            out,
            r#"<line x1="60" y1="{y:.1}" x2="90" y2="{y:.1}" stroke="{}" stroke-width="2"/><text x="96" y="{:.1}" font-size="11">{}</text>"#,
            colour(k),
            y + 4.0,
            escape(o.name)
        );
    }
    out.push_str("</svg>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        let t = nice_ticks(0.013, 0.077);
        assert!(t.len() >= 3 && t.len() <= 7, "{t:?}");
        assert!(t.iter().all(|v| (0.013..=0.077).contains(v)));
        assert_eq!(fmt_tick(0.02), "0.02");
        assert_eq!(fmt_tick(-0.0), "0");
    }
}
