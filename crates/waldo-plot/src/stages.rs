//! The figures of waldo's stages, from plain data (the commands that produce the data
//! call these and write the SVG beside their other outputs):
//!
//! - [`calibration_plot`]: closure per pose and each parameter's deviation in units of
//!   its well radius ρ (Sec. 4.2, App. B);
//! - [`separation_plot`]: the rod test of Figure 4-2 (calculated vs actual separation,
//!   one standard deviation error bars, regression through the origin);
//! - [`trajectory_plot`]: tracked vs true object trajectory per axis, as Figure 6-7;
//! - [`robot_reproduction_plot`]: the robot's fingertip paths and its reproduction of
//!   the demonstrated motion, planned vs executed (Ch. 7).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use waldo_scene::{unit_quaternion, TrajectoryErrors};

use crate::figure::{Figure, LegendAt, Panel, Reference, Series, Style};
use crate::svg::Svg;

/// One object pose at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    pub t: f64,
    pub pose: Isometry3<f64>,
}

impl PoseSample {
    /// A sample from a position (mm) and an orientation quaternion [w, x, y, z] of any
    /// finite scale ([`waldo_scene::unit_quaternion`]); a zero or non-finite quaternion
    /// is drawn as the identity.
    pub fn new(t: f64, position: [f64; 3], quaternion: [f64; 4]) -> Self {
        let rotation = unit_quaternion(quaternion).unwrap_or_else(|_| UnitQuaternion::identity());
        PoseSample { t, pose: Isometry3::from_parts(Translation3::from(Vector3::from(position)), rotation) }
    }
}

/// The errors of `tracked` against `truth` ([`waldo_scene::compare`], as `waldo track
/// --truth` reports them); `None` when either is empty.
fn trajectory_errors(tracked: &[PoseSample], truth: &[PoseSample]) -> Option<TrajectoryErrors> {
    if tracked.is_empty() || truth.is_empty() {
        return None;
    }
    let poses = |s: &[PoseSample]| s.iter().map(|p| p.pose).collect::<Vec<_>>();
    Some(waldo_scene::compare(&poses(tracked), &poses(truth)))
}

/// Root mean square of the finite values (NaN for none).
fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v.filter(|x| x.is_finite()) {
        s += x * x;
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        (s / n as f64).sqrt()
    }
}

fn fmt_err(v: f64, unit: &str) -> String {
    if v.is_finite() {
        format!("RMS error {:.2} {unit}", v)
    } else {
        String::new()
    }
}

/// Figure 6-7: the object's centre (x, y, z, mm) and rotation (about the base x, y, z
/// axes since the first sample, rad) against time, tracked and true. Either may be
/// empty (a session without ground truth plots the tracked trajectory alone). Panel
/// titles carry the RMS error per axis when both are present.
pub fn trajectory_plot(title: &str, tracked: &[PoseSample], truth: &[PoseSample]) -> Svg {
    let errors = trajectory_errors(tracked, truth);
    // Rotations are drawn relative to the first pose (truth's when present), in the
    // base frame: the rotation vector of q(t) · q(0)⁻¹.
    let q0 = truth.first().or(tracked.first()).map(|s| s.pose.rotation).unwrap_or_else(UnitQuaternion::identity);
    let rotvec = |s: &PoseSample| (s.pose.rotation * q0.inverse()).scaled_axis();
    let axes = ["x", "y", "z"];
    let mut fig = Figure::new(title, 2).panel_size(470.0, 230.0);
    for k in 0..6 {
        let (pos, a) = (k % 2 == 0, k / 2);
        let (name, unit) =
            if pos { (format!("centre {}", axes[a]), "mm") } else { (format!("rotation about {}", axes[a]), "rad") };
        let err = errors.map(|e| if pos { e.rms_mm[a] } else { f64::NAN }).unwrap_or(f64::NAN);
        let ptitle = if err.is_finite() { format!("{name}: {}", fmt_err(err, unit)) } else { name.clone() };
        let mut p = Panel::new(
            &ptitle,
            "t (s)",
            &format!("{} ({unit})", if pos { axes[a].to_string() } else { format!("r{}", axes[a]) }),
        );
        let series = |samples: &[PoseSample]| -> Vec<(f64, f64)> {
            samples.iter().map(|s| (s.t, if pos { s.pose.translation.vector[a] } else { rotvec(s)[a] })).collect()
        };
        if !truth.is_empty() {
            p.series.push(Series::line("true", series(truth), Style::named("#222").width(1.4)));
        }
        if !tracked.is_empty() {
            p.series.push(Series::line("tracked", series(tracked), Style::color(1).width(1.2)));
        }
        if !pos {
            p.y_include = vec![0.0];
        }
        p.legend = if k == 0 { LegendAt::TopRight } else { LegendAt::None };
        fig.panels.push(p);
    }
    if let Some(e) = errors {
        fig.title = format!("{title} — centre RMS {:.2} mm, rotation RMS {:.3} rad", e.rms_all_mm, e.rms_rad);
    }
    fig.render()
}

/// The closure of one calibration pose: the distance between the thumb tip and its
/// `pair` tip under the fitted profile (mm).
#[derive(Debug, Clone, PartialEq)]
pub struct ClosureRow {
    /// The finger touching the thumb (`index`, `middle`, `ring`).
    pub pair: String,
    pub closure_mm: f64,
}

/// One set of parameter deviations in units of ρ, one per name of the figure's
/// parameter list (e.g. "fitted − start", "fitted − truth").
#[derive(Debug, Clone, PartialEq)]
pub struct Deviations {
    pub label: String,
    pub values_rho: Vec<f64>,
}

/// Calibration quality: closure per pose (row order, coloured by pair, with each pair's
/// RMS) and each free parameter's deviation in units of its well radius ρ, with the
/// well radius (±1 ρ) and the "pressed" threshold (±0.9 ρ) drawn.
pub fn calibration_plot(title: &str, rows: &[ClosureRow], params: &[String], deviations: &[Deviations]) -> Svg {
    let width = (params.len() as f64 * 15.0 + 120.0).max(960.0);
    let mut fig = Figure::new(title, 1).panel_size(width, 320.0);

    let mut closure = Panel::new("closure per pose", "pose (row of the recording)", "|d_thumb − d_pair| (mm)");
    let mut pairs: Vec<&str> = Vec::new();
    for r in rows {
        if !pairs.contains(&r.pair.as_str()) {
            pairs.push(&r.pair);
        }
    }
    for (k, pair) in pairs.iter().enumerate() {
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .enumerate()
            .filter(|(_, r)| r.pair == *pair)
            .map(|(i, r)| ((i + 1) as f64, r.closure_mm))
            .collect();
        let r = rms(pts.iter().map(|p| p.1));
        let mut st = Style::color(k);
        st.marker = 2.2;
        closure.series.push(Series::points(&format!("thumb–{pair} (RMS {r:.2} mm)"), pts, st));
    }
    closure.y_include = vec![0.0];
    fig.panels.push(closure);

    let mut dev = Panel::new("parameter deviation in units of the well radius ρ", "", "deviation / ρ");
    dev.categories = Some(params.to_vec());
    // Room above and below the well radius, so its lines and labels show.
    dev.y_include = vec![-1.25, 1.25];
    for (k, d) in deviations.iter().enumerate() {
        dev.series.push(Series::bars(&d.label, d.values_rho.clone(), Style::color(k + 4)));
    }
    let well = Style::named("#d62728").dashed().width(1.0);
    let press = Style::named("#ff7f0e").dashed().width(0.8);
    dev.references = vec![
        Reference { y: 1.0, label: "+ρ (well radius)".into(), style: well.clone() },
        Reference { y: -1.0, label: "−ρ".into(), style: well },
        Reference { y: 0.9, label: String::new(), style: press.clone() },
        Reference { y: -0.9, label: String::new(), style: press },
    ];
    fig.panels.push(dev);
    fig.render()
}

/// The computed separations of one rod length: mean and standard deviation (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RodPoint {
    pub known_mm: f64,
    pub mean_mm: f64,
    pub sd_mm: f64,
}

/// One calibration's separation test: its rods and its regression slope through the
/// origin (calculated = slope · actual).
#[derive(Debug, Clone, PartialEq)]
pub struct SeparationSeries {
    pub label: String,
    pub rods: Vec<RodPoint>,
    pub slope: Option<f64>,
}

/// Figure 4-2: calculated against actual separation of the thumb and finger tips, one
/// series per calibration (e.g. full and offsets-only), error bars of one standard
/// deviation, each series' regression line through the origin, and the ideal y = x.
pub fn separation_plot(title: &str, series: &[SeparationSeries]) -> Svg {
    let mut p =
        Panel::new("calculated vs actual finger separation", "actual separation (mm)", "calculated separation (mm)");
    let max_known =
        series.iter().flat_map(|s| s.rods.iter().map(|r| r.known_mm)).filter(|v| v.is_finite()).fold(0.0f64, f64::max);
    let top = if max_known > 0.0 { max_known * 1.1 } else { 1.0 };
    p.series.push(Series::line(
        "ideal (calculated = actual)",
        vec![(0.0, 0.0), (top, top)],
        Style::named("#999").dashed().width(1.0),
    ));
    for (k, s) in series.iter().enumerate() {
        let pts = s.rods.iter().map(|r| (r.known_mm, r.mean_mm)).collect();
        let err = s.rods.iter().map(|r| r.sd_mm).collect();
        let mut st = Style::color(k);
        st.marker = 3.5;
        p.series.push(Series::points_with_errors(&s.label, pts, err, st));
        if let Some(slope) = s.slope.filter(|v| v.is_finite()) {
            p.series.push(Series::line(
                &format!("fit: {slope:.3} × actual"),
                vec![(0.0, 0.0), (top, slope * top)],
                Style::color(k).width(1.2),
            ));
        }
    }
    p.x_include = vec![0.0];
    p.y_include = vec![0.0];
    p.legend = LegendAt::TopLeft;
    Figure::new(title, 1).panel_size(620.0, 440.0).panel(p).render()
}

/// One robot fingertip's path in the robot's plane (mm), as planned and as executed.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerPath {
    pub finger: String,
    pub planned: Vec<(f64, f64)>,
    pub executed: Vec<(f64, f64)>,
}

/// One reproduced quantity against time (e.g. the object's x in the robot's plane, or
/// its rotation): what the demonstration did, what the program planned, and what the
/// robot did. Any of the three may be empty.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Channel {
    pub name: String,
    pub unit: String,
    /// (t, value) of the demonstration, brought into the robot's frame.
    pub demonstrated: Vec<(f64, f64)>,
    /// (t, value) the program plans (where the demonstration cannot be followed, the
    /// nearest feasible motion).
    pub planned: Vec<(f64, f64)>,
    /// (t, value) of the robot's (simulated or real) execution.
    pub executed: Vec<(f64, f64)>,
}

fn rms_between(a: &[(f64, f64)], b: &[(f64, f64)]) -> Option<f64> {
    (a.len() == b.len() && !a.is_empty())
        .then(|| rms(a.iter().zip(b).map(|(x, y)| x.1 - y.1)))
        .filter(|v| v.is_finite())
}

/// The robot's reproduction: fingertip paths in its plane (equal scales), then one
/// panel per channel — demonstrated (dark), planned (blue, dashed), executed (green) —
/// titled with the RMS difference of the execution (else the plan) from the
/// demonstration when they have the same number of samples.
pub fn robot_reproduction_plot(title: &str, paths: &[FingerPath], channels: &[Channel]) -> Svg {
    let mut fig = Figure::new(title, 2).panel_size(470.0, 300.0);
    let mut p = Panel::new("fingertip paths", "x (mm)", "y (mm)");
    p.equal_aspect = true;
    for (k, f) in paths.iter().enumerate() {
        p.series.push(Series::line(
            &format!("{} planned", f.finger),
            f.planned.clone(),
            Style::color(k).width(1.2).dashed(),
        ));
        p.series.push(Series::line(&format!("{} executed", f.finger), f.executed.clone(), Style::color(k).width(1.8)));
    }
    fig.panels.push(p);
    for c in channels {
        let mut title = c.name.clone();
        let against = if c.executed.is_empty() { ("plan", &c.planned) } else { ("robot", &c.executed) };
        if let Some(r) = rms_between(against.1, &c.demonstrated) {
            title = format!("{}: {} vs demonstration RMS {:.2} {}", c.name, against.0, r, c.unit);
        }
        let mut p = Panel::new(&title, "t (s)", &format!("{} ({})", c.name, c.unit));
        p.series.push(Series::line("demonstrated", c.demonstrated.clone(), Style::named("#222").width(1.4)));
        p.series.push(Series::line("planned", c.planned.clone(), Style::color(0).width(1.4).dashed()));
        p.series.push(Series::line("robot", c.executed.clone(), Style::color(2).width(1.6)));
        fig.panels.push(p);
    }
    fig.render()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternions_of_any_scale_make_a_sample() {
        let h = std::f64::consts::FRAC_PI_4;
        for k in [1e-200, 1e-20, 1.0, 1e160, 1e200, f64::MAX] {
            let s = PoseSample::new(0.0, [0.0; 3], [k * h.cos(), 0.0, k * h.sin(), 0.0]);
            // A quarter turn about y at any scale.
            let v = s.pose.rotation.scaled_axis();
            assert!((v.y - std::f64::consts::FRAC_PI_2).abs() < 1e-12 && v.x.abs() < 1e-12, "{k}: {v:?}");
        }
        assert_eq!(PoseSample::new(0.0, [0.0; 3], [0.0; 4]).pose.rotation, UnitQuaternion::identity());
    }

    #[test]
    fn errors_of_identical_trajectories_are_zero() {
        let s: Vec<PoseSample> =
            (0..10).map(|i| PoseSample::new(i as f64, [i as f64, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0])).collect();
        let e = trajectory_errors(&s, &s).unwrap();
        assert_eq!(e.rms_all_mm, 0.0);
        assert!(e.rms_rad.abs() < 1e-12);
        assert!(trajectory_errors(&[], &s).is_none());
    }
}
