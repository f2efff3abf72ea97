//! `cargo xtask report`: the methods on simulated sessions with known truth, and on the real
//! imu_tk session, written to `docs/report.md`. Deterministic: the same settings give the
//! same text, which `tests/it/report.rs` checks against the committed file.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use imu_calibrate::units::DeclaredUnits;
use imu_calibrate::{Calibrator, InputUnit, ReadSettings, Recording};
use imu_io_oars::{
    AnalysisOptions, ColumnSpec, Format, ReadOptions, SegmentOptions, analyse, poses_for, read_log,
};
use imu_lsq::{CalibrationResult, InputKind, Method, MpOptions, Setup};
use imu_model::nalgebra::Matrix3;
use imu_model::{ErrorModel, SensorKind, StaticPose};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;

use crate::synth::{self, Faults, Scenario};

/// What the report computes.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// Seed of the example session of the first tables.
    pub seed: u64,
    /// Monte Carlo seeds.
    pub monte_carlo: u64,
    /// Seeds per levelling error in the sweep.
    pub sweep_seeds: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            seed: 7,
            monte_carlo: 24,
            sweep_seeds: 6,
        }
    }
}

/// A simulated session as a user's recording, and a check recording of other attitudes.
struct Session {
    rec: Recording,
    check: Recording,
    g: f64,
    truth: Vec<f64>,
}

fn session(seed: u64, level_deg: f64) -> Result<Session> {
    let mut rng = ChaCha12Rng::seed_from_u64(seed ^ 0x5eed);
    let sc = Scenario {
        attitudes: crate::attitudes("session", 18, level_deg, &mut rng)?,
        still_s: 6.0,
        turn_s: 1.5,
        initial_still_s: 0.0,
    };
    let accel = synth::phone_accel();
    let gyro = synth::phone_gyro();
    let log = synth::simulate_log(&sc, &crate::site(), &accel, &gyro, &Faults::default(), seed)?;
    let csc = Scenario {
        attitudes: crate::attitudes("check", 6, 0.0, &mut rng)?,
        still_s: 6.0,
        turn_s: 1.5,
        initial_still_s: 0.0,
    };
    let clog = synth::simulate_log(
        &csc,
        &crate::site(),
        &accel,
        &gyro,
        &Faults::default(),
        seed + 1_000_000,
    )?;
    let recording = |name: &str, log| {
        Recording::from_log(
            name,
            log,
            &DeclaredUnits::default(),
            &AnalysisOptions::default(),
        )
    };
    let rec = recording("session", log)?;
    let g = imu_io_oars::local_gravity(&rec.log.location)?
        .context("the simulated log has location fixes")?
        .value_mps2;
    Ok(Session {
        check: recording("check", clog)?,
        rec,
        g,
        truth: accel.truth.params(ErrorModel::NineParam)?,
    })
}

/// One method on one input, as a user's calibration runs it (`imu_calibrate::Calibrator`:
/// the reference from the log's location fixes, the check recording's poses, DD's
/// denoising).
fn run(
    s: &Session,
    method: Method,
    input: InputKind,
    model: ErrorModel,
) -> Result<CalibrationResult> {
    let mut settings = imu_calibrate::Settings::new(SensorKind::Accelerometer);
    settings.methods = vec![method];
    settings.inputs = vec![input];
    settings.error_model = Some(model);
    let mut run = Calibrator::new(&settings).check(&s.check).run(&s.rec)?;
    match run.results.pop().flatten() {
        Some(r) => Ok(r),
        None => Err(imu_calibrate::CalibrateError::NoFit(run.report.failures()).into()),
    }
}

fn g4(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e-3 && v.abs() < 1e4 {
        format!("{v:.5}")
    } else {
        format!("{v:.3e}")
    }
}

/// Table 4's shape: parameters of every method on MD input, with truth and errors; and table
/// 3's: MP on the three inputs.
fn tables(out: &mut String, st: &Settings, figures: Option<&Path>) -> Result<()> {
    let s = session(st.seed, 0.3)?;
    let names = ErrorModel::NineParam.param_names();
    writeln!(out, "## 1. One session: the study's tables 3 and 4\n")?;
    writeln!(
        out,
        "Simulated phone (`xtask/src/synth.rs`, seed {}): the six table-2 faces with 0.3 deg levelling error, 18 edge and corner attitudes (3 deg perturbation), 6 s still each, 100 Hz, white noise 0.012 m/s^2; six check attitudes in a separate log. Gravity {:.6} m/s^2 (WGS84 normal gravity at the log's location fixes, about 35.7025 N, 1190 m), the calibration run as a user's is (`imu_calibrate::Calibrator`). Every estimate with its standard deviation and its error against the truth.\n",
        st.seed, s.g
    )?;
    let combos: Vec<(Method, InputKind)> = vec![
        (Method::Sps, InputKind::Mean),
        (Method::Rls, InputKind::Mean),
        (Method::Mp, InputKind::Mean),
    ];
    let results: Vec<CalibrationResult> = combos
        .iter()
        .map(|(m, i)| run(&s, *m, *i, ErrorModel::NineParam))
        .collect::<Result<_>>()?;
    writeln!(out, "**Table 4 shape (MD input, 9-parameter model).**\n")?;
    write!(out, "| parameter | truth |")?;
    for (m, i) in &combos {
        write!(out, " {m}/{i} | error |")?;
    }
    writeln!(out)?;
    writeln!(out, "|---|---|{}", "---|---|".repeat(combos.len()))?;
    for (k, n) in names.iter().enumerate() {
        write!(out, "| {n} | {} |", g4(s.truth[k]))?;
        for r in &results {
            write!(
                out,
                " {} ± {} | {} |",
                g4(r.params[k]),
                g4(r.std[k]),
                g4(r.params[k] - s.truth[k])
            )?;
        }
        writeln!(out)?;
    }
    write!(out, "| RMSE check (m/s^2) | |")?;
    for r in &results {
        write!(out, " {} | |", g4(r.rmse_check.unwrap_or(f64::NAN)))?;
    }
    writeln!(out)?;
    write!(out, "| sigma0 | |")?;
    for r in &results {
        write!(out, " {} | |", g4(r.sigma0))?;
    }
    writeln!(out, "\n")?;
    // The study's figures of this session: residuals on check data per method (fig. 9, 13)
    // and the parameters across methods with their error bars (fig. 10-12).
    if let Some(dir) = figures {
        for ((m, i), r) in combos.iter().zip(&results) {
            imu_plot::histogram(
                &dir.join(format!("residuals_{m}_{i}.svg")),
                &format!("{m}/{i}: |corrected| - g over the check samples"),
                "residual (m/s^2)",
                &r.check_residuals,
            )?;
        }
        let labelled: Vec<(String, &CalibrationResult)> = combos
            .iter()
            .zip(&results)
            .map(|((m, i), r)| (format!("{m}/{i}"), r))
            .collect();
        imu_plot::parameters(&dir.join("parameters_md.svg"), "m/s^2", &labelled)?;
    }
    for (m, i) in &combos {
        writeln!(
            out,
            "![{m}/{i} residuals on check data](figures/residuals_{m}_{i}.svg)"
        )?;
    }
    writeln!(
        out,
        "\nThe residuals of SPS and RLS are wider and off-centre (the levelling error); MP's are the sensor's noise.\n"
    )?;
    writeln!(
        out,
        "![The nine parameters by method, with 1-sigma error bars](figures/parameters_md.svg)\n"
    )?;
    writeln!(out, "**Table 3 shape (MP, three inputs).**\n")?;
    writeln!(
        out,
        "| input | RMSE check (m/s^2) | RMSE fit | sigma0 | max abs error / std |"
    )?;
    writeln!(out, "|---|---|---|---|---|")?;
    for input in InputKind::ALL {
        let r = run(&s, Method::Mp, input, ErrorModel::NineParam)?;
        let z = r
            .params
            .iter()
            .zip(&s.truth)
            .zip(&r.std)
            .map(|((e, t), sd)| ((e - t) / sd).abs())
            .fold(0.0, f64::max);
        writeln!(
            out,
            "| {input} | {} | {} | {} | {:.2} |",
            g4(r.rmse_check.unwrap_or(f64::NAN)),
            g4(r.rmse_fit),
            g4(r.sigma0),
            z
        )?;
    }
    writeln!(
        out,
        "\nAs in the study, MP beats SPS and RLS on check data: the levelling error biases the methods that assume known references. Unlike the study (which found MD's stds 5-10 times smaller than RD's and DD's), here RD and MD carry the same information and report matching stds; DD's are smaller only because denoised samples are treated as independent, which they are not (the result says so in its warnings).\n"
    )?;
    // The 12-parameter model's correlations.
    let r12 = run(&s, Method::Mp, InputKind::Mean, ErrorModel::TwelveParam)?;
    let n12 = ErrorModel::TwelveParam.param_names();
    let idx = |n: &str| n12.iter().position(|x| *x == n).unwrap_or(0);
    writeln!(
        out,
        "## 2. The 12-parameter model: the study's fig. 8 finding\n"
    )?;
    writeln!(
        out,
        "MP with the full M on the same session. A rotation of the whole triad does not change |a|, so three combinations are unobservable; the adjustment names them and holds them with a weak prior (sigma 1), and the correlations show the structure the study measured (99.96 %, 99.99 %, 99.98 %):\n"
    )?;
    writeln!(out, "| pair | correlation |")?;
    writeln!(out, "|---|---|")?;
    for (a, b) in [("mxy", "myx"), ("mxz", "mzx"), ("myz", "mzy")] {
        writeln!(
            out,
            "| {a} / {b} | {:.5} |",
            r12.correlation[(idx(a), idx(b))]
        )?;
    }
    let warns: Vec<String> = r12
        .warnings
        .iter()
        .map(|w| w.to_string())
        .filter(|w| w.starts_with("unobservable"))
        .collect();
    writeln!(
        out,
        "\nUnobservable directions reported: {}.\n",
        warns.len()
    )?;
    if let Some(dir) = figures {
        imu_plot::heatmap(
            &dir.join("correlation_mp_md_12.svg"),
            "mp/md, 12 parameters: parameter correlation",
            &r12,
        )?;
    }
    writeln!(
        out,
        "![The 12-parameter correlation matrix](figures/correlation_mp_md_12.svg)\n"
    )?;
    let r9 = &results[2];
    let mut max9: f64 = 0.0;
    for i in 0..9 {
        for j in 0..i {
            max9 = max9.max(r9.correlation[(i, j)].abs());
        }
    }
    writeln!(
        out,
        "With the 9-parameter (lower-triangular) model the largest |correlation| between any two parameters is {max9:.3}, and the fit is as good: RMSE fit {} (9) vs {} (12) m/s^2.\n",
        g4(r9.rmse_fit),
        g4(r12.rmse_fit)
    )?;
    Ok(())
}

fn groups(v: &[f64]) -> [f64; 3] {
    // RMS over bias, scale and misalignment.
    let rms = |s: &[f64]| (s.iter().map(|x| x * x).sum::<f64>() / s.len() as f64).sqrt();
    [rms(&v[0..3]), rms(&v[3..6]), rms(&v[6..9])]
}

fn monte_carlo(out: &mut String, st: &Settings) -> Result<()> {
    writeln!(out, "## 3. Monte Carlo: {} sessions\n", st.monte_carlo)?;
    writeln!(
        out,
        "Each seed draws new noise, new levelling errors (0.3 deg) and new perturbations of the attitudes. Per method and input: the RMS error of the biases (m/s^2), scale factors and misalignments (rad) over all seeds, and the ratio of the observed scatter of each estimate to its mean reported standard deviation (1 when the stds are honest), averaged over the parameters of the group.\n"
    )?;
    writeln!(
        out,
        "| method/input | bias RMS error | scale RMS error | misalignment RMS error | scatter/std: bias | scale | misalignment | RMSE check |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|---|")?;
    let sessions: Vec<Session> = (0..st.monte_carlo)
        .map(|k| session(1000 + k, 0.3))
        .collect::<Result<_>>()?;
    for method in Method::ALL {
        for input in InputKind::ALL {
            let mut err: Vec<Vec<f64>> = vec![Vec::new(); 9];
            let mut est: Vec<Vec<f64>> = vec![Vec::new(); 9];
            let mut sd: Vec<Vec<f64>> = vec![Vec::new(); 9];
            let mut rc = Vec::new();
            for s in &sessions {
                let r = run(s, method, input, ErrorModel::NineParam)?;
                for i in 0..9 {
                    err[i].push(r.params[i] - s.truth[i]);
                    est[i].push(r.params[i]);
                    sd[i].push(r.std[i]);
                }
                rc.push(r.rmse_check.unwrap_or(f64::NAN));
            }
            let rms_err: Vec<f64> = err
                .iter()
                .map(|e| (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt())
                .collect();
            let ratio: Vec<f64> = (0..9)
                .map(|i| {
                    let n = est[i].len() as f64;
                    let m = est[i].iter().sum::<f64>() / n;
                    let scatter =
                        (est[i].iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
                    let rep = (sd[i].iter().map(|x| x * x).sum::<f64>() / n).sqrt();
                    scatter / rep
                })
                .collect();
            let e = groups(&rms_err);
            let mean3 = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
            let rcm = rc.iter().sum::<f64>() / rc.len() as f64;
            writeln!(
                out,
                "| {method}/{input} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {} |",
                g4(e[0]),
                g4(e[1]),
                g4(e[2]),
                mean3(&ratio[0..3]),
                mean3(&ratio[3..6]),
                mean3(&ratio[6..9]),
                g4(rcm)
            )?;
        }
    }
    writeln!(
        out,
        "\nMP's ratios near 1 say its stds are honest on RD and MD. With RD and DD, SPS and RLS take their stds from the sample noise, which the levelling error (a systematic error, new in every session) does not show, so their bias and misalignment errors are many times their stds. With MD the misclosure of the six means inflates sigma0 (to about 90 at 0.3 deg) and with it the stds, which then roughly cover the bias and misalignment errors but overstate the scale factors' (ratio far below 1). DD's stds are too small for every method, as its warning says.\n"
    )?;
    Ok(())
}

/// Section 7: the planner against the designs users record, by Monte Carlo.
fn planner(out: &mut String, st: &Settings) -> Result<()> {
    use imu_lsq::{DesignCriterion, greedy_design, pose_information, predicted_std};
    use imu_model::nalgebra::{DMatrix, Vector3};
    use rand_distr::{Distribution, Normal};
    let model = ErrorModel::NineParam;
    let sim = synth::phone_accel();
    let truth = sim.truth;
    let want = truth.params(model)?;
    let s = crate::site();
    let g = imu_model::normal_gravity_mps2(s.latitude_deg, s.height_m)?;
    let (sigma, per_pose, runs) = (sim.noise, 100usize, st.monte_carlo.max(2) as usize * 2);
    let mean_cov = Matrix3::identity() * (sigma * sigma / per_pose as f64);
    // The 26 cube directions: faces, then edges, then corners (the report's sessions record
    // faces and then edges and corners).
    let mut cube: Vec<Vector3<f64>> = Vec::new();
    for nonzero in 1..=3 {
        for x in -1i32..=1 {
            for y in -1i32..=1 {
                for z in -1i32..=1 {
                    if [x, y, z].iter().filter(|v| **v != 0).count() == nonzero {
                        cube.push(Vector3::new(x as f64, y as f64, z as f64).normalize());
                    }
                }
            }
        }
    }
    let zero = DMatrix::<f64>::zeros(9, 9);
    let planned: Vec<Vector3<f64>> = greedy_design(
        model,
        &truth,
        g,
        &mean_cov,
        &zero,
        &cube,
        26,
        &DesignCriterion::DOptimal,
        |_| false,
    )?
    .iter()
    .map(|st| cube[st.candidate])
    .collect();
    let predicted = |dirs: &[Vector3<f64>]| -> Result<Vec<f64>> {
        let mut n = zero.clone();
        for d in dirs {
            n += pose_information(model, &truth, g, d, &mean_cov)?;
        }
        Ok(predicted_std(&n, 1.0)?)
    };
    writeln!(
        out,
        "## 7. Which poses: the planner against the usual designs
"
    )?;
    writeln!(
        out,
        "`imu-calib plan` predicts each parameter's std after any further pose from the information that pose adds to MP (`imu_lsq::pose_information`) and chooses the next pose greedily (D-optimal). Here, for the simulated phone ({per_pose} samples per pose, noise {sigma} m/s^2 per axis), the RMS over each group of the predicted std, beside the observed scatter of MP/MD over {runs} simulated sessions of the same design (ratio observed / predicted, near 1 when the prediction holds), for: the six faces (what SPS records), the 26 cube attitudes in the order faces, edges, corners (the report's sessions), random attitudes (new ones in every session, as imu_tk recommends), and the planner's design from scratch.\n"
    )?;
    writeln!(
        out,
        "| design | poses | predicted std: bias | scale | misalignment | observed / predicted: bias | scale | misalignment |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|---|")?;
    let mut rng = ChaCha12Rng::seed_from_u64(st.seed ^ 0x91a0);
    let noise = Normal::new(0.0, sigma)?;
    let unit = Normal::new(0.0, 1.0)?;
    let mut setup = Setup::new(SensorKind::Accelerometer, g);
    setup.input = InputKind::Mean;
    for design in ["six faces", "cube, faces first", "random", "planned"] {
        for count in [6usize, 10, 12, 16, 24] {
            if design == "six faces" && count != 6 {
                continue;
            }
            let fixed: Option<Vec<Vector3<f64>>> = match design {
                "six faces" => Some(cube[..6].to_vec()),
                "cube, faces first" => Some(cube[..count].to_vec()),
                "planned" => Some(planned[..count].to_vec()),
                _ => None,
            };
            let (mut sum2, mut pred) = (vec![0.0; 9], vec![0.0; 9]);
            let mut fitted = 0usize;
            let mut refusal: Option<String> = None;
            for _ in 0..runs {
                let dirs = match &fixed {
                    Some(d) => d.clone(),
                    None => (0..count)
                        .map(|_| {
                            Vector3::new(
                                unit.sample(&mut rng),
                                unit.sample(&mut rng),
                                unit.sample(&mut rng),
                            )
                            .normalize()
                        })
                        .collect(),
                };
                for (p, v) in pred.iter_mut().zip(predicted(&dirs)?) {
                    *p += v * v / runs as f64;
                }
                let poses: Vec<StaticPose> = dirs
                    .iter()
                    .enumerate()
                    .map(|(k, d)| {
                        let l = truth.forward(&(d * g));
                        let samples = (0..per_pose)
                            .map(|_| {
                                l + Vector3::new(
                                    noise.sample(&mut rng),
                                    noise.sample(&mut rng),
                                    noise.sample(&mut rng),
                                )
                            })
                            .collect();
                        StaticPose::new(format!("pose {k}"), samples)
                    })
                    .collect();
                match imu_lsq::mp(&poses, &setup, &MpOptions::default()) {
                    Ok(r) => {
                        fitted += 1;
                        for i in 0..9 {
                            sum2[i] += (r.params[i] - want[i]).powi(2);
                        }
                    }
                    Err(e) => refusal = Some(e.to_string()),
                }
            }
            let pred: Vec<f64> = pred.iter().map(|v| v.sqrt()).collect();
            let pg = groups(&pred);
            if fitted < runs {
                writeln!(
                    out,
                    "| {design} | {count} | {} | {} | {} | MP fails in {} of {runs}: {} | | |",
                    g4(pg[0]),
                    g4(pg[1]),
                    g4(pg[2]),
                    runs - fitted,
                    refusal
                        .as_deref()
                        .unwrap_or("")
                        .split(';')
                        .next()
                        .unwrap_or("")
                )?;
                continue;
            }
            let obs: Vec<f64> = sum2.iter().map(|v| (v / runs as f64).sqrt()).collect();
            let og = groups(&obs);
            writeln!(
                out,
                "| {design} | {count} | {} | {} | {} | {:.2} | {:.2} | {:.2} |",
                g4(pg[0]),
                g4(pg[1]),
                g4(pg[2]),
                og[0] / pg[0],
                og[1] / pg[1],
                og[2] / pg[2]
            )?;
        }
    }
    // Poses the planner's design needs for the accuracy of the 24-pose session design,
    // group by group (RMS std over the group).
    let target = groups(&predicted(&cube[..24])?);
    let mut needed = None;
    for k in 1..=planned.len() {
        let pg = groups(&predicted(&planned[..k])?);
        if (0..3).all(|j| pg[j] <= target[j]) {
            needed = Some(k);
            break;
        }
    }
    let needed = needed.map_or("more than 26".to_string(), |k| k.to_string());
    writeln!(
        out,
        "\nThe six faces cannot determine nine parameters by MP (the predicted misalignment std stays at the prior's scale, and MP refuses fewer than nine distinct attitudes; at exactly nine it has no redundancy and reports no covariance, so the table starts at ten). The planned design reaches the 24-attitude session's accuracy in every group (RMS std) with {needed} poses. Random attitudes are as good on average at 24 poses but vary from session to session (the averaged ratios hide sessions whose attitudes bunch together). The twelve-parameter model's rotation is unobservable from magnitudes whatever the design, and the planner reports it as undetermined.\n"
    )?;
    Ok(())
}

fn sweep_figure(path: &Path, curve: &[(f64, [f64; 3])]) -> Result<()> {
    use plotters::prelude::*;
    fn e<E: std::fmt::Display>(x: E) -> anyhow::Error {
        anyhow::anyhow!("plot: {x}")
    }
    let root = SVGBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let top = curve.iter().flat_map(|c| c.1).fold(0.0, f64::max) * 1.1;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "RMSE on check data against levelling error (MD input)",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..2.1, 0.0..top)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("levelling error, deg (std per axis)")
        .y_desc("RMSE check, m/s^2")
        .draw()
        .map_err(e)?;
    for (k, (name, color)) in [("SPS", RED), ("RLS", GREEN), ("MP", BLUE)]
        .into_iter()
        .enumerate()
    {
        chart
            .draw_series(LineSeries::new(
                curve.iter().map(|c| (c.0, c.1[k])),
                color.stroke_width(2),
            ))
            .map_err(e)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        chart
            .draw_series(
                curve
                    .iter()
                    .map(|c| Circle::new((c.0, c.1[k]), 4, color.filled())),
            )
            .map_err(e)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE)
        .border_style(BLACK)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

fn sweep(out: &mut String, st: &Settings, figures: Option<&Path>) -> Result<()> {
    let mut curve: Vec<(f64, [f64; 3])> = Vec::new();
    writeln!(
        out,
        "## 4. Why SPS and RLS lose to MP: error against levelling error\n"
    )?;
    writeln!(
        out,
        "MD input, {} seeds per row; RMS parameter errors (bias m/s^2, scale, misalignment rad) and RMSE on check data.\n",
        st.sweep_seeds
    )?;
    writeln!(
        out,
        "| levelling error (deg, std per axis) | SPS bias / scale / misal. | RLS bias / scale / misal. | MP bias / scale / misal. | RMSE check SPS / RLS / MP |"
    )?;
    writeln!(out, "|---|---|---|---|---|")?;
    for level in [0.0, 0.25, 0.5, 1.0, 2.0] {
        let mut rows: Vec<Vec<[f64; 4]>> = vec![Vec::new(); 3];
        for k in 0..st.sweep_seeds {
            let s = session(5000 + k, level)?;
            for (mi, m) in Method::ALL.iter().enumerate() {
                let r = run(&s, *m, InputKind::Mean, ErrorModel::NineParam)?;
                let e: Vec<f64> = r.params.iter().zip(&s.truth).map(|(a, b)| a - b).collect();
                let g = groups(&e);
                rows[mi].push([g[0], g[1], g[2], r.rmse_check.unwrap_or(f64::NAN)]);
            }
        }
        let agg = |v: &[[f64; 4]], j: usize| {
            (v.iter().map(|x| x[j] * x[j]).sum::<f64>() / v.len() as f64).sqrt()
        };
        write!(out, "| {level} |")?;
        for r in &rows {
            write!(
                out,
                " {} / {} / {} |",
                g4(agg(r, 0)),
                g4(agg(r, 1)),
                g4(agg(r, 2))
            )?;
        }
        writeln!(
            out,
            " {} / {} / {} |",
            g4(agg(&rows[0], 3)),
            g4(agg(&rows[1], 3)),
            g4(agg(&rows[2], 3))
        )?;
        curve.push((
            level,
            [agg(&rows[0], 3), agg(&rows[1], 3), agg(&rows[2], 3)],
        ));
    }
    writeln!(
        out,
        "\nMP does not depend on levelling; SPS and RLS degrade with it (at 0 deg they are as good as MP).\n"
    )?;
    if let Some(dir) = figures {
        sweep_figure(&dir.join("levelling_sweep.svg"), &curve)?;
    }
    writeln!(
        out,
        "![RMSE on check data against levelling error](figures/levelling_sweep.svg)\n"
    )?;
    Ok(())
}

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

fn xsens(out: &mut String, root: &Path) -> Result<()> {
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

fn gyro(out: &mut String, root: &Path) -> Result<()> {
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
        "\nThe study stops at the bias because Earth rate is below a MEMS gyroscope's noise. Here, an Xsens with about 4770 counts per rad/s, Earth rate is 0.35 counts, the same order as the noise of a pose mean, and the bias-only magnitude adjustment does not even settle; `calibrate --sensor gyro` therefore decides from the data before iterating and takes the bias from the {} pose means (sigma0 {:.2}: the means scatter more than their white noise, so the std is scaled by it); the rotations between poses give the scale and misalignment without a rate table (the bias here comes from the initial still period). Std of the diagonal of M (about the inverse scales): {:.2} / {:.2} / {:.2} counts per rad/s.\n",
        gb.poses_used, gb.sigma0, rot.std[3], rot.std[4], rot.std[5]
    )?;
    Ok(())
}

/// The whole report.
pub fn generate(root: &Path, st: &Settings, figures: Option<&Path>) -> Result<String> {
    let mut out = String::new();
    writeln!(out, "# imu-calib report\n")?;
    writeln!(
        out,
        "Generated by `cargo xtask report` (xtask/src/report.rs): session seed {}, {} Monte Carlo seeds, {} seeds per sweep row. Every number below is recomputed from the code; `cargo test -p xtask --test report` checks that this file is what the code produces now.\n",
        st.seed, st.monte_carlo, st.sweep_seeds
    )?;
    tables(&mut out, st, figures)?;
    monte_carlo(&mut out, st)?;
    sweep(&mut out, st, figures)?;
    xsens(&mut out, root)?;
    gyro(&mut out, root)?;
    planner(&mut out, st)?;
    Ok(out)
}
