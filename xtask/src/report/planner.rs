//! Section 4 of the report: the planner's predicted stds against the scatter of MP over
//! simulated sessions of each design.

use std::fmt::Write as _;

use anyhow::Result;
use imu_lsq::{InputKind, MpOptions, Setup};
use imu_model::nalgebra::Matrix3;
use imu_model::{ErrorModel, SensorKind, StaticPose};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;

use super::{Settings, g4, groups};
use crate::synth::{self};

/// Section 7: the planner against the designs users record, by Monte Carlo.
pub(super) fn planner(out: &mut String, st: &Settings) -> Result<()> {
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
