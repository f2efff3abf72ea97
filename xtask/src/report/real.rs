//! Sections 5 and 6 of the report: the real imu_tk session (Xsens MTi), accelerometer and
//! gyroscope.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use imu_calibrate::units::DeclaredUnits;
use imu_calibrate::{Calibrator, InputUnit, ReadSettings, Recording};
use imu_io_oars::{
    AnalysisOptions, ColumnSpec, Format, ReadOptions, SegmentOptions, analyse, poses_for, read_log,
};
use imu_lsq::{InputKind, MpOptions, Setup};
use imu_model::nalgebra::Matrix3;
use imu_model::{ErrorModel, SensorKind};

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
    let read = |p: &Path, cols: &str| -> Result<imu_io_oars::Log> {
        Ok(read_log(
            p,
            Format::Text {
                spec: cols.parse::<ColumnSpec>()?,
                rate_hz: None,
            },
            &ReadOptions {
                require_accelerometer: false,
                ..Default::default()
            },
        )?)
    };
    let alog = read(&acc_path, "t,ax,ay,az")?;
    let glog = read(&gyro_path, "t,gx,gy,gz")?;
    let opts = imu_tk_segmentation();
    let segs = analyse(&alog, &opts).segmentation.segments;
    let apos = poses_for(&alog, &segs, SensorKind::Accelerometer);
    let gpos = poses_for(&glog, &segs, SensorKind::Gyroscope);
    let mut setup = Setup {
        model: ErrorModel::NineParam,
        input: InputKind::Raw,
        check_poses: &[],
        ..Setup::new(SensorKind::Accelerometer, 9.81744)
    };
    let acc = imu_lsq::mp(&apos, &setup, &MpOptions::default())?;
    let c = acc.calibration.corrector()?;
    // Into imu_tk's accelerometer frame (its upper-triangular gauge): Q = O U, directions O^T.
    let qr = c.m_inverse().qr();
    let mut o = qr.q();
    let u = qr.r();
    for i in 0..3 {
        if u[(i, i)] < 0.0 {
            o.set_column(i, &(-o.column(i)));
        }
    }
    let dirs: Vec<imu_model::nalgebra::Vector3<f64>> = apos
        .iter()
        .map(|p| {
            o.transpose()
                * c.correct(
                    &(p.samples.iter().sum::<imu_model::nalgebra::Vector3<f64>>() / p.len() as f64),
                )
                .normalize()
        })
        .collect();
    let g = glog
        .stream_for(SensorKind::Gyroscope)
        .context("gyro stream")?;
    let g0 = &gpos[0].samples;
    let n = g0.len() as f64;
    let bias = g0.iter().sum::<imu_model::nalgebra::Vector3<f64>>() / n;
    let mut cov = Matrix3::zeros();
    for s in g0 {
        cov += (s - bias) * (s - bias).transpose();
    }
    let pairs: Vec<imu_lsq::RotationPair> = segs
        .windows(2)
        .zip(dirs.windows(2))
        .map(|(s, d)| {
            let r = g.range(s[0].end_ns, s[1].start_ns);
            imu_lsq::RotationPair {
                before: d[0],
                after: d[1],
                timestamps_ns: g.timestamps_ns[r.clone()].to_vec(),
                samples: g.samples[r].to_vec(),
            }
        })
        .collect();
    let rot = imu_lsq::gyro_rotations(
        &pairs,
        ErrorModel::TwelveParam,
        bias,
        cov / (n * (n - 1.0)),
        Matrix3::identity() * 4770.0,
        &imu_lsq::RotationOptions::default(),
    )?;
    let q = rot
        .calibration
        .m
        .try_inverse()
        .unwrap_or_else(Matrix3::zeros);
    let t = q * Matrix3::from_diagonal(&q.diagonal().map(|v| 1.0 / v));
    setup.sensor = SensorKind::Gyroscope;
    setup.model = ErrorModel::BiasOnly;
    setup.input = InputKind::Mean;
    // Earth rate in counts: about 4770 counts per rad/s.
    setup.reference_magnitude = imu_model::EARTH_RATE_RADPS * 4770.0;
    let mpb = imu_lsq::mp(&gpos, &setup, &MpOptions::default());
    // What `calibrate --sensor gyro` does: the estimate the data support (here the pose means;
    // no latitude is known for this set, so none of Earth rate is removed).
    setup.reference_magnitude = imu_model::EARTH_RATE_RADPS;
    let accel_means: Vec<Option<imu_model::nalgebra::Vector3<f64>>> = apos
        .iter()
        .map(|p| Some(p.samples.iter().sum::<imu_model::nalgebra::Vector3<f64>>() / p.len() as f64))
        .collect();
    let mut earth = imu_lsq::EarthRateKnowledge::from_accelerometer(None, &accel_means);
    earth.units_per_radps = 4770.0;
    let gb = imu_lsq::gyro_bias(&gpos, &setup, &earth, &imu_lsq::GyroBiasOptions::default())?;
    let mut with_g = imu_lsq::GyroBiasOptions::default();
    with_g.model = imu_model::GyroModel::BiasG;
    let gbg = imu_lsq::gyro_bias(&gpos, &setup, &earth, &with_g)?;
    let g = gbg.g_sensitivity.context("bias+g fits G")?;
    let g_test = gbg.g_test.context("38 poses: the G test runs")?;
    let at_first =
        gbg.calibration.b + g * (earth.up[0].context("pose 0 has an up")? * earth.gravity_mps2);
    writeln!(
        out,
        "The real Xsens session: accelerometer by MP (RD), then the gyroscope's full M from the {} rotations between its {} poses, the bias from the initial still period (as imu_tk); next to imu_tk's result and to the study's method, MP bias-only on pose means (Earth rate taken as 7.292115e-5 rad/s x 4770 counts per rad/s). T is expressed in imu_tk's accelerometer frame (its upper-triangular gauge, a QR rotation of ours).\n",
        pairs.len(),
        segs.len()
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
    let cost = 0.5 * rot.rmse_fit.powi(2) * (3 * pairs.len()) as f64;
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
        earth
            .up
            .iter()
            .flatten()
            .map(|u| (g * u * earth.gravity_mps2).norm())
            .fold(0.0, f64::max),
        earth
            .up
            .iter()
            .flatten()
            .map(|u| (g * u * earth.gravity_mps2).norm())
            .fold(0.0, f64::max)
            / 4770.0,
        at_first.x,
        at_first.y,
        at_first.z,
        (gb.calibration.b - imu_model::nalgebra::Vector3::new(32777.14, 32459.80, 32511.85)).norm(),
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
