//! A gyroscope's sensitivity to specific force ("g-sensitivity"), the term every reference
//! tool models besides `M` and `B`: Kalibr's `A`, OpenVINS's `T_g`, imucal's `K_ga`.
//!
//! A still or moving MEMS gyroscope outputs `l = M w + G a + B` for the true rate `w` and the
//! specific force `a` (m/s^2) it feels at the same time; `G` is in the gyroscope's units per
//! m/s^2, row `i` the sensitivity of axis `i`, column `j` to force along `j`. Correcting a
//! reading therefore needs the accelerometer's reading too: `w = M^-1 (l - B - G a)`.

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

use crate::ModelError;

/// The names of `G`'s entries, row-major: `g{axis}{force axis}`.
pub const G_SENSITIVITY_NAMES: [&str; 9] = [
    "gxx", "gxy", "gxz", "gyx", "gyy", "gyz", "gzx", "gzy", "gzz",
];

/// What a gyroscope's still model estimates besides Earth rate.
///
/// ```
/// use imu_model::GyroModel;
/// assert_eq!("bias+g".parse::<GyroModel>().unwrap(), GyroModel::BiasG);
/// assert_eq!(GyroModel::BiasG.to_string(), "bias+g");
/// assert_eq!(GyroModel::BiasG.param_count(), 12);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[non_exhaustive]
pub enum GyroModel {
    /// `l = B + w`: three unknowns.
    #[default]
    #[serde(rename = "bias")]
    Bias,
    /// `l = B + G a + w`: the bias and the g-sensitivity, twelve unknowns.
    #[serde(rename = "bias+g")]
    BiasG,
}

impl GyroModel {
    /// Both, smallest first.
    pub const ALL: [GyroModel; 2] = [Self::Bias, Self::BiasG];

    /// The stable name (`bias`, `bias+g`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Bias => "bias",
            Self::BiasG => "bias+g",
        }
    }

    /// Number of unknowns.
    pub const fn param_count(self) -> usize {
        match self {
            Self::Bias => 3,
            Self::BiasG => 12,
        }
    }
}

impl fmt::Display for GyroModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for GyroModel {
    type Err = ModelError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "bias" => Ok(Self::Bias),
            "bias+g" | "bias-g" | "g" => Ok(Self::BiasG),
            _ => Err(ModelError::UnknownGyroModel(s.to_string())),
        }
    }
}

/// `G` from its nine named entries, or `None` when no entry is named; some but not all
/// named is an error, as is a non-finite entry.
///
/// ```
/// use imu_model::{g_sensitivity_from_named, G_SENSITIVITY_NAMES};
/// use std::collections::BTreeMap;
/// let mut p: BTreeMap<String, f64> = G_SENSITIVITY_NAMES.iter().map(|n| (n.to_string(), 0.0)).collect();
/// p.insert("gyx".into(), 2e-4);
/// assert_eq!(g_sensitivity_from_named(&p).unwrap().unwrap()[(1, 0)], 2e-4);
/// p.remove("gzz");
/// assert!(g_sensitivity_from_named(&p).is_err());
/// assert_eq!(g_sensitivity_from_named(&BTreeMap::new()).unwrap(), None);
/// ```
pub fn g_sensitivity_from_named(
    params: &BTreeMap<String, f64>,
) -> Result<Option<Matrix3<f64>>, ModelError> {
    let given = G_SENSITIVITY_NAMES
        .iter()
        .filter(|n| params.contains_key(**n))
        .count();
    if given == 0 {
        return Ok(None);
    }
    let mut g = Matrix3::zeros();
    for (k, &name) in G_SENSITIVITY_NAMES.iter().enumerate() {
        let value = *params
            .get(name)
            .ok_or(ModelError::MissingGSensitivity { name })?;
        if !value.is_finite() {
            return Err(ModelError::NonFinite { name, value });
        }
        g[(k / 3, k % 3)] = value;
    }
    Ok(Some(g))
}

/// `G`'s entries in [`G_SENSITIVITY_NAMES`] order.
pub fn g_sensitivity_values(g: &Matrix3<f64>) -> [f64; 9] {
    std::array::from_fn(|k| g[(k / 3, k % 3)])
}
