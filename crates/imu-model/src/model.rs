//! The error model `l = M a + B` (method.md eq. 2-4) and its parameter layouts.

use std::fmt;
use std::str::FromStr;

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::ModelError;

/// Every parameter name, in the order of the parameter vector of the largest model.
///
/// The first three are the bias, the next three the scale factors, then the lower-triangular
/// misalignments, then the upper-triangular ones. Each model's layout is a prefix of this list.
pub const PARAMETER_NAMES: [&str; 12] = [
    "bx", "by", "bz", "sx", "sy", "sz", "myx", "mzx", "mzy", "mxy", "mxz", "myz",
];

/// The `M` entry (row, column) that each parameter after the three biases occupies.
const M_POSITIONS: [(usize, usize); 9] = [
    (0, 0),
    (1, 1),
    (2, 2),
    (1, 0),
    (2, 0),
    (2, 1),
    (0, 1),
    (0, 2),
    (1, 2),
];

/// Which entries of `M` and `B` are estimated.
///
/// The parameter vector is always laid out as `bx by bz sx sy sz myx mzx mzy mxy mxz myz`,
/// cut to the model's length ([`ErrorModel::param_names`]).
///
/// ```
/// use imu_model::ErrorModel;
/// assert_eq!(ErrorModel::default(), ErrorModel::NineParam);
/// assert_eq!(ErrorModel::NineParam.param_names(), ["bx", "by", "bz", "sx", "sy", "sz", "myx", "mzx", "mzy"]);
/// assert_eq!(ErrorModel::TwelveParam.param_count(), 12);
/// assert_eq!("bias".parse::<ErrorModel>().unwrap(), ErrorModel::BiasOnly);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ErrorModel {
    /// Bias only: `M = I`, three unknowns.
    #[serde(rename = "bias")]
    BiasOnly,
    /// Bias, scale and lower-triangular misalignment (eq. 3): nine unknowns. The default,
    /// because a magnitude condition cannot observe a rotation of the whole triad.
    #[default]
    #[serde(rename = "9")]
    NineParam,
    /// Bias and a full `M`: twelve unknowns (eq. 2).
    #[serde(rename = "12")]
    TwelveParam,
}

impl ErrorModel {
    /// All models, smallest first.
    pub const ALL: [ErrorModel; 3] = [Self::BiasOnly, Self::NineParam, Self::TwelveParam];

    /// Number of unknowns.
    pub const fn param_count(self) -> usize {
        match self {
            Self::BiasOnly => 3,
            Self::NineParam => 9,
            Self::TwelveParam => 12,
        }
    }

    /// Stable parameter names in vector order.
    pub fn param_names(self) -> &'static [&'static str] {
        &PARAMETER_NAMES[..self.param_count()]
    }

    /// The short stable name (`bias`, `9`, `12`).
    pub const fn short_name(self) -> &'static str {
        match self {
            Self::BiasOnly => "bias",
            Self::NineParam => "9",
            Self::TwelveParam => "12",
        }
    }

    /// The `(row, column)` of `M` that parameter index `i` (>= 3) sets, `None` for a bias.
    ///
    /// ```
    /// use imu_model::ErrorModel;
    /// assert_eq!(ErrorModel::m_position(6), Some((1, 0))); // myx
    /// assert_eq!(ErrorModel::m_position(0), None);
    /// ```
    pub fn m_position(i: usize) -> Option<(usize, usize)> {
        i.checked_sub(3).and_then(|k| M_POSITIONS.get(k).copied())
    }
}

impl fmt::Display for ErrorModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BiasOnly => f.write_str("bias-only"),
            Self::NineParam => f.write_str("9-parameter"),
            Self::TwelveParam => f.write_str("12-parameter"),
        }
    }
}

impl FromStr for ErrorModel {
    type Err = ModelError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "bias" | "bias-only" | "3" => Ok(Self::BiasOnly),
            "9" | "nine" | "9-parameter" => Ok(Self::NineParam),
            "12" | "twelve" | "12-parameter" => Ok(Self::TwelveParam),
            _ => Err(ModelError::UnknownModel(s.to_string())),
        }
    }
}

/// The names a command line takes: `bias`, `9`, `12`.
#[cfg(feature = "clap")]
impl clap::ValueEnum for ErrorModel {
    fn value_variants<'a>() -> &'a [Self] {
        &[Self::BiasOnly, Self::NineParam, Self::TwelveParam]
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        use clap::builder::PossibleValue;
        Some(match self {
            Self::BiasOnly => PossibleValue::new("bias").help("Bias only"),
            Self::NineParam => {
                PossibleValue::new("9").help("Bias, scale and lower-triangular misalignment")
            }
            Self::TwelveParam => {
                PossibleValue::new("12").help("Bias and a full scale/misalignment matrix")
            }
        })
    }
}

/// A sensor calibration: observed `l = M a + B` for true `a` (method.md eq. 2).
///
/// `M` holds the scale factors on its diagonal and the misalignments off it; `B` is the bias,
/// in the units of the observations.
///
/// ```
/// use imu_model::{Calibration, ErrorModel};
/// use nalgebra::Vector3;
/// let params = [0.07, 0.03, 0.01, 0.99, 0.98, 0.993, 0.0115, 0.0315, -0.022];
/// let cal = Calibration::from_params(ErrorModel::NineParam, &params).unwrap();
/// let a = Vector3::new(0.0, 0.0, 9.81);
/// let l = cal.forward(&a);
/// let back = cal.correct(&l).unwrap();
/// assert!((back - a).norm() < 1e-12);
/// assert_eq!(cal.params(ErrorModel::NineParam).unwrap(), params.to_vec());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    /// Scale and misalignment matrix `M`.
    pub m: Matrix3<f64>,
    /// Bias `B`.
    pub b: Vector3<f64>,
}

impl Default for Calibration {
    fn default() -> Self {
        Self::identity()
    }
}

/// Reciprocal condition number below which `M` counts as singular.
const SINGULAR_RCOND: f64 = 1e-12;

impl Calibration {
    /// The calibration that changes nothing: `M = I`, `B = 0`.
    pub fn identity() -> Self {
        Self {
            m: Matrix3::identity(),
            b: Vector3::zeros(),
        }
    }

    /// Builds a calibration from a parameter vector in `model`'s layout; entries of `M` that
    /// the model does not hold are those of the identity.
    pub fn from_params(model: ErrorModel, params: &[f64]) -> Result<Self, ModelError> {
        let expected = model.param_count();
        if params.len() != expected {
            return Err(ModelError::ParameterCount {
                model,
                expected,
                got: params.len(),
            });
        }
        let mut cal = Self::identity();
        for (i, &value) in params.iter().enumerate() {
            if !value.is_finite() {
                return Err(ModelError::NonFinite {
                    name: PARAMETER_NAMES[i],
                    value,
                });
            }
            match ErrorModel::m_position(i) {
                None => cal.b[i] = value,
                Some((r, c)) => cal.m[(r, c)] = value,
            }
        }
        Ok(cal)
    }

    /// The parameter vector in `model`'s layout. Fails when `M` has an entry the model cannot
    /// hold (a non-zero upper misalignment for the nine-parameter model, anything but the
    /// identity for bias only).
    pub fn params(&self, model: ErrorModel) -> Result<Vec<f64>, ModelError> {
        let n = model.param_count();
        for (k, &(r, c)) in M_POSITIONS.iter().enumerate() {
            let i = k + 3;
            if i >= n {
                let identity = if r == c { 1.0 } else { 0.0 };
                let value = self.m[(r, c)];
                if value - identity != 0.0 {
                    return Err(ModelError::NotInModel {
                        name: PARAMETER_NAMES[i],
                        value,
                        model,
                    });
                }
            }
        }
        Ok((0..n)
            .map(|i| match ErrorModel::m_position(i) {
                None => self.b[i],
                Some((r, c)) => self.m[(r, c)],
            })
            .collect())
    }

    /// The smallest model that holds this calibration exactly.
    ///
    /// ```
    /// use imu_model::{Calibration, ErrorModel};
    /// assert_eq!(Calibration::identity().smallest_model(), ErrorModel::BiasOnly);
    /// ```
    pub fn smallest_model(&self) -> ErrorModel {
        ErrorModel::ALL
            .into_iter()
            .find(|&m| self.params(m).is_ok())
            .unwrap_or(ErrorModel::TwelveParam)
    }

    /// The forward model: what the sensor outputs for a true value, `l = M a + B`.
    pub fn forward(&self, a: &Vector3<f64>) -> Vector3<f64> {
        self.m * a + self.b
    }

    /// The inverse of `M` and the bias, ready to correct many samples.
    /// Fails when `M` is singular or nearly so, or holds a non-finite entry.
    pub fn corrector(&self) -> Result<Corrector, ModelError> {
        let inv = invert_checked(&self.m)?;
        Ok(Corrector {
            m_inv: inv,
            b: self.b,
        })
    }

    /// Corrects one observation: `a = M^-1 (l - B)` (eq. 4).
    pub fn correct(&self, l: &Vector3<f64>) -> Result<Vector3<f64>, ModelError> {
        Ok(self.corrector()?.correct(l))
    }

    /// Corrects a slice of observations.
    pub fn correct_all(&self, l: &[Vector3<f64>]) -> Result<Vec<Vector3<f64>>, ModelError> {
        let c = self.corrector()?;
        Ok(l.iter().map(|x| c.correct(x)).collect())
    }
}

fn invert_checked(m: &Matrix3<f64>) -> Result<Matrix3<f64>, ModelError> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(ModelError::SingularMatrix { rcond: 0.0 });
    }
    let norm1 = |a: &Matrix3<f64>| {
        (0..3)
            .map(|c| a.column(c).abs().sum())
            .fold(0.0_f64, f64::max)
    };
    let inv = m
        .try_inverse()
        .ok_or(ModelError::SingularMatrix { rcond: 0.0 })?;
    let rcond = 1.0 / (norm1(m) * norm1(&inv));
    if rcond.is_nan() || rcond <= SINGULAR_RCOND || inv.iter().any(|v| !v.is_finite()) {
        return Err(ModelError::SingularMatrix {
            rcond: if rcond.is_finite() { rcond } else { 0.0 },
        });
    }
    Ok(inv)
}

/// A calibration prepared for correcting samples: `a = M^-1 (l - B)`.
///
/// ```
/// use imu_model::Calibration;
/// use nalgebra::{Matrix3, Vector3};
/// let cal = Calibration { m: Matrix3::from_diagonal_element(2.0), b: Vector3::new(1.0, 1.0, 1.0) };
/// let c = cal.corrector().unwrap();
/// assert_eq!(c.correct(&Vector3::new(3.0, 5.0, 1.0)), Vector3::new(1.0, 2.0, 0.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corrector {
    m_inv: Matrix3<f64>,
    b: Vector3<f64>,
}

impl Corrector {
    /// `M^-1`.
    pub fn m_inverse(&self) -> &Matrix3<f64> {
        &self.m_inv
    }

    /// The bias `B` subtracted before `M^-1` is applied.
    pub fn bias(&self) -> &Vector3<f64> {
        &self.b
    }

    /// Corrects one observation.
    #[inline]
    pub fn correct(&self, l: &Vector3<f64>) -> Vector3<f64> {
        self.m_inv * (l - self.b)
    }

    /// Corrects observations in place.
    pub fn correct_in_place(&self, samples: &mut [Vector3<f64>]) {
        for s in samples {
            *s = self.correct(s);
        }
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp, reason = "exact, representable closed-form values")]
mod tests {
    use super::*;

    #[test]
    fn singular_m_is_an_error() {
        let cal = Calibration {
            m: Matrix3::zeros(),
            b: Vector3::zeros(),
        };
        assert!(matches!(
            cal.corrector(),
            Err(ModelError::SingularMatrix { .. })
        ));
        let mut m = Matrix3::identity();
        m[(2, 2)] = 1e-15;
        let cal = Calibration {
            m,
            b: Vector3::zeros(),
        };
        assert!(matches!(
            cal.correct(&Vector3::zeros()),
            Err(ModelError::SingularMatrix { .. })
        ));
        let mut m = Matrix3::identity();
        m[(0, 1)] = f64::NAN;
        assert!(
            Calibration {
                m,
                b: Vector3::zeros()
            }
            .corrector()
            .is_err()
        );
    }

    #[test]
    fn nine_param_rejects_upper_entries() {
        let mut cal = Calibration::identity();
        cal.m[(0, 2)] = 0.01;
        let err = cal.params(ErrorModel::NineParam).unwrap_err();
        assert!(
            matches!(err, ModelError::NotInModel { name: "mxz", .. }),
            "{err}"
        );
        assert_eq!(cal.params(ErrorModel::TwelveParam).unwrap()[10], 0.01);
        assert_eq!(cal.smallest_model(), ErrorModel::TwelveParam);
        let mut cal = Calibration::identity();
        cal.m[(1, 1)] = 0.99;
        assert!(cal.params(ErrorModel::BiasOnly).is_err());
        assert_eq!(cal.smallest_model(), ErrorModel::NineParam);
    }

    #[test]
    fn layout_matches_names() {
        let p: Vec<f64> = (0..12).map(|i| 10.0 + i as f64).collect();
        let cal = Calibration::from_params(ErrorModel::TwelveParam, &p).unwrap();
        assert_eq!(cal.b, Vector3::new(10.0, 11.0, 12.0));
        assert_eq!(
            cal.m,
            Matrix3::new(13.0, 19.0, 20.0, 16.0, 14.0, 21.0, 17.0, 18.0, 15.0)
        );
    }

    #[test]
    fn non_finite_parameter_is_an_error() {
        let err =
            Calibration::from_params(ErrorModel::BiasOnly, &[0.0, f64::NAN, 0.0]).unwrap_err();
        assert!(
            matches!(err, ModelError::NonFinite { name: "by", .. }),
            "{err}"
        );
    }
}
