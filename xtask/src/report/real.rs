//! Sections 5 and 6 of the report: the real imu_tk session (Xsens MTi), accelerometer and
//! gyroscope.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use imu_calibrate::nalgebra::{Matrix3, Vector3};
use imu_calibrate::units::DeclaredUnits;
use imu_calibrate::{
    AnalysisOptions, ColumnSpec, ErrorModel, Format, GyroModel, InputKind, Method, SegmentOptions,
    SensorKind,
};
use imu_calibrate::{Calibrator, InputUnit, ReadSettings, Recording};

/// imu_tk's detector settings: a 101-sample window, the level from the first 50 s.
fn imu_tk_segmentation() -> AnalysisOptions {
    AnalysisOptions {
        segment: SegmentOptions {
            window_s: 1.01,
            initial_still_s: Some(50.0),
            trim_s: 0.0,
            ..Default::default()
        },
        ..Default::default()
    }
}

pub(super) fn xsens(out: &mut String, root: &Path) -> Result<()> {
    writeln!(
        out,
        "## 5. The real imu_tk session (Xsens MTi, raw counts)\n"
    )?;
    let full = root.join("fixtures/imu_tk_xsens/xsens_acc.txt");
    if !full.exists() {
        anyhow::bail!(
            "{} is missing: the report reads the real Xsens set from fixtures/imu_tk_xsens/",
            full.display()
        );
    }
    // As a user calibrates it: the text log read with its columns in raw counts, imu_tk's
    // segmentation, MP on every sample and on the pose means at imu_tk's gravity.
    let mut rs = ReadSettings::with_format(Format::Text {
        spec: "t,ax,ay,az".parse::<ColumnSpec>()?,
        rate_hz: None,
    });
    rs.units = DeclaredUnits::default().with(SensorKind::Accelerometer, InputUnit::Counts);
    rs.analysis = imu_tk_segmentation();
    let rec = Recording::read(&full, &rs)?;
    let source = "`fixtures/imu_tk_xsens/xsens_acc.txt`, segmented by imu-io-oars (1.01 s window, level from the first 50 s, factor 6)";
    let mut settings = imu_calibrate::Settings::new(SensorKind::Accelerometer);
    settings.inputs = vec![InputKind::Raw, InputKind::Mean];
    settings.error_model = Some(ErrorModel::NineParam);
    settings.gravity = imu_calibrate::Gravity::Given(9.81744);
    let run = Calibrator::new(&settings).run(&rec)?;
    writeln!(
        out,
        "Input: {source}: {} static poses. Gravity 9.81744 m/s^2 (imu_tk's). MP, 9 parameters, next to imu_tk's lower-triangular fit (`fixtures/README.md`).\n",
        run.poses.len()
    )?;
    writeln!(
        out,
        "| input | sx (counts per m/s^2) | sy | sz | T10 | T20 | T21 | bx (counts) | by | bz | RMS of abs(a) - g (m/s^2) |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|")?;
    writeln!(
        out,
        "| imu_tk reference | 414.478 | 412.102 | 414.538 | -0.00354989 | -0.00890444 | -0.0213032 | (33124.18) | (33275.18) | (32364.42) | 0.0082 |"
    )?;
    for (input, r) in settings.inputs.iter().zip(&run.results) {
        let r = r.as_ref().context("MP on the Xsens set")?;
        let m = r.calibration.m;
        let t =
            m.try_inverse().unwrap_or_else(Matrix3::zeros) * Matrix3::from_diagonal(&m.diagonal());
        writeln!(
            out,
            "| mp/{input} | {:.3} | {:.3} | {:.3} | {:.6} | {:.6} | {:.6} | {:.2} | {:.2} | {:.2} | {:.5} |",
            m[(0, 0)],
            m[(1, 1)],
            m[(2, 2)],
            t[(1, 0)],
            t[(2, 0)],
            t[(2, 1)],
            r.calibration.b.x,
            r.calibration.b.y,
            r.calibration.b.z,
            r.rmse_fit
        )?;
    }
    writeln!(
        out,
        "\n(imu_tk's misalignment T is applied after its scale: a = T K (l - b), so T = M^-1 diag(M). Its biases in brackets belong to its upper-triangular fit; the README gives none for the lower-triangular one. imu_tk minimises g^2 - |a|^2 rather than |a| - g, which weighs the poses alike to first order.)\n"
    )?;
    Ok(())
}

pub(super) fn gyro(out: &mut String, root: &Path) -> Result<()> {
    writeln!(
        out,
        "## 6. Gyroscope: rotations between poses against the study's bias-only MP\n"
    )?;
    let acc_path = root.join("fixtures/imu_tk_xsens/xsens_acc.txt");
    let gyro_path = root.join("fixtures/imu_tk_xsens/xsens_gyro.txt");
    if !(acc_path.exists() && gyro_path.exists()) {
        anyhow::bail!(
            "{} is missing: the report reads the real Xsens set from fixtures/imu_tk_xsens/",
            gyro_path.display()
        );
    }
    // As a user calibrates it (`--with`): both text files one recording in raw counts,
    // imu_tk's segmentation, the accelerometer by MP on every
    // sample, then the gyroscope by each of the library's methods.
    let text = |cols: &str| -> Result<Format> {
        Ok(Format::Text {
            spec: cols.parse::<ColumnSpec>()?,
            rate_hz: None,
        })
    };
    let mut rs = ReadSettings::with_format(text("t,ax,ay,az")?);
    rs.with = Some((gyro_path.clone(), text("t,gx,gy,gz")?));
    rs.units = DeclaredUnits::default()
        .with(SensorKind::Accelerometer, InputUnit::Counts)
        .with(SensorKind::Gyroscope, InputUnit::Counts);
    rs.analysis = imu_tk_segmentation();
    let rec = Recording::read(&acc_path, &rs)?;
    let segments = rec.analysis.segmentation.segments.len();
    let gravity = imu_calibrate::Gravity::Given(9.81744);
    let mut accel = imu_calibrate::Settings::new(SensorKind::Accelerometer);
    accel.inputs = vec![InputKind::Raw];
    accel.gravity = gravity;
    let acc_run = Calibrator::new(&accel).run(&rec)?;
    let acc = acc_run.results[0].as_ref().context("MP on the Xsens set")?;
    let c = acc.calibration.corrector()?;
    // imu_tk's accelerometer frame (its upper-triangular gauge): Q = O U with M^-1 = Q. The
    // rotation method works in the frame of the accelerometer calibration it is given, so
    // it is given ours turned into imu_tk's: corrected' = O^T M^-1 (l - b) = (M O)^-1 (l - b).
    let qr = c.m_inverse().qr();
    let mut o = qr.q();
    let u = qr.r();
    for i in 0..3 {
        if u[(i, i)] < 0.0 {
            o.set_column(i, &(-o.column(i)));
        }
    }
    let in_imu_tk_frame = imu_calibrate::Calibration {
        m: acc.calibration.m * o,
        b: acc.calibration.b,
    };
    // Each pose's calibrated gravity direction, for G a.
    let up: Vec<Vector3<f64>> = acc_run
        .poses
        .iter()
        .map(|p| {
            c.correct(&(p.samples.iter().sum::<Vector3<f64>>() / p.len() as f64))
                .normalize()
        })
        .collect();
    let gyro_settings = |method: Method, model: Option<ErrorModel>, gyro_model| {
        let mut g = imu_calibrate::Settings::new(SensorKind::Gyroscope);
        g.methods = vec![method];
        g.error_model = model;
        g.gravity = gravity;
        // About 4770 counts per rad/s: the start of the rotation fit and Earth rate in counts.
        g.gyro_scale_guess = 4770.0;
        g.gyro_bias = imu_calibrate::GyroBiasSource::First;
        g.gyro_model = gyro_model;
        g
    };
    let first = |run: &imu_calibrate::Calibrated| -> Result<imu_calibrate::CalibrationResult> {
        run.results[0].clone().context("the gyroscope fit ran")
    };
    let rot_settings = gyro_settings(
        Method::Rotations,
        Some(ErrorModel::TwelveParam),
        GyroModel::Bias,
    );
    let rot = first(
        &Calibrator::new(&rot_settings)
            .accelerometer(&in_imu_tk_frame)
            .run(&rec)?,
    )?;
    let bias = rot.calibration.b;
    let q = rot
        .calibration
        .m
        .try_inverse()
        .unwrap_or_else(Matrix3::zeros);
    let t = q * Matrix3::from_diagonal(&q.diagonal().map(|v| 1.0 / v));
    // What `calibrate --sensor gyro` does: the estimate the data support (here the pose
    // means; no latitude is known for this set, so none of Earth rate is removed).
    let gb = first(&Calibrator::new(&gyro_settings(Method::Mp, None, GyroModel::Bias)).run(&rec)?)?;
    let gb_run = Calibrator::new(&gyro_settings(Method::Mp, None, GyroModel::BiasG)).run(&rec)?;
    let gbg = first(&gb_run)?;
    // The study's own estimator on the same pose means, run directly: the bias-only
    // magnitude adjustment to Earth rate in counts, which the library does not attempt on
    // data like these.
    let mut setup =
        imu_lsq::Setup::new(SensorKind::Gyroscope, imu_model::EARTH_RATE_RADPS * 4770.0);
    setup.model = ErrorModel::BiasOnly;
    setup.input = InputKind::Mean;
    let mpb = imu_lsq::mp(&gb_run.poses, &setup, &Default::default());
    let g = gbg.g_sensitivity.context("bias+g fits G")?;
    let g_test = gbg.g_test.context("38 poses: the G test runs")?;
    let g_mps2 = 9.81744;
    let at_first = gbg.calibration.b + g * (up[0] * g_mps2);
    let g_a_max = up
        .iter()
        .map(|u| (g * u * g_mps2).norm())
        .fold(0.0, f64::max);
    let pairs = segments - 1;
    writeln!(
        out,
        "The real Xsens session: accelerometer by MP (RD), then the gyroscope's full M from the {} rotations between its {} poses, the bias from the initial still period (as imu_tk); next to imu_tk's result and to the study's method, MP bias-only on pose means (Earth rate taken as 7.292115e-5 rad/s x 4770 counts per rad/s). T is expressed in imu_tk's accelerometer frame (its upper-triangular gauge, a QR rotation of ours).\n",
        pairs, segments
    )?;
    writeln!(
        out,
        "| | inverse scale x / y / z (counts per rad/s) | T01 | T02 | T10 | T12 | T20 | T21 | bias x / y / z (counts) | cost 0.5 sum r^2 |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|---|---|---|")?;
    writeln!(
        out,
        "| imu_tk reference | 4777.96 / 4764.21 / 4773.66 | 0.00593634 | 0.00111101 | 0.00808812 | -0.0535569 | 0.0253067 | -0.0025513 | 32777.14 / 32459.80 / 32511.85 | 0.00150696 |"
    )?;
    let cost = 0.5 * rot.rmse_fit.powi(2) * (3 * pairs) as f64;
    writeln!(
        out,
        "| rotations (this) | {:.2} / {:.2} / {:.2} | {:.6} | {:.6} | {:.6} | {:.6} | {:.6} | {:.6} | {:.2} / {:.2} / {:.2} | {:.6} |",
        1.0 / q[(0, 0)],
        1.0 / q[(1, 1)],
        1.0 / q[(2, 2)],
        t[(0, 1)],
        t[(0, 2)],
        t[(1, 0)],
        t[(1, 2)],
        t[(2, 0)],
        t[(2, 1)],
        bias.x,
        bias.y,
        bias.z,
        cost
    )?;
    match &mpb {
        Ok(r) => writeln!(
            out,
            "| MP bias-only (the study) | - | - | - | - | - | - | - | {:.2} / {:.2} / {:.2} | - |",
            r.calibration.b.x, r.calibration.b.y, r.calibration.b.z
        )?,
        Err(e) => writeln!(
            out,
            "| MP bias-only (the study) | could not run: {e} | | | | | | | | |"
        )?,
    }
    writeln!(
        out,
        "| gyroscope bias from the pose means (this) | - | - | - | - | - | - | - | {:.2} / {:.2} / {:.2} (± {:.2} / {:.2} / {:.2}) | - |",
        gb.calibration.b.x, gb.calibration.b.y, gb.calibration.b.z, gb.std[0], gb.std[1], gb.std[2]
    )?;
    writeln!(
        out,
        "| bias + g-sensitivity from the pose means (`--gyro-model bias+g`), B + G a at pose 0's attitude | - | - | - | - | - | - | - | {:.2} / {:.2} / {:.2} | - |",
        at_first.x, at_first.y, at_first.z
    )?;
    writeln!(
        out,
        "\nThe gyroscope's pose means scatter with attitude: sigma0 {:.2} with the bias alone, {:.2} with the g-sensitivity G (raw = w + G a + B; F = {:.1} on {} and {} degrees of freedom, p = {:.1e}). |G a| is up to {:.1} counts ({:.1e} rad/s) over the poses. B + G a at pose 0's attitude is {:.2} / {:.2} / {:.2} counts, next to the initial still period's mean that imu_tk takes as the bias (32777.14 / 32459.80 / 32511.85; that period is pose 0 of the fit, one of 38); the bias-only estimate is {:.1} counts from it. G (counts per m/s^2): [{:.3}, {:.3}, {:.3}; {:.3}, {:.3}, {:.3}; {:.3}, {:.3}, {:.3}], std {:.3} to {:.3}.",
        gb.sigma0,
        gbg.sigma0,
        g_test.f,
        g_test.dof.0,
        g_test.dof.1,
        g_test.p_value,
        g_a_max,
        g_a_max / 4770.0,
        at_first.x,
        at_first.y,
        at_first.z,
        (gb.calibration.b - Vector3::new(32777.14, 32459.80, 32511.85)).norm(),
        g[(0, 0)],
        g[(0, 1)],
        g[(0, 2)],
        g[(1, 0)],
        g[(1, 1)],
        g[(1, 2)],
        g[(2, 0)],
        g[(2, 1)],
        g[(2, 2)],
        gbg.std[3..].iter().cloned().fold(f64::INFINITY, f64::min),
        gbg.std[3..].iter().cloned().fold(0.0, f64::max),
    )?;
    writeln!(
        out,
        "\nThe study stops at the bias because Earth rate is below a MEMS gyroscope's noise. Here, an Xsens with about 4770 counts per rad/s, Earth rate is 0.35 counts, the same order as the noise of a pose mean, and the bias-only magnitude adjustment does not even settle; `calibrate --sensor gyro` therefore decides from the data before iterating and takes the bias from the {} pose means (sigma0 {:.2}: the means scatter more than their white noise, so the std is scaled by it); the rotations between poses give the scale and misalignment without a rate table (the bias here comes from the initial still period). Std of the diagonal of M (about the inverse scales): {:.2} / {:.2} / {:.2} counts per rad/s.\n",
        gb.poses_used, gb.sigma0, rot.std[3], rot.std[4], rot.std[5]
    )?;
    Ok(())
}
