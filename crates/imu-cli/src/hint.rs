//! The command line's words for the library's hints: each [`Setting`] is a flag.

use imu_calibrate::{CalibrationReport, Hint, Setting, Warning};

/// The flag of a setting and the placeholder of its value.
pub fn flag(setting: Setting) -> (&'static str, &'static str) {
    match setting {
        Setting::AccelUnits => ("--accel-units", "UNIT"),
        Setting::GyroUnits => ("--gyro-units", "UNIT"),
        Setting::SampleRate => ("--rate", "HZ"),
        Setting::Columns => ("--columns", "t,ax,ay,az"),
        Setting::Format => ("--format", "FORMAT"),
        Setting::Latitude => ("--latitude", "DEG"),
        Setting::Height => ("--height", "METRES"),
        Setting::Gravity => ("--gravity", "M/S^2"),
        Setting::Model => ("--model", "MODEL"),
        Setting::Sensor => ("--sensor", "SENSOR"),
        Setting::Method => ("--method", "METHOD"),
        Setting::InitStill => ("--init-still", "SECONDS"),
        Setting::AccelCalibration => ("--accel-calib", "FILE"),
        Setting::GyroBias => ("--gyro-bias", "SOURCE"),
        Setting::CalibrationFile => ("--out", "FILE"),
        Setting::UpdateRate => ("--update-rate", "HZ"),
        Setting::KalibrNoise => ("--noise-from", "imu.yaml"),
        Setting::GyroModel => ("--gyro-model", "MODEL"),
        Setting::StillCalibration => ("--calibration", "FILE"),
        Setting::GyroScale => ("--gyro-scale-guess", "COUNTS_PER_RAD_S"),
        Setting::ReplaceOutputs => ("--force", ""),
        Setting::FollowIdle => ("--idle", "SECONDS"),
        Setting::RosTopic => ("--topic", "TOPIC"),
        // A setting newer than this front end: its description, not a flag.
        _ => ("", ""),
    }
}

/// `pass --accel-units g` (or `pass --latitude DEG` where the value is the user's).
pub fn words(hint: &Hint) -> String {
    match (hint.setting, flag(hint.setting)) {
        (Setting::ReplaceOutputs, _) => "pass --force to replace it (never an input)".into(),
        (Setting::CalibrationFile, _) => {
            "write the calibration file with `imu-calib calibrate LOG --out FILE`".into()
        }
        (Setting::KalibrNoise, _) => {
            "pass --noise-from imu.yaml (as `imu-calib allan --kalibr imu.yaml STILL_LOG` writes it) or --noise-from STILL_LOG"
                .into()
        }
        (s, ("", _)) => format!("set {s}"),
        (_, (name, placeholder)) => {
            let mut words = format!(
                "pass {name} {}",
                hint.value.as_deref().unwrap_or(placeholder)
            );
            for s in &hint.also {
                match flag(*s) {
                    ("", _) => words += &format!(" and set {s}"),
                    (f, p) => words += &format!(" and {f} {p}"),
                }
            }
            words
        }
    }
}

/// A warning's line: its message, and the flag that would address it.
pub fn warning_line(w: &Warning) -> String {
    match &w.hint {
        Some(h) => format!("{} ({})", w.message, words(h)),
        None => w.message.clone(),
    }
}

/// The comparison table and, with `notes_too`, its notes worded with the flags.
pub fn table(report: &CalibrationReport, notes_too: bool) -> String {
    let mut s = report.table();
    let notes = report.notes();
    if notes_too && !notes.is_empty() {
        s += "\n";
        for n in notes {
            let text = match &n.hint {
                Some(h) => format!("{} ({})", n.message, words(h)),
                None => n.message,
            };
            s += &format!("note ({}): {text}\n", n.fits.join(", "));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    /// The values the flags take are the library's names: each parses there (one
    /// vocabulary for both front ends).
    #[test]
    fn every_flag_value_is_a_library_name() {
        use crate::calibrate::{InputArg, MethodArg, RobustKind, value_name};
        use crate::input::FormatArg;
        use clap::ValueEnum;
        for m in MethodArg::value_variants() {
            imu_calibrate::methods_named(&value_name(*m)).unwrap();
        }
        for i in InputArg::value_variants() {
            imu_calibrate::inputs_named(&value_name(*i)).unwrap();
        }
        for r in RobustKind::value_variants() {
            value_name(*r)
                .parse::<imu_calibrate::RobustWeights>()
                .unwrap();
        }
        for f in FormatArg::value_variants() {
            let name = value_name(*f);
            // Text and mapping need their columns or file, given by flags of their own.
            if !matches!(f, FormatArg::Text | FormatArg::Mapping) {
                imu_calibrate::Format::named(&name).unwrap();
            }
        }
    }

    /// Every setting the library can hint at is worded as a flag some subcommand takes.
    #[test]
    fn every_setting_is_a_flag_of_the_cli() {
        let cmd = crate::Cli::command();
        let longs: Vec<String> = cmd
            .get_subcommands()
            .flat_map(|s| s.get_arguments())
            .chain(cmd.get_arguments())
            .filter_map(|a| a.get_long().map(|l| format!("--{l}")))
            .collect();
        for s in Setting::ALL {
            let (f, _) = flag(s);
            assert!(longs.iter().any(|l| l == f), "{s:?}: `{f}` is no flag");
        }
    }
}
