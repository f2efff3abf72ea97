//! Errors and warnings as a caller sees them: a stable code, a message in the domain's
//! words (never a front end's flag or keyword), and the setting that would address it.

use imu_calibrate::units::DeclaredUnits;
use imu_calibrate::{
    CalibrateError, CalibrationReport, ErrorCode, Format, Hint, Method, ReadSettings, Recording,
    SensorKind, Setting, Settings, WarningCode, calibrate, doc_support,
};

/// The doc example's accelerometer (14 attitudes, m/s^2) divided by standard gravity: a
/// log in g, read as if in m/s^2.
fn in_g() -> (Vec<i64>, Vec<[f64; 3]>) {
    let (t, v) = doc_support::attitudes();
    let g = v.iter().map(|x| x.map(|c| c / 9.80665)).collect();
    (t, g)
}

fn no_flag(message: &str) {
    assert!(
        !message.contains("--") && !message.contains("=\""),
        "a front end's words in a library message: {message}"
    );
}

#[test]
fn a_log_in_g_is_refused_with_the_unit_to_declare_as_a_setting() {
    let (t, v) = in_g();
    let err =
        Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default()).unwrap_err();
    assert_eq!(err.code(), ErrorCode::Units);
    assert_eq!(
        err.hint(),
        Some(Hint::with_value(Setting::AccelUnits, "g")),
        "{err}"
    );
    no_flag(&err.to_string());
    // Readings in m/s^2 declared as g read 96 once converted: m/s^2 is the unit to
    // declare, not counts.
    let (t, v) = doc_support::attitudes();
    let units = DeclaredUnits::default().with(SensorKind::Accelerometer, "g".parse().unwrap());
    let err = Recording::from_samples(SensorKind::Accelerometer, &t, &v, units).unwrap_err();
    assert_eq!(
        err.hint(),
        Some(Hint::with_value(Setting::AccelUnits, "m/s^2")),
        "{err}"
    );
    let (t, v) = in_g();
    // Declared as the hint says, the same samples are read.
    let units = DeclaredUnits::default().with(SensorKind::Accelerometer, "g".parse().unwrap());
    assert!(Recording::from_samples(SensorKind::Accelerometer, &t, &v, units).is_ok());
    // Gyroscope readings in deg/s: the gyroscope's units, deg/s.
    let (t, _) = doc_support::attitudes();
    let turning: Vec<[f64; 3]> = (0..t.len())
        .map(|i| [0.0, 0.0, if i % 500 < 250 { 90.0 } else { 0.1 }])
        .collect();
    let err = Recording::from_samples(SensorKind::Gyroscope, &t, &turning, Default::default())
        .unwrap_err();
    assert_eq!(
        err.hint(),
        Some(Hint::with_value(Setting::GyroUnits, "deg/s")),
        "{err}"
    );
}

#[test]
fn reading_errors_name_the_setting_that_would_read_the_file() {
    let dir = tempfile::tempdir().unwrap();
    // Columns without time, and no sample rate.
    let text = dir.path().join("no_time.txt");
    std::fs::write(&text, "0 0 9.8\n0 0 9.8\n0 0 9.8\n").unwrap();
    let rs = ReadSettings::with_format(Format::Text {
        spec: "ax,ay,az".parse().unwrap(),
        rate_hz: None,
    });
    let err = Recording::read(&text, &rs).unwrap_err();
    assert_eq!(err.hint(), Some(Hint::new(Setting::SampleRate)), "{err}");
    assert_eq!(err.code(), ErrorCode::InvalidInput);
    no_flag(&err.to_string());
    // Numbers without a header line, format left to be found: the column layout.
    let bare = dir.path().join("bare.txt");
    std::fs::write(&bare, "0 0 0 9.8\n1 0 0 9.8\n2 0 0 9.8\n").unwrap();
    let err = Recording::read(&bare, &ReadSettings::with_format(Format::Auto)).unwrap_err();
    // Its first column counts the samples: the layout with a sample index, and the rate.
    assert_eq!(
        err.hint(),
        Some(Hint::with_value(Setting::Columns, "i,ax,ay,az").and(Setting::SampleRate)),
        "{err}"
    );
    no_flag(&err.to_string());
    // An SQLite log read as text: the format, oars.
    let sqlite = dir.path().join("log.txt");
    std::fs::write(&sqlite, b"SQLite format 3\0rest of a database").unwrap();
    let rs = ReadSettings::with_format(Format::Text {
        spec: "t,ax,ay,az".parse().unwrap(),
        rate_hz: None,
    });
    let err = Recording::read(&sqlite, &rs).unwrap_err();
    assert_eq!(
        err.hint(),
        Some(Hint::with_value(Setting::Format, "oars")),
        "{err}"
    );
    assert_eq!(err.code(), ErrorCode::File);
    no_flag(&err.to_string());
}

#[test]
fn a_fit_that_cannot_run_keeps_its_code_and_hint_through_the_report() {
    let (t, v) = doc_support::attitudes();
    // The example's accelerometer, and a gyroscope that reads a bias and white noise
    // throughout: SPS cannot calibrate a gyroscope from Earth rate, MP can.
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut noise = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e-3
    };
    let gyro: Vec<[f64; 3]> = (0..t.len())
        .map(|_| [0.01 + noise(), -0.02 + noise(), 0.005 + noise()])
        .collect();
    let rec = Recording::from_imu((&t, &v), (&t, &gyro), Default::default()).unwrap();
    let mut s = Settings::new(SensorKind::Gyroscope);
    s.methods = vec![Method::Sps];
    let err = calibrate(&rec, &s).unwrap_err();
    let CalibrateError::NoFit(reasons) = &err else {
        panic!("{err}")
    };
    assert_eq!(reasons.len(), 1);
    assert_eq!(reasons[0].code, ErrorCode::InvalidInput);
    assert!(reasons[0].message.starts_with("sps/md: "), "{}", reasons[0]);
    assert_eq!(err.hint(), Some(Hint::with_value(Setting::Method, "mp")));
    no_flag(&err.to_string());
    // In the report, as JSON: `{code, message, hint}`, and read back the same.
    s.methods = vec![Method::Sps, Method::Mp];
    let report = calibrate(&rec, &s).unwrap();
    let json = serde_json::to_value(&report).unwrap();
    let e = &json["fits"][0]["error"];
    assert_eq!(e["code"], "invalid_input");
    assert_eq!(e["hint"]["setting"], "method");
    assert_eq!(e["hint"]["value"], "mp");
    let back: CalibrationReport = serde_json::from_value(json).unwrap();
    assert_eq!(back, report);
}

#[test]
fn warnings_have_codes_and_hints_and_old_reports_read_back() {
    let (t, v) = doc_support::attitudes();
    let rec =
        Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default()).unwrap();
    let report = calibrate(&rec, &Settings::new(SensorKind::Accelerometer)).unwrap();
    // No location fixes: standard gravity, and local gravity is the setting to give.
    let w = report
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::StandardGravity)
        .expect("a standard-gravity warning");
    assert_eq!(w.hint, Some(Hint::new(Setting::Gravity)));
    for w in &report.warnings {
        no_flag(&w.message);
    }
    // A report of the layout before codes (version 2): warnings and errors were strings.
    let mut old = serde_json::to_value(&report).unwrap();
    old["format_version"] = 2.into();
    old["warnings"] = serde_json::json!(["no location fixes in the log"]);
    old["findings"] = serde_json::json!(["accelerometer: gap of 0.500 s at 1.000 s"]);
    for fit in old["fits"].as_array_mut().unwrap() {
        fit["faces"] = serde_json::json!([["x_p", "pose 1"]]);
    }
    let back: CalibrationReport = serde_json::from_value(old).unwrap();
    assert_eq!(back.warnings[0].code, WarningCode::Other);
    assert_eq!(back.warnings[0].message, "no location fixes in the log");
    assert_eq!(back.findings[0].kind, "other");
    let faces = &back.fits[0].estimate.as_ref().unwrap().faces;
    assert_eq!(
        (faces[0].face.as_str(), faces[0].pose.as_str()),
        ("x_p", "pose 1")
    );
    assert_eq!(
        back.findings[0].message,
        "accelerometer: gap of 0.500 s at 1.000 s"
    );
    // An unknown key inside a coded warning is refused, not read as text.
    let mut bad = serde_json::to_value(&report).unwrap();
    bad["warnings"] = serde_json::json!([{"code": "standard_gravity", "message": "m", "hnit": {}}]);
    assert!(serde_json::from_value::<CalibrationReport>(bad).is_err());
}
