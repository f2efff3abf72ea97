//! `--plots`: the figures show the numbers the report gives.

use super::*;

/// The figures show what the JSON report says: each parameter panel puts every fit's point
/// at its estimate and its error bar at +-1 std (read back through the panel's own axis
/// ticks), each heat-map cell holds the correlation of the row and column its labels name,
/// and the histogram's axes are labelled.
#[test]
fn plots_show_the_reported_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let out = cli()
        .args([
            "calibrate",
            fixture("example.sqlite").to_str().unwrap(),
            "--sensor",
            "accel",
            "--method",
            "all",
            "-q",
            "--json",
            "--plots",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    let fits = report["fits"].as_array().unwrap();
    let fit = |label: &str| {
        fits.iter()
            .find(|f| {
                format!(
                    "{}/{}",
                    f["method"].as_str().unwrap(),
                    f["input"].as_str().unwrap()
                ) == label
            })
            .unwrap_or_else(|| panic!("no fit {label} in the report"))
    };
    let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();

    let params = read("parameters.svg");
    let panels = svg::parameter_panels(&params);
    let names = ["bx", "by", "bz", "sx", "sy", "sz", "myx", "mzx", "mzy"];
    assert_eq!(
        panels.iter().map(|p| p.name.as_str()).collect::<Vec<_>>(),
        names,
        "one panel a parameter, in order"
    );
    for p in &panels {
        assert_eq!(p.points.len(), 3, "{}: one point per fit", p.name);
        for (label, value_at_point, half_bar) in &p.points {
            let f = fit(label);
            let (v, s) = (
                f["parameters"][&p.name].as_f64().unwrap(),
                f["std"][&p.name].as_f64().unwrap(),
            );
            // Pixel positions are whole numbers: half a pixel each way, in value units.
            let tol = 1.5 * p.value_per_pixel;
            assert!(
                (value_at_point - v).abs() <= tol,
                "{} {label}: the point shows {value_at_point}, the report says {v}",
                p.name
            );
            assert!(
                (half_bar - s).abs() <= tol,
                "{} {label}: the bar shows +-{half_bar}, the report's std is {s}",
                p.name
            );
        }
    }

    let heat = read("correlation_sps_md.svg");
    let cells = svg::heatmap_cells(&heat);
    assert_eq!(cells.len(), 81, "a 9 x 9 heat map");
    let corr = &fit("sps/md")["correlation"];
    let order: Vec<&str> = corr["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    for (row, col, shown) in &cells {
        let (i, j) = (
            order.iter().position(|n| n == row).unwrap(),
            order.iter().position(|n| n == col).unwrap(),
        );
        let want = corr["matrix"][i][j].as_f64().unwrap();
        assert_eq!(shown, &format!("{want:.2}"), "cell ({row}, {col})");
    }

    let hist = svg::texts(&read("residuals_mp_md.svg"));
    for label in ["samples", "residual (m/s^2)"] {
        assert!(
            hist.iter().any(|(_, _, t)| t == label),
            "histogram axis `{label}`: {hist:?}"
        );
    }
}

/// Reading back what an SVG figure of `imu-plot` draws.
mod svg {
    /// Every `<text>` element: its x, y and text.
    pub fn texts(svg: &str) -> Vec<(f64, f64, String)> {
        let doc = roxmltree::Document::parse(svg).expect("an SVG figure is well-formed XML");
        doc.descendants()
            .filter(|n| n.has_tag_name("text"))
            .map(|n| {
                (
                    num(&n, "x"),
                    num(&n, "y"),
                    n.text().unwrap_or("").trim().to_string(),
                )
            })
            .collect()
    }

    fn num(n: &roxmltree::Node, attr: &str) -> f64 {
        n.attribute(attr)
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    }

    /// One panel of the parameter figure: the parameter, the value one pixel stands for,
    /// and per fit label its point's value and its error bar's half-length, in the units
    /// of the panel's axis.
    pub struct Panel {
        pub name: String,
        pub value_per_pixel: f64,
        pub points: Vec<(String, f64, f64)>,
    }

    pub fn parameter_panels(svg: &str) -> Vec<Panel> {
        let doc = roxmltree::Document::parse(svg).expect("well-formed XML");
        struct Raw {
            name: String,
            ticks: Vec<(f64, f64)>,
            labels: Vec<(String, f64)>,
            circles: Vec<(f64, f64)>,
            bars: Vec<(f64, f64, f64)>,
        }
        let mut raw: Vec<Raw> = Vec::new();
        for n in doc.descendants() {
            let text = n.text().unwrap_or("").trim();
            if n.has_tag_name("text") {
                if let Some((name, _unit)) = text.split_once(" (") {
                    raw.push(Raw {
                        name: name.into(),
                        ticks: vec![],
                        labels: vec![],
                        circles: vec![],
                        bars: vec![],
                    });
                } else if let Some(p) = raw.last_mut() {
                    match (n.attribute("text-anchor"), text.parse::<f64>()) {
                        (Some("end"), Ok(v)) => p.ticks.push((v, num(&n, "y"))),
                        (Some("middle"), Err(_)) => p.labels.push((text.into(), num(&n, "x"))),
                        _ => {}
                    }
                }
            } else if let Some(p) = raw.last_mut() {
                if n.has_tag_name("circle") {
                    p.circles.push((num(&n, "cx"), num(&n, "cy")));
                } else if n.has_tag_name("line")
                    && n.attribute("stroke") == Some("#FF0000")
                    && n.attribute("x1") == n.attribute("x2")
                {
                    p.bars.push((num(&n, "x1"), num(&n, "y1"), num(&n, "y2")));
                }
            }
        }
        raw.into_iter()
            .map(|p| {
                assert!(p.ticks.len() >= 2, "{}: the value axis has ticks", p.name);
                let ((v0, y0), (v1, y1)) = (p.ticks[0], p.ticks[p.ticks.len() - 1]);
                let per_px = (v1 - v0) / (y1 - y0);
                let value = |y: f64| v0 + (y - y0) * per_px;
                let points = p
                    .labels
                    .iter()
                    .map(|(label, x)| {
                        let &(_, cy) = p
                            .circles
                            .iter()
                            .find(|c| (c.0 - x).abs() < 0.5)
                            .unwrap_or_else(|| {
                                panic!("{}: no point above the label {label}", p.name)
                            });
                        let &(_, ya, yb) = p
                            .bars
                            .iter()
                            .find(|b| (b.0 - x).abs() < 0.5)
                            .unwrap_or_else(|| {
                                panic!("{}: no error bar above the label {label}", p.name)
                            });
                        (label.clone(), value(cy), ((ya - yb) * per_px).abs() / 2.0)
                    })
                    .collect();
                Panel {
                    name: p.name,
                    value_per_pixel: per_px.abs(),
                    points,
                }
            })
            .collect()
    }

    /// The heat map's cells: (row label, column label, the text in the cell), each cell
    /// placed by the axis labels nearest to it.
    pub fn heatmap_cells(svg: &str) -> Vec<(String, String, String)> {
        let all = texts(svg);
        let is_value = |t: &str| t.parse::<f64>().is_ok();
        let names: Vec<&(f64, f64, String)> = all
            .iter()
            .filter(|(_, _, t)| !is_value(t) && !t.contains(' ') && t.len() <= 3)
            .collect();
        // Column labels share one y (below the map), row labels one x (left of it).
        let bottom = names.iter().map(|n| n.1).fold(f64::NEG_INFINITY, f64::max);
        let cols: Vec<_> = names
            .iter()
            .filter(|n| (n.1 - bottom).abs() < 0.5)
            .collect();
        let rows: Vec<_> = names
            .iter()
            .filter(|n| (n.1 - bottom).abs() >= 0.5)
            .collect();
        assert_eq!(
            (rows.len(), cols.len()),
            (9, 9),
            "nine row and nine column labels"
        );
        let nearest =
            |set: &[&&(f64, f64, String)], key: &dyn Fn(&(f64, f64, String)) -> f64, at: f64| {
                set.iter()
                    .min_by(|a, b| (key(a) - at).abs().total_cmp(&(key(b) - at).abs()))
                    .map(|n| n.2.clone())
                    .unwrap()
            };
        all.iter()
            .filter(|(_, _, t)| is_value(t))
            .map(|(x, y, t)| {
                (
                    nearest(&rows, &|n| n.1, *y),
                    nearest(&cols, &|n| n.0, *x),
                    t.clone(),
                )
            })
            .collect()
    }
}
