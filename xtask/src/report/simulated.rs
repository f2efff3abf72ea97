//! Sections 1-3 of the report: one simulated session (the study's tables 3 and 4), the
//! Monte Carlo of every method and input, and the levelling-error sweep.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use imu_calibrate::{CalibrationResult, ErrorModel, InputKind, Method};

use super::{Session, Settings, g4, groups, run, session};

/// Table 4's shape: parameters of every method on MD input, with truth and errors; and table
/// 3's: MP on the three inputs.
pub(super) fn tables(out: &mut String, st: &Settings, figures: Option<&Path>) -> Result<()> {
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
            std::fs::write(
                dir.join(format!("residuals_{m}_{i}.svg")),
                imu_plot::histogram(
                    &format!("{m}/{i}: |corrected| - g over the check samples"),
                    "residual (m/s^2)",
                    &r.check_residuals,
                )?,
            )?;
        }
        let labelled: Vec<(String, &CalibrationResult)> = combos
            .iter()
            .zip(&results)
            .map(|((m, i), r)| (format!("{m}/{i}"), r))
            .collect();
        std::fs::write(
            dir.join("parameters_md.svg"),
            imu_plot::parameters("m/s^2", &labelled)?,
        )?;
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
        "\nAs in the study, MP beats SPS and RLS on check data: the levelling error biases the methods that assume known references. Unlike the study (which found MD's stds 5-10 times smaller than RD's and DD's), here RD and MD carry the same information and report matching stds, and so does DD: denoising takes the noise out of the samples (DD's fit RMS is a seventh of RD's) but hardly any out of the estimate, so DD's variance factor takes each pose's scatter from its samples before denoising (`Setup::undenoised`), and its sigma0 is RD's.\n"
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
        std::fs::write(
            dir.join("correlation_mp_md_12.svg"),
            imu_plot::heatmap("mp/md, 12 parameters: parameter correlation", &r12)?,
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

pub(super) fn monte_carlo(out: &mut String, st: &Settings) -> Result<()> {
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
        "\nMP's ratios near 1 say its stds are honest on RD, MD and DD. With RD and DD, SPS and RLS take their stds from the sample noise, which the levelling error (a systematic error, new in every session) does not show, so their bias and misalignment errors are many times their stds. With MD the misclosure of the six means inflates sigma0 (to about 90 at 0.3 deg) and with it the stds, which then roughly cover the bias and misalignment errors but overstate the scale factors' (ratio far below 1). DD's ratios are RD's: its variance factor takes each pose's scatter from the samples before denoising; taken from the denoised samples' own scatter, its stds would be 5-8 times too small.\n"
    )?;
    Ok(())
}

fn sweep_figure(path: &Path, curve: &[(f64, [f64; 3])]) -> Result<()> {
    let of = |k: usize| -> Vec<(f64, f64)> { curve.iter().map(|c| (c.0, c.1[k])).collect() };
    let (sps, rls, mp) = (of(0), of(1), of(2));
    let series = |label, points| imu_plot::Series { label, points };
    let svg = imu_plot::lines(
        "RMSE on check data against levelling error (MD input)",
        "levelling error, deg (std per axis)",
        "RMSE check, m/s^2",
        &[series("SPS", &sps), series("RLS", &rls), series("MP", &mp)],
    )?;
    std::fs::write(path, svg)?;
    Ok(())
}

pub(super) fn sweep(out: &mut String, st: &Settings, figures: Option<&Path>) -> Result<()> {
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
