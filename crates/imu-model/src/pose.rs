//! Static poses: the samples of one still attitude, and the six reference faces of table 2.

use std::fmt;

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::ModelError;

/// The samples one sensor delivered while the device sat still in one attitude.
///
/// ```
/// use imu_model::StaticPose;
/// use nalgebra::Vector3;
/// let pose = StaticPose::new("face 1", vec![Vector3::new(1.0, 0.0, 9.8), Vector3::new(3.0, 0.0, 9.8)]);
/// let st = pose.statistics().unwrap();
/// assert_eq!(st.mean, Vector3::new(2.0, 0.0, 9.8));
/// assert_eq!(st.covariance[(0, 0)], 2.0);          // sample covariance, n - 1
/// assert_eq!(st.covariance_of_mean[(0, 0)], 1.0);  // divided by n
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct StaticPose {
    /// A name to report the pose by (a segment number, a face, a time span).
    pub label: String,
    /// The sensor's samples, in its own units.
    pub samples: Vec<Vector3<f64>>,
    /// The covariance of the pose's mean when it is known from elsewhere (MD input): e.g.
    /// the Allan variance at the pose's length from a still recording, which holds the
    /// serial correlation of a real sensor (bias instability) that the sample covariance
    /// over `n` ignores. `None`: the sample covariance over `n`.
    pub mean_covariance: Option<Matrix3<f64>>,
}

/// Mean and spread of a pose's samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseStatistics {
    /// Number of samples.
    pub count: usize,
    /// Sample mean.
    pub mean: Vector3<f64>,
    /// Sample covariance (divisor `n - 1`; zero for a single sample).
    pub covariance: Matrix3<f64>,
    /// Covariance of the mean (MD input): the pose's [`StaticPose::mean_covariance`] where
    /// given, else `covariance / n`.
    pub covariance_of_mean: Matrix3<f64>,
}

impl StaticPose {
    /// A pose from its label and samples.
    pub fn new(label: impl Into<String>, samples: Vec<Vector3<f64>>) -> Self {
        Self {
            label: label.into(),
            samples,
            mean_covariance: None,
        }
    }

    /// The same pose with the covariance of its mean given (see
    /// [`StaticPose::mean_covariance`]).
    ///
    /// ```
    /// use imu_model::StaticPose;
    /// use nalgebra::{Matrix3, Vector3};
    /// let p = StaticPose::new("p", vec![Vector3::zeros(), Vector3::repeat(2.0)])
    ///     .with_mean_covariance(Matrix3::identity() * 0.25);
    /// assert_eq!(p.statistics().unwrap().covariance_of_mean, Matrix3::identity() * 0.25);
    /// ```
    pub fn with_mean_covariance(mut self, c: Matrix3<f64>) -> Self {
        self.mean_covariance = Some(c);
        self
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True when the pose holds no sample.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Mean and covariance, in one pass ([`moments`]).
    pub fn statistics(&self) -> Result<PoseStatistics, ModelError> {
        self.statistics_from(&moments(&self.samples))
    }

    /// The pose's statistics from its [`Moments`] (as [`moments`] computed them from
    /// [`StaticPose::samples`]).
    pub fn statistics_from(&self, m: &Moments) -> Result<PoseStatistics, ModelError> {
        let n = m.count;
        if n == 0 {
            return Err(ModelError::EmptyPose(self.label.clone()));
        }
        let covariance = if n > 1 {
            m.scatter / (n - 1) as f64
        } else {
            Matrix3::zeros()
        };
        Ok(PoseStatistics {
            count: n,
            mean: m.mean,
            covariance,
            covariance_of_mean: self.mean_covariance.unwrap_or(covariance / n as f64),
        })
    }
}

/// What one pass over a pose's samples gives: count, mean, scatter about the mean and
/// whether every reading is one ([`moments`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moments {
    /// Number of samples.
    pub count: usize,
    /// Sample mean (zero without samples).
    pub mean: Vector3<f64>,
    /// `sum (s - mean)(s - mean)^T`.
    pub scatter: Matrix3<f64>,
    /// Every component of every sample is finite and within [`crate::MAX_ABS_READING`].
    pub in_range: bool,
}

/// Count, mean and scatter of `samples` in one pass, and whether they are all readings.
///
/// The sums are taken about the first sample (the shifted-data algorithm): for a still
/// pose every sample is within the noise of the mean, so nothing cancels even for raw ADC
/// counts with an offset of 30,000 and a noise of a few counts. The loop is written so that
/// it vectorises, and is compiled a second time for AVX2 (chosen at run time): 3x faster on
/// the benchmark machine, within 1.8x of a plain sum over the same memory.
///
/// ```
/// use imu_model::moments;
/// use nalgebra::Vector3;
/// let s = [Vector3::new(1e9 + 1.0, 0.0, 0.0), Vector3::new(1e9 - 1.0, 2.0, 0.0)];
/// let m = moments(&s);
/// assert_eq!(m.mean, Vector3::new(1e9, 1.0, 0.0));
/// assert_eq!(m.scatter[(0, 0)], 2.0);
/// assert_eq!(m.scatter[(0, 1)], -2.0);
/// assert!(m.in_range);
/// assert!(!moments(&[Vector3::new(f64::NAN, 0.0, 0.0)]).in_range);
/// ```
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
pub fn moments(samples: &[Vector3<f64>]) -> Moments {
    let n = samples.len();
    let Some(s0) = samples.first().copied() else {
        return Moments {
            count: 0,
            mean: Vector3::zeros(),
            scatter: Matrix3::zeros(),
            in_range: true,
        };
    };
    // Four samples at a time as twelve lanes (x y z x y z ...), so that the loop vectorises:
    // per lane the sum of d = s - s0, of d^2, of d times the next component of the same
    // sample (xy, yz, zx) and the largest |s|; non-finite values show in the sums.
    let shift: [f64; 12] = std::array::from_fn(|j| s0[j % 3]);
    let (mut sum, mut sq, mut cross, mut amax) =
        ([0.0f64; 12], [0.0f64; 12], [0.0f64; 12], [0.0f64; 12]);
    let mut chunks = samples.chunks_exact(4);
    for ch in &mut chunks {
        let c: [f64; 12] = std::array::from_fn(|j| ch[j / 3][j % 3]);
        let d: [f64; 12] = std::array::from_fn(|j| c[j] - shift[j]);
        // The next component within the sample: y z x for x y z.
        let next: [f64; 12] = std::array::from_fn(|j| d[j - j % 3 + (j % 3 + 1) % 3]);
        for j in 0..12 {
            sum[j] += d[j];
            sq[j] += d[j] * d[j];
            cross[j] += d[j] * next[j];
            amax[j] = amax[j].max(c[j].abs());
        }
    }
    for s in chunks.remainder() {
        for k in 0..3 {
            let d = s[k] - s0[k];
            sum[k] += d;
            sq[k] += d * d;
            cross[k] += d * (s[(k + 1) % 3] - s0[(k + 1) % 3]);
            amax[k] = amax[k].max(s[k].abs());
        }
    }
    // t: sums of dx dy dz, dx^2 dy^2 dz^2, dx dy, dx dz, dy dz.
    let mut t = [0.0f64; 9];
    for (j, ((s, q), c)) in sum.iter().zip(&sq).zip(&cross).enumerate() {
        let k = j % 3;
        t[k] += s;
        t[3 + k] += q;
        // Lane k's product is xy, yz or zx.
        t[[6, 8, 7][k]] += c;
    }
    let ok = amax.iter().all(|&a| a <= crate::MAX_ABS_READING) && t.iter().all(|v| v.is_finite());
    let nf = n as f64;
    let d = Vector3::new(t[0], t[1], t[2]) / nf;
    // sum (s - mean)(s - mean)^T = sum d d^T - n dbar dbar^T.
    let (xx, yy, zz) = (
        t[3] - nf * d.x * d.x,
        t[4] - nf * d.y * d.y,
        t[5] - nf * d.z * d.z,
    );
    let (xy, xz, yz) = (
        t[6] - nf * d.x * d.y,
        t[7] - nf * d.x * d.z,
        t[8] - nf * d.y * d.z,
    );
    Moments {
        count: n,
        mean: s0 + d,
        scatter: Matrix3::new(
            xx.max(0.0),
            xy,
            xz,
            xy,
            yy.max(0.0),
            yz,
            xz,
            yz,
            zz.max(0.0),
        ),
        in_range: ok,
    }
}

/// One of the six attitudes of the six-position static test (method.md table 2).
///
/// The reference specific force is `+g` along the axis that points up (an accelerometer at
/// rest measures the reaction to gravity).
///
/// ```
/// use imu_model::SpsFace;
/// use nalgebra::Vector3;
/// assert_eq!(SpsFace::XUp.reference(9.8), Vector3::new(9.8, 0.0, 0.0));
/// assert_eq!(SpsFace::ZDown.table_index(), 6);
/// let f = SpsFace::from_direction(&Vector3::new(0.1, -9.7, 0.2), 15.0);
/// assert_eq!(f, Some(SpsFace::YDown));
/// // A corner of the cube matches no face.
/// assert_eq!(SpsFace::from_direction(&Vector3::new(1.0, 1.0, 1.0), 15.0), None);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum SpsFace {
    /// Pose 1: X up, Y east, Z north.
    XUp,
    /// Pose 2: X down, Y west, Z north.
    XDown,
    /// Pose 3: X west, Y up, Z north.
    YUp,
    /// Pose 4: X east, Y down, Z north.
    YDown,
    /// Pose 5: X east, Y north, Z up.
    ZUp,
    /// Pose 6: X west, Y north, Z down.
    ZDown,
}

impl SpsFace {
    /// The six faces in table-2 order.
    pub const ALL: [SpsFace; 6] = [
        Self::XUp,
        Self::XDown,
        Self::YUp,
        Self::YDown,
        Self::ZUp,
        Self::ZDown,
    ];

    /// The pose number in table 2 (1 to 6).
    pub const fn table_index(self) -> usize {
        self as usize + 1
    }

    /// The axis that points up or down (0 = X, 1 = Y, 2 = Z).
    pub const fn axis(self) -> usize {
        self as usize / 2
    }

    /// +1 when the axis points up, -1 when down.
    pub const fn sign(self) -> f64 {
        if (self as usize).is_multiple_of(2) {
            1.0
        } else {
            -1.0
        }
    }

    /// The unit direction of the reference specific force in the sensor frame.
    pub fn direction(self) -> Vector3<f64> {
        let mut v = Vector3::zeros();
        v[self.axis()] = self.sign();
        v
    }

    /// The reference specific force for a gravity magnitude (table 2's last column).
    pub fn reference(self, magnitude: f64) -> Vector3<f64> {
        self.direction() * magnitude
    }

    /// The face a pose's label names, for user-given poses: `x_p`/`x_a` (imucal's session
    /// names), `x up`/`x down`, `x+`/`x-`, `+x`/`-x`, any case.
    ///
    /// ```
    /// use imu_model::SpsFace;
    /// assert_eq!(SpsFace::from_label("x_p"), Some(SpsFace::XUp));
    /// assert_eq!(SpsFace::from_label("Z down"), Some(SpsFace::ZDown));
    /// assert_eq!(SpsFace::from_label("y-"), Some(SpsFace::YDown));
    /// assert_eq!(SpsFace::from_label("z_rot"), None);
    /// ```
    pub fn from_label(label: &str) -> Option<SpsFace> {
        let l: String = label
            .trim()
            .to_ascii_lowercase()
            .chars()
            .filter(|c| !matches!(c, ' ' | '_'))
            .collect();
        let (axis, up) = match l.as_str() {
            // imucal's Ferraris session names (x_p: x parallel to gravity's reaction, x_a:
            // antiparallel), and the spellings "x up", "x+", "+x".
            "xp" | "xup" | "x+" | "+x" | "xpos" => (0, true),
            "xa" | "xdown" | "x-" | "-x" | "xneg" => (0, false),
            "yp" | "yup" | "y+" | "+y" | "ypos" => (1, true),
            "ya" | "ydown" | "y-" | "-y" | "yneg" => (1, false),
            "zp" | "zup" | "z+" | "+z" | "zpos" => (2, true),
            "za" | "zdown" | "z-" | "-z" | "zneg" => (2, false),
            _ => return None,
        };
        Some(Self::ALL[axis * 2 + usize::from(!up)])
    }

    /// The face whose direction is within `tolerance_deg` of `v`, if any.
    pub fn from_direction(v: &Vector3<f64>, tolerance_deg: f64) -> Option<SpsFace> {
        let n = v.norm();
        if !(n > 0.0 && n.is_finite()) {
            return None;
        }
        let cos_tol = tolerance_deg.to_radians().cos();
        Self::ALL
            .into_iter()
            .find(|f| f.direction().dot(v) / n >= cos_tol)
    }
}

impl fmt::Display for SpsFace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Self::XUp => "pose 1 (X up)",
            Self::XDown => "pose 2 (X down)",
            Self::YUp => "pose 3 (Y up)",
            Self::YDown => "pose 4 (Y down)",
            Self::ZUp => "pose 5 (Z up)",
            Self::ZDown => "pose 6 (Z down)",
        };
        f.write_str(s)
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp, reason = "exact, representable closed-form values")]
mod tests {
    use super::*;

    #[test]
    fn statistics_against_closed_form() {
        // Samples 33000 + {-1, 0, 1} on x: mean 33000, variance 1 exactly.
        let samples = [-1.0, 0.0, 1.0]
            .iter()
            .map(|&d| Vector3::new(33_000.0 + d, 7.0, -2.0 * d))
            .collect();
        let st = StaticPose::new("p", samples).statistics().unwrap();
        assert_eq!(st.mean, Vector3::new(33_000.0, 7.0, 0.0));
        assert_eq!(st.covariance[(0, 0)], 1.0);
        assert_eq!(st.covariance[(0, 2)], -2.0);
        assert_eq!(st.covariance[(2, 2)], 4.0);
        assert_eq!(st.covariance[(1, 1)], 0.0);
        assert!((st.covariance_of_mean[(2, 2)] - 4.0 / 3.0).abs() < 1e-15);
    }

    /// The one-pass moments against the textbook two-pass formulas, on every remainder of
    /// the four-lane loop and with a large offset (raw counts).
    #[test]
    fn moments_match_two_pass() {
        let mut state = 7u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for n in 1..=13 {
            let s: Vec<Vector3<f64>> = (0..n)
                .map(|_| Vector3::new(33_000.0 + 3.0 * next(), -9.8 + 0.03 * next(), next()))
                .collect();
            let mean = s.iter().sum::<Vector3<f64>>() / n as f64;
            let scatter = s
                .iter()
                .map(|v| (v - mean) * (v - mean).transpose())
                .sum::<Matrix3<f64>>();
            let m = moments(&s);
            assert_eq!(m.count, n);
            assert!(m.in_range);
            assert!((m.mean - mean).abs().max() < 1e-11, "n {n}");
            assert!((m.scatter - scatter).abs().max() < 1e-10 * (1.0 + scatter.abs().max()));
        }
        let mut s = vec![Vector3::new(1.0, 2.0, 3.0); 9];
        for bad in [f64::NAN, f64::INFINITY, 2e9] {
            for at in [0, 4, 8] {
                let mut t = s.clone();
                t[at].y = bad;
                assert!(!moments(&t).in_range, "{bad} at {at}");
            }
        }
        s[3].z = crate::MAX_ABS_READING;
        assert!(moments(&s).in_range);
    }

    #[test]
    fn empty_pose_is_an_error() {
        let err = StaticPose::new("seg 4", vec![]).statistics().unwrap_err();
        assert_eq!(err.to_string(), "pose `seg 4` has no samples");
    }

    #[test]
    fn faces_are_table_two() {
        let expected = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(-1.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.0, -1.0, 0.0),
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(0.0, 0.0, -1.0),
        ];
        for (f, e) in SpsFace::ALL.iter().zip(expected) {
            assert_eq!(f.direction(), e);
        }
        // An edge (45 deg) matches nothing at 15 deg, the nearest face at 50.
        let edge = Vector3::new(1.0, 1.0, 0.0);
        assert_eq!(SpsFace::from_direction(&edge, 15.0), None);
        assert!(SpsFace::from_direction(&edge, 50.0).is_some());
        assert_eq!(SpsFace::from_direction(&Vector3::zeros(), 15.0), None);
    }
}
