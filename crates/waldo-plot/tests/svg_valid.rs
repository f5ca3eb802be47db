//! Every figure is well-formed XML, every number in it is finite, and every data mark
//! lies inside its panel's plot area (the axes cover the data).

use waldo_plot::*;

struct Checked {
    marks: usize,
    texts: Vec<String>,
}

fn numbers(s: &str) -> Vec<f64> {
    s.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse::<f64>().unwrap_or_else(|_| panic!("not a number: {t:?}")))
        .collect()
}

fn check(svg: &Svg) -> Checked {
    let text = svg.as_str();
    assert!(!text.contains("NaN") && !text.contains("inf"), "non-finite number in the SVG");
    let doc = roxmltree::Document::parse(text).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    // Clip rectangles by id.
    let mut clips = std::collections::HashMap::new();
    for n in doc.descendants().filter(|n| n.has_tag_name("clipPath")) {
        let r = n.children().find(|c| c.has_tag_name("rect")).expect("clip rect");
        let g = |a: &str| r.attribute(a).unwrap().parse::<f64>().unwrap();
        clips.insert(
            n.attribute("id").unwrap().to_string(),
            (g("x"), g("y"), g("x") + g("width"), g("y") + g("height")),
        );
    }
    // Every numeric attribute is finite.
    for n in doc.descendants().filter(|n| n.is_element()) {
        for a in n.attributes() {
            if matches!(
                a.name(),
                "x" | "y" | "x1" | "y1" | "x2" | "y2" | "cx" | "cy" | "r" | "width" | "height" | "points"
            ) {
                for v in numbers(a.value()) {
                    assert!(v.is_finite(), "{}={}", a.name(), a.value());
                }
            }
        }
    }
    let mut marks = 0;
    for g in doc.descendants().filter(|n| n.has_tag_name("g")) {
        let Some(cp) = g.attribute("clip-path") else { continue };
        let id = cp.trim_start_matches("url(#").trim_end_matches(')');
        let (x0, y0, x1, y1) = clips[id];
        let inside = |x: f64, y: f64| x >= x0 - 0.6 && x <= x1 + 0.6 && y >= y0 - 0.6 && y <= y1 + 0.6;
        for m in g.children().filter(|n| n.is_element()) {
            match m.tag_name().name() {
                "polyline" => {
                    let v = numbers(m.attribute("points").unwrap());
                    for p in v.chunks(2) {
                        assert!(inside(p[0], p[1]), "polyline point {p:?} outside {:?}", (x0, y0, x1, y1));
                    }
                    marks += 1;
                }
                "circle" => {
                    let (x, y) =
                        (m.attribute("cx").unwrap().parse().unwrap(), m.attribute("cy").unwrap().parse().unwrap());
                    assert!(inside(x, y), "marker ({x}, {y}) outside");
                    marks += 1;
                }
                "rect" => {
                    let g = |a: &str| m.attribute(a).unwrap().parse::<f64>().unwrap();
                    assert!(inside(g("x"), g("y")) && inside(g("x") + g("width"), g("y") + g("height")), "bar outside");
                    marks += 1;
                }
                _ => {}
            }
        }
    }
    let texts =
        doc.descendants().filter(|n| n.has_tag_name("text")).filter_map(|n| n.text()).map(str::to_string).collect();
    Checked { marks, texts }
}

fn pose(t: f64, x: f64, ry: f64) -> PoseSample {
    let h = ry / 2.0;
    PoseSample::new(t, [x, 45.0 + 0.1 * t, -10.0 + 5.0 * (t * 0.7).sin()], [h.cos(), 0.0, h.sin(), 0.0])
}

#[test]
fn trajectory_plot_is_valid_and_reports_errors() {
    let truth: Vec<_> =
        (0..300).map(|i| i as f64 / 100.0).map(|t| pose(t, 60.0 + 10.0 * t.sin(), 0.3 * t.sin())).collect();
    let tracked: Vec<_> = truth.iter().map(|s| pose(s.t, s.pose.translation.x + 1.0, 0.3 * s.t.sin() + 0.02)).collect();
    let c = check(&trajectory_plot("Figure 6-7", &tracked, &truth));
    assert_eq!(c.marks, 12, "two lines in each of six panels");
    assert!(c.texts.iter().any(|t| t.contains("centre x: RMS error 1.00 mm")), "{:?}", c.texts);
    assert!(c.texts.iter().any(|t| t.contains("rotation about y")));
    // Either side alone still draws.
    assert_eq!(check(&trajectory_plot("t", &tracked, &[])).marks, 6);
    assert_eq!(check(&trajectory_plot("t", &[], &[])).marks, 0);
}

#[test]
fn calibration_plot_is_valid() {
    let rows: Vec<ClosureRow> = (0..240)
        .map(|i| ClosureRow {
            pair: ["index", "middle", "ring"][i / 80].into(),
            closure_mm: 2.0 + (i as f64 * 0.37).sin(),
        })
        .collect();
    let params: Vec<String> = (0..40).map(|i| format!("thumb.gain.p{i}")).collect();
    let devs = vec![
        Deviations {
            label: "fitted − start".into(),
            values_rho: (0..40).map(|i| (i as f64 * 0.3).sin() * 1.2).collect(),
        },
        Deviations {
            label: "fitted − truth".into(),
            values_rho: (0..40).map(|i| (i as f64 * 0.2).cos() * 0.3).collect(),
        },
    ];
    let c = check(&calibration_plot("calibration", &rows, &params, &devs));
    assert_eq!(c.marks, 240 + 80, "one marker per row and one bar per parameter and series");
    assert!(c.texts.iter().any(|t| t.starts_with("thumb–index (RMS")));
    assert!(c.texts.iter().any(|t| t == "thumb.gain.p39"));
}

#[test]
fn separation_plot_is_valid_and_includes_the_origin() {
    let full = SeparationSeries {
        label: "full calibration".into(),
        rods: [12.5, 25.5, 40.5, 50.0, 64.0]
            .iter()
            .map(|&k| RodPoint { known_mm: k, mean_mm: k * 1.02 + 0.5, sd_mm: 1.5 })
            .collect(),
        slope: Some(1.03),
    };
    let offsets = SeparationSeries { label: "offsets only".into(), slope: Some(0.8), ..full.clone() };
    let c = check(&separation_plot("Figure 4-2", &[full, offsets]));
    // Ideal line, two point series, two fits.
    assert_eq!(c.marks, 1 + 5 + 1 + 5 + 1);
    assert!(c.texts.iter().any(|t| t == "0"), "the axes start at 0");
    assert!(!c.texts.iter().any(|t| t.starts_with('-')), "and not below: {:?}", c.texts);
    assert!(c.texts.iter().any(|t| t == "fit: 1.030 × actual"));
}

#[test]
fn robot_plot_is_valid() {
    let path = |dx: f64| {
        (0..100)
            .map(|i| (dx + (i as f64 * 0.05).cos() * 20.0, 150.0 + (i as f64 * 0.05).sin() * 10.0))
            .collect::<Vec<_>>()
    };
    let paths = vec![
        FingerPath { finger: "left".into(), planned: path(-40.0), executed: path(-39.0) },
        FingerPath { finger: "right".into(), planned: path(40.0), executed: path(41.0) },
    ];
    let ch = Channel {
        name: "object x".into(),
        unit: "mm".into(),
        demonstrated: (0..100).map(|i| (i as f64 * 0.01, i as f64 * 0.1)).collect(),
        planned: (0..100).map(|i| (i as f64 * 0.01, i as f64 * 0.1 + 0.25)).collect(),
        executed: (0..100).map(|i| (i as f64 * 0.01, i as f64 * 0.1 + 0.5)).collect(),
    };
    let c = check(&robot_reproduction_plot("robot", &paths, &[ch]));
    assert_eq!(c.marks, 4 + 3);
    assert!(c.texts.iter().any(|t| t == "object x: robot vs demonstration RMS 0.50 mm"), "{:?}", c.texts);
}

#[test]
fn non_finite_input_is_skipped_not_written() {
    let mut p = Panel::new("gaps", "x", "y");
    p.series.push(Series::line(
        "l",
        vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (3.0, 4.0), (f64::INFINITY, 1.0)],
        Style::color(0),
    ));
    p.series.push(Series::points_with_errors(
        "p",
        vec![(0.0, f64::NAN), (1.0, 2.0)],
        vec![f64::NAN, 0.5],
        Style::color(1),
    ));
    p.series.push(Series::line("empty", vec![], Style::color(2)));
    let c = check(&Figure::new("gaps", 1).panel(p).render());
    // One line piece has two points (the others one); one marker.
    assert_eq!(c.marks, 2);
}

#[test]
fn labels_are_escaped_and_write_is_atomic() {
    let mut p = Panel::new("a < b & \"c\"", "x", "y");
    p.series.push(Series::line("<script>", vec![(0.0, 0.0), (1.0, 1.0)], Style::color(0)));
    let svg = Figure::new("t", 1).panel(p).render();
    let c = check(&svg);
    assert!(c.texts.iter().any(|t| t == "a < b & \"c\""));
    assert!(!svg.as_str().contains("<script>"));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plot.svg");
    svg.write(&path).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), svg.as_str());
    assert!(svg.write(&dir.path().join("missing/plot.svg")).is_err());
}

#[test]
fn long_series_are_thinned_to_what_shows() {
    // 30 000 noisy samples across one panel: a few points per pixel column are left,
    // and the extremes stay.
    let pts: Vec<(f64, f64)> =
        (0..30_000).map(|i| (i as f64, ((i as f64) * 0.37).sin() + if i == 12_345 { 5.0 } else { 0.0 })).collect();
    let mut p = Panel::new("long", "x", "y");
    p.series.push(Series::line("l", pts.clone(), Style::color(0)));
    let svg = Figure::new("long", 1).panel(p).render();
    check(&svg);
    let n = svg.as_str().split("points=\"").nth(1).unwrap().split('"').next().unwrap().split(' ').count();
    assert!(n <= 2 * 480 + 2, "{n} points kept");
    let px: Vec<(f64, f64)> = pts.iter().map(|&(x, y)| (x / 100.0, y * 10.0)).collect();
    let thinned = waldo_plot::figure::thin(&px);
    let top = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MIN, f64::max);
    assert_eq!(top(&thinned), top(&px), "the spike stays");
    assert!(thinned.len() < px.len() / 10);
    assert_eq!(thinned.last(), px.last());
    assert_eq!(thinned.first(), Some(&(0.0, 0.0)));
}
