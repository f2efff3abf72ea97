//! A recording being made: its log grows piece by piece (the rows a logger wrote since the
//! last read), and what follows it looks at the part the next decision needs, judged by the
//! levels of the last analysis of the whole recording.
//!
//! Its start is read and analysed as [`Recording::from_log`] does; each later piece is
//! converted by the units decided then and appended ([`Log::append`]). The whole recording
//! is analysed again only when asked ([`LiveRecording::whole`]: when a pose ends, and at the
//! end), and a part of it ([`LiveRecording::part_from`]) is analysed with the whole's levels
//! (the still level, the rate, the burst level:
//! [`imu_io_oars::analyse_with_levels`]), in time that follows the part, not the recording.
//!
//! ```
//! use imu_calibrate::live::LiveRecording;
//! use imu_calibrate::io::{Stream, StreamKind};
//! use imu_calibrate::nalgebra::Vector3;
//! use imu_calibrate::{AnalysisOptions, Log};
//! use imu_calibrate::units::DeclaredUnits;
//! // 100 Hz, still: the first 5 s, then 10 s more in pieces of 1 s.
//! let piece = |from: i64, to: i64| {
//!     let t: Vec<i64> = (from..to).map(|i| i * 10_000_000).collect();
//!     let v = t.iter().enumerate().map(|(i, _)| {
//!         Vector3::new(1e-3 * ((from as usize + i) * 7919 % 13) as f64, 0.0, 9.81)
//!     }).collect();
//!     let mut log = Log::default();
//!     log.streams.insert(StreamKind::Accelerometer, Stream::new(StreamKind::Accelerometer, t, v));
//!     log
//! };
//! let opts = AnalysisOptions::default();
//! let mut live = LiveRecording::new("logger", piece(0, 500), &DeclaredUnits::si(), &opts)?;
//! for k in 5..15 {
//!     live.append(piece(k * 100, (k + 1) * 100));
//! }
//! let part = live.part_from(10_000_000_000); // the last 5 s, by the first 5 s' levels
//! assert_eq!(part.segmentation.accel_segments.len(), 1);
//! let whole = live.whole()?; // analysed again: one pose of 15 s
//! assert_eq!(whole.log.stream_for(imu_calibrate::SensorKind::Accelerometer).unwrap().len(), 1500);
//! assert_eq!(whole.segments(imu_calibrate::SensorKind::Accelerometer).len(), 1);
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use imu_io_oars::{Analysis, AnalysisOptions, Log};

use crate::units::DeclaredUnits;
use crate::{CalibrateError, Recording};

/// A recording being made (see the module's account).
#[derive(Clone, Debug)]
pub struct LiveRecording {
    recording: Recording,
    /// Samples of the log when it was last analysed whole.
    analysed_samples: usize,
}

impl LiveRecording {
    /// The start of a recording: units resolved, converted and checked, analysed whole.
    pub fn new(
        name: impl Into<String>,
        log: Log,
        units: &DeclaredUnits,
        analysis: &AnalysisOptions,
    ) -> Result<Self, CalibrateError> {
        Ok(Self::from_recording(Recording::from_log(
            name, log, units, analysis,
        )?))
    }

    /// A recording read and analysed whole, to grow from here.
    pub fn from_recording(recording: Recording) -> Self {
        let analysed_samples = samples(&recording.log);
        Self {
            recording,
            analysed_samples,
        }
    }

    /// Adds the rows read since: converted by the units of the start, appended.
    pub fn append(&mut self, mut piece: Log) {
        crate::units::convert_piece(&mut piece, &self.recording.input_units);
        self.recording.log.append(piece);
    }

    /// The log so far (in SI units, or counts).
    pub fn log(&self) -> &Log {
        &self.recording.log
    }

    /// The recording's name, for messages.
    pub fn name(&self) -> &str {
        &self.recording.name
    }

    /// The options it is analysed with.
    pub fn analysis_options(&self) -> &AnalysisOptions {
        &self.recording.analysis_options
    }

    /// The time the recording's seconds count from, ns.
    pub fn time_origin_ns(&self) -> i64 {
        self.recording.time_origin_ns()
    }

    /// The samples (of all streams) the log has grown by since it was last analysed whole.
    pub fn samples_since_whole(&self) -> usize {
        samples(&self.recording.log) - self.analysed_samples
    }

    /// The samples (of all streams) the log had when it was last analysed whole.
    pub fn samples_at_whole(&self) -> usize {
        self.analysed_samples
    }

    /// The whole recording so far, analysed as `calibrate` analyses it (again, when it grew
    /// since the last call: time that grows with the recording), its units checked again
    /// against all its readings.
    pub fn whole(&mut self) -> Result<&Recording, CalibrateError> {
        let now = samples(&self.recording.log);
        if now != self.analysed_samples {
            self.recording.reanalyse()?;
            self.analysed_samples = now;
        }
        Ok(&self.recording)
    }

    /// The recording from `start_ns` on, analysed with the levels of the last whole analysis:
    /// past [`AnalysisOptions::part_margin_s`] from its start, what an analysis of the whole
    /// with those levels finds there.
    pub fn part_from(&self, start_ns: i64) -> Analysis {
        let r = &self.recording;
        imu_io_oars::analyse_with_levels(
            &r.log.tail_from(start_ns),
            &r.analysis_options,
            &r.analysis.levels,
        )
    }

    /// The whole recording, analysed.
    pub fn into_whole(mut self) -> Result<Recording, CalibrateError> {
        self.whole()?;
        Ok(self.recording)
    }
}

fn samples(log: &Log) -> usize {
    log.streams.values().map(|s| s.len()).sum()
}
