//! The small records a report is made of: named values and matrices, the tool, the tests'
//! figures, faces and per-pose reliability.

use std::collections::BTreeMap;

use serde::de::{MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The program that wrote a file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct Tool {
    /// `imu-calib`.
    pub name: String,
    /// The version of the `imu-calibrate` crate.
    pub version: String,
}

impl Tool {
    /// This build.
    pub fn this() -> Self {
        Self {
            name: "imu-calib".into(),
            version: env!("CARGO_PKG_VERSION").into(),
        }
    }
}

/// Values by parameter name, in the model's order (`bx by bz sx sy sz myx ...`); a JSON
/// object.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NamedValues(pub Vec<(String, f64)>);

impl NamedValues {
    /// The value of a name.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }

    /// The values in order.
    pub fn values(&self) -> Vec<f64> {
        self.0.iter().map(|(_, v)| *v).collect()
    }

    /// The names and values as a map.
    pub fn to_map(&self) -> BTreeMap<String, f64> {
        self.0.iter().cloned().collect()
    }

    pub(crate) fn new(names: &[&str], values: &[f64]) -> Self {
        Self(
            names
                .iter()
                .zip(values)
                .map(|(n, v)| (n.to_string(), *v))
                .collect(),
        )
    }
}

impl Serialize for NamedValues {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for NamedValues {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = NamedValues;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("an object of parameter names and numbers")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<NamedValues, A::Error> {
                let mut out = Vec::new();
                while let Some((k, v)) = map.next_entry::<String, f64>()? {
                    out.push((k, v));
                }
                Ok(NamedValues(out))
            }
        }
        d.deserialize_map(V)
    }
}

/// A square matrix over the parameters, row-major, with their names.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct NamedMatrix {
    /// The parameters, in the rows' (and columns') order.
    pub names: Vec<String>,
    /// Rows.
    pub matrix: Vec<Vec<f64>>,
}

impl NamedMatrix {
    pub(crate) fn new(names: &[&str], m: &imu_model::nalgebra::DMatrix<f64>) -> Self {
        let n = names.len().min(m.nrows()).min(m.ncols());
        Self {
            names: names.iter().map(|s| s.to_string()).collect(),
            matrix: (0..n)
                .map(|i| (0..n).map(|j| m[(i, j)]).collect())
                .collect(),
        }
    }
}

/// The chi-square test of `sigma0 = 1` where the weights are absolute.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct VarianceTestRecord {
    /// `r sigma0^2`.
    pub statistic: f64,
    /// Degrees of freedom.
    pub dof: usize,
    /// Upper tail: small when the residuals are too large.
    pub p_value: f64,
    /// Lower tail: small when they are too small for the weights.
    pub p_value_lower: f64,
}

/// The F-test of a gyroscope's g-sensitivity on pose means ([`imu_lsq::GSensitivityTest`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct GSensitivityTestRecord {
    /// The statistic `F`.
    pub f: f64,
    /// Its degrees of freedom: 9 and the redundancy with `G`.
    pub dof: [usize; 2],
    /// `P(F >= f)`.
    pub p_value: f64,
    /// Whether `G` is significant ([`imu_lsq::G_TEST_ALPHA`]).
    pub significant: bool,
    /// sigma0 without `G`.
    pub sigma0_bias: f64,
    /// sigma0 with `G`.
    pub sigma0_bias_g: f64,
    /// The largest `|G_ij|` over its heading-free std (beyond 3 to count).
    pub heading_free_z: f64,
}

/// A pose SPS or RLS matched to a table-2 face.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct FaceRecord {
    /// The face (`x_p`, `z_a`, ...).
    pub face: String,
    /// The pose's label.
    pub pose: String,
}

/// Baarda's figures of one pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct PoseReliabilityRecord {
    /// The pose's label.
    pub pose: String,
    /// Redundancy number.
    pub redundancy: f64,
    /// w-test statistic.
    pub w: f64,
    /// Minimal detectable bias of the pose's magnitude (`None` without redundancy).
    pub mdb: Option<f64>,
}

/// A number that a report writes as `null` when it is not finite (sigma0 without redundancy)
/// reads back as NaN.
pub(crate) fn f64_or_nan<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}
