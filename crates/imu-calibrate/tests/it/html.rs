//! The HTML page of a calibration, read back as a browser and a reader would: it parses as
//! HTML5 without errors, every figure parses as SVG, nothing on it points outside the
//! page, the timeline's pose spans are the report's, and the table's numbers are the
//! report's.
#![cfg(all(feature = "html", feature = "sqlite"))]
#![allow(
    clippy::float_cmp,
    reason = "the page carries the report's numbers exactly"
)]

use std::path::Path;

use imu_calibrate::html::{InputFile, Provenance};
use imu_calibrate::{
    Calibrated, Calibrator, InputKind, Method, ReadSettings, Recording, SensorKind, Settings,
};
use scraper::{Html, Selector};

fn example() -> (Recording, Calibrated, String) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
    let rec = Recording::read(root.join("example.sqlite"), &ReadSettings::default()).unwrap();
    let check =
        Recording::read(root.join("example-check.sqlite"), &ReadSettings::default()).unwrap();
    let mut s = Settings::new(SensorKind::Accelerometer);
    s.methods = Method::ALL.to_vec();
    s.inputs = InputKind::ALL.to_vec();
    let run = Calibrator::new(&s).check(&check).run(&rec).unwrap();
    let mut p = Provenance::default();
    p.command_line = Some("imu-calib calibrate fixtures/example.sqlite --report r.html".into());
    p.input = Some(InputFile::of(&root.join("example.sqlite")).unwrap());
    let page = run.html(&rec, &p).unwrap();
    (rec, run, page)
}

fn select<'a>(doc: &'a Html, css: &str) -> Vec<scraper::ElementRef<'a>> {
    doc.select(&Selector::parse(css).unwrap()).collect()
}

#[test]
fn the_page_parses_and_every_figure_is_svg() {
    let (_, run, page) = example();
    let doc = Html::parse_document(&page);
    assert!(doc.errors.is_empty(), "{:?}", doc.errors);
    // Every figure, as the page holds it, is a well-formed SVG document.
    let mut figures = 0;
    let mut rest = page.as_str();
    while let Some(a) = rest.find("<svg") {
        let b = rest[a..].find("</svg>").expect("an SVG closes") + a + "</svg>".len();
        roxmltree::Document::parse(&rest[a..b]).unwrap_or_else(|e| panic!("figure {figures}: {e}"));
        figures += 1;
        rest = &rest[b..];
    }
    // The timeline, the parameters, and a histogram and a heat map per fit that ran.
    let ran = run
        .report
        .fits
        .iter()
        .filter(|f| f.estimate.is_some())
        .count();
    assert_eq!(figures, 2 + 2 * ran);
    assert_eq!(select(&doc, "svg").len(), figures);
}

#[test]
fn nothing_on_the_page_leaves_it() {
    let (_, _, page) = example();
    let doc = Html::parse_document(&page);
    assert!(select(&doc, "script, link, img, iframe, object, embed").is_empty());
    for a in select(&doc, "[href], [src]") {
        let target = a.value().attr("href").or(a.value().attr("src")).unwrap();
        assert!(target.starts_with('#'), "{target} leaves the page");
    }
    assert!(!page.contains("url("), "a style reaches out");
    assert!(!page.contains("@import"));
}

#[test]
fn the_timeline_shades_the_reports_poses_and_exclusions() {
    let (_, run, page) = example();
    let doc = Html::parse_document(&page);
    // Poses the preferred fit left out are drawn apart, in their place among the others.
    let poses = select(&doc, "#timeline g.span.pose, #timeline g.span.left-out");
    let r = &run.report;
    assert_eq!(poses.len(), r.poses.len());
    for (i, (g, p)) in poses.iter().zip(&r.poses).enumerate() {
        let at = |k: &str| g.value().attr(k).unwrap().parse::<f64>().unwrap();
        assert_eq!(at("data-start-s"), p.start_s, "pose {i}");
        assert_eq!(at("data-end-s"), p.end_s, "pose {i}");
        assert_eq!(g.value().attr("id").unwrap(), format!("pose-{}", i + 1));
    }
    let excluded = select(&doc, "#timeline g.span.excluded");
    assert!(
        !r.exclusions.is_empty(),
        "the example has excluded stretches"
    );
    assert_eq!(excluded.len(), r.exclusions.len());
    for (g, e) in excluded.iter().zip(&r.exclusions) {
        let text: String = g.text().collect();
        assert!(text.contains(&e.reason), "{text}");
    }
    // Every pose row links to its span.
    let links = select(&doc, "#pose-table a[href]");
    assert_eq!(links.len(), r.poses.len());
    for (i, a) in links.iter().enumerate() {
        assert_eq!(a.value().attr("href").unwrap(), format!("#pose-{}", i + 1));
    }
}

#[test]
fn the_tables_numbers_are_the_reports() {
    let (_, run, page) = example();
    let doc = Html::parse_document(&page);
    let r = &run.report;
    let heads: Vec<String> = select(&doc, "#comparison thead th[data-fit]")
        .iter()
        .map(|h| h.value().attr("data-fit").unwrap().to_string())
        .collect();
    assert_eq!(heads.len(), r.fits.len());
    let mut checked = 0;
    for row in select(&doc, "#comparison tr[data-param]") {
        let name = row.value().attr("data-param").unwrap();
        let cells: Vec<_> = row
            .select(&Selector::parse("td").unwrap())
            .skip(2)
            .collect();
        assert_eq!(cells.len(), r.fits.len());
        for (cell, fit) in cells.iter().zip(&r.fits) {
            let Some(e) = &fit.estimate else {
                continue;
            };
            let (p, s) = (e.parameters.get(name).unwrap(), e.std.get(name).unwrap());
            let exact = |k: &str| cell.value().attr(k).unwrap().parse::<f64>().unwrap();
            assert_eq!(exact("data-value"), p);
            assert_eq!(exact("data-std"), s);
            // The text shows the same numbers to its printed precision (half a unit of the
            // last digit: six decimals, or five significant digits in exponent form).
            let text: String = cell.text().collect();
            let (tv, ts) = text.split_once(" ± ").unwrap();
            let near = |shown: &str, v: f64| {
                let x: f64 = shown.trim().parse().unwrap();
                let half_unit = if shown.contains('e') {
                    5.0001e-5 * x.abs()
                } else {
                    5.0001e-7
                };
                assert!((x - v).abs() <= half_unit, "{shown} vs {v}");
            };
            near(tv, p);
            near(ts, s);
            checked += 1;
        }
    }
    let ran = r.fits.iter().filter(|f| f.estimate.is_some()).count();
    assert_eq!(checked, 9 * ran);
}

/// A calibration on given poses shows each given pose beside what the detector found: one
/// outline per line of the pose file, one strip per segment the detector finds on its own.
#[test]
fn given_poses_stand_beside_the_detected_ones() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
    let detected = Recording::read(root.join("example.sqlite"), &ReadSettings::default()).unwrap();
    let segments = detected.segments(SensorKind::Accelerometer);
    let t0 = detected.time_origin_ns();
    let s = |t: i64| (t - t0) as f64 * 1e-9;
    // Each detected segment given as a pose, half a second wider on each side.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("poses.csv");
    let mut csv = String::from("label,start_s,end_s\n");
    for (i, g) in segments.iter().enumerate() {
        csv += &format!(
            "given{},{:.3},{:.3}\n",
            i + 1,
            s(g.start_ns) - 0.5,
            s(g.end_ns) + 0.5
        );
    }
    std::fs::write(&file, csv).unwrap();
    let mut read = ReadSettings::default();
    read.poses = Some(file);
    let rec = Recording::read(root.join("example.sqlite"), &read).unwrap();
    let run = Calibrator::new(&Settings::new(SensorKind::Accelerometer))
        .run(&rec)
        .unwrap();
    let page = run.html(&rec, &Provenance::default()).unwrap();
    let doc = Html::parse_document(&page);
    let given = select(&doc, "#timeline g.span.given-pose");
    assert_eq!(given.len(), segments.len());
    for (i, g) in given.iter().enumerate() {
        let text: String = g.text().collect();
        assert!(text.contains(&format!("given{}", i + 1)), "{text}");
    }
    let strips = select(&doc, "#timeline g.span.detected");
    assert_eq!(strips.len(), segments.len());
    for (g, seg) in strips.iter().zip(segments) {
        let at = |k: &str| g.value().attr(k).unwrap().parse::<f64>().unwrap();
        assert_eq!(at("data-start-s"), seg.start_ns as f64 * 1e-9);
        assert_eq!(at("data-end-s"), seg.end_ns as f64 * 1e-9);
    }
    // Without given poses there is neither.
    let plain = Calibrator::new(&Settings::new(SensorKind::Accelerometer))
        .run(&detected)
        .unwrap()
        .html(&detected, &Provenance::default())
        .unwrap();
    assert!(!plain.contains("given-pose") && !plain.contains(r#"class="span detected""#));
}

/// Each note says how much it matters from what the report holds: an error per distinct
/// reason a fit could not run, a warning per distinct fit warning, the poses left out
/// as information.
#[test]
fn notes_carry_their_severity_from_the_report() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
    let rec = Recording::read(root.join("example.sqlite"), &ReadSettings::default()).unwrap();
    let mut s = Settings::new(SensorKind::Gyroscope);
    s.methods = Method::ALL.to_vec();
    s.inputs = InputKind::ALL.to_vec();
    let run = Calibrator::new(&s).run(&rec).unwrap();
    let doc = Html::parse_document(&run.html(&rec, &Provenance::default()).unwrap());
    let r = &run.report;
    let distinct = |v: Vec<String>| {
        v.into_iter()
            .collect::<std::collections::BTreeSet<_>>()
            .len()
    };
    let errors = distinct(
        r.fits
            .iter()
            .filter_map(|f| f.error.as_ref().map(|e| e.message.clone()))
            .collect(),
    );
    assert!(
        errors > 0,
        "the gyroscope's SPS and RLS cannot run on the example"
    );
    assert_eq!(select(&doc, "#result li.error").len(), errors);
    let warnings = distinct(
        r.fits
            .iter()
            .filter_map(|f| f.estimate.as_ref())
            .flat_map(|e| e.warnings.iter().map(|w| w.message.clone()))
            .collect(),
    );
    assert_eq!(
        select(&doc, "#result li.warning").len(),
        warnings + r.warnings.len()
    );
}
