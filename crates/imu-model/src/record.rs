//! The calibration file: a calibration with the sensor, model and units it belongs to, as JSON.

use std::collections::BTreeMap;

use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use nalgebra::Matrix3;

use crate::{
    Calibration, ErrorModel, G_SENSITIVITY_NAMES, ModelError, PARAMETER_NAMES, SensorKind, Units,
    g_sensitivity_from_named, g_sensitivity_values,
};

/// A calibration together with what it calibrates.
///
/// Serializes as `{"sensor", "model", "units", "parameters": {"bx": .., ...}}` with the
/// parameters in vector order, then a gyroscope's g-sensitivity `gxx .. gzz` when it has one. Reading ignores unknown fields, so a full calibration report
/// (which holds these four fields and more) reads back as the calibration it carries.
///
/// ```
/// use imu_model::{Calibration, ErrorModel, SensorCalibration, SensorKind, Units};
/// let cal = Calibration::from_params(ErrorModel::BiasOnly, &[1e-4, -2e-4, 5e-5]).unwrap();
/// let rec = SensorCalibration::new(SensorKind::Gyroscope, ErrorModel::BiasOnly, Units::RadiansPerSecond, cal).unwrap();
/// let json = serde_json::to_string(&rec).unwrap();
/// assert_eq!(json, r#"{"sensor":"gyro","model":"bias","units":"rad/s","parameters":{"bx":0.0001,"by":-0.0002,"bz":0.00005}}"#);
/// let back: SensorCalibration = serde_json::from_str(&json).unwrap();
/// assert_eq!(back, rec);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SensorCalibration {
    /// The sensor.
    pub sensor: SensorKind,
    /// The error model the parameters belong to.
    pub model: ErrorModel,
    /// Units of the bias (those of the observations).
    pub units: Units,
    /// The calibration.
    pub calibration: Calibration,
    /// A gyroscope's g-sensitivity `G` (units per m/s^2: `l = M w + G a + B`), when
    /// estimated ([`SensorCalibration::with_g_sensitivity`]).
    pub g_sensitivity: Option<Matrix3<f64>>,
}

impl SensorCalibration {
    /// Bundles a calibration; fails if the calibration does not fit the model.
    pub fn new(
        sensor: SensorKind,
        model: ErrorModel,
        units: Units,
        calibration: Calibration,
    ) -> Result<Self, ModelError> {
        calibration.params(model)?;
        Ok(Self {
            sensor,
            model,
            units,
            calibration,
            g_sensitivity: None,
        })
    }

    /// The same with a gyroscope's g-sensitivity `G` (units per m/s^2); refused for an
    /// accelerometer or with a non-finite entry.
    ///
    /// ```
    /// use imu_model::{Calibration, ErrorModel, SensorCalibration, SensorKind, Units};
    /// use nalgebra::Matrix3;
    /// let g = Matrix3::from_diagonal_element(1e-4);
    /// let gyro = SensorCalibration::new(SensorKind::Gyroscope, ErrorModel::BiasOnly,
    ///     Units::RadiansPerSecond, Calibration::identity()).unwrap().with_g_sensitivity(g).unwrap();
    /// assert_eq!(gyro.named_params().len(), 12);
    /// let back: SensorCalibration = serde_json::from_str(&serde_json::to_string(&gyro).unwrap()).unwrap();
    /// assert_eq!(back, gyro);
    /// ```
    pub fn with_g_sensitivity(mut self, g: Matrix3<f64>) -> Result<Self, ModelError> {
        if self.sensor != SensorKind::Gyroscope {
            return Err(ModelError::GSensitivityOfAccelerometer);
        }
        for (name, value) in G_SENSITIVITY_NAMES.iter().zip(g_sensitivity_values(&g)) {
            if !value.is_finite() {
                return Err(ModelError::NonFinite { name, value });
            }
        }
        self.g_sensitivity = Some(g);
        Ok(self)
    }

    /// Parameters as `(name, value)` pairs in vector order, then `G`'s when present.
    pub fn named_params(&self) -> Vec<(&'static str, f64)> {
        // `new` and deserialization check that the calibration fits the model.
        let values = self.calibration.params(self.model).unwrap_or_default();
        let mut named: Vec<(&'static str, f64)> = self
            .model
            .param_names()
            .iter()
            .copied()
            .zip(values)
            .collect();
        if let Some(g) = &self.g_sensitivity {
            named.extend(
                G_SENSITIVITY_NAMES
                    .iter()
                    .copied()
                    .zip(g_sensitivity_values(g)),
            );
        }
        named
    }
}

struct OrderedParams<'a>(&'a [(&'static str, f64)]);

impl Serialize for OrderedParams<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

impl Serialize for SensorCalibration {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let params = self.named_params();
        let mut map = s.serialize_map(Some(4))?;
        map.serialize_entry("sensor", &self.sensor)?;
        map.serialize_entry("model", &self.model)?;
        map.serialize_entry("units", &self.units)?;
        map.serialize_entry("parameters", &OrderedParams(&params))?;
        map.end()
    }
}

#[derive(Deserialize)]
struct Raw {
    sensor: SensorKind,
    model: ErrorModel,
    units: Units,
    parameters: BTreeMap<String, f64>,
}

/// Builds a calibration from named parameters, checking every name.
///
/// ```
/// use imu_model::{calibration_from_named, ErrorModel};
/// use std::collections::BTreeMap;
/// let p: BTreeMap<String, f64> = [("bx", 1.0), ("by", 2.0), ("bz", 3.0)]
///     .into_iter().map(|(k, v)| (k.to_string(), v)).collect();
/// let cal = calibration_from_named(ErrorModel::BiasOnly, &p).unwrap();
/// assert_eq!(cal.b.z, 3.0);
/// assert!(calibration_from_named(ErrorModel::NineParam, &p).is_err()); // sx missing
/// ```
pub fn calibration_from_named(
    model: ErrorModel,
    params: &BTreeMap<String, f64>,
) -> Result<Calibration, ModelError> {
    if let Some(unknown) = params
        .keys()
        .find(|k| !model.param_names().contains(&k.as_str()))
    {
        return Err(if PARAMETER_NAMES.contains(&unknown.as_str()) {
            let name = PARAMETER_NAMES
                .iter()
                .find(|n| **n == unknown.as_str())
                .copied()
                .unwrap_or("?");
            ModelError::NotInModel {
                name,
                value: params[unknown],
                model,
            }
        } else {
            ModelError::UnknownParameter(unknown.clone())
        });
    }
    let values = model
        .param_names()
        .iter()
        .map(|&name| {
            params
                .get(name)
                .copied()
                .ok_or(ModelError::MissingParameter { name, model })
        })
        .collect::<Result<Vec<f64>, _>>()?;
    Calibration::from_params(model, &values)
}

impl<'de> Deserialize<'de> for SensorCalibration {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut raw = Raw::deserialize(d)?;
        let g = g_sensitivity_from_named(&raw.parameters).map_err(serde::de::Error::custom)?;
        raw.parameters
            .retain(|k, _| !G_SENSITIVITY_NAMES.contains(&k.as_str()));
        let calibration =
            calibration_from_named(raw.model, &raw.parameters).map_err(serde::de::Error::custom)?;
        let c = Self::new(raw.sensor, raw.model, raw.units, calibration)
            .map_err(serde::de::Error::custom)?;
        match g {
            Some(g) => c.with_g_sensitivity(g).map_err(serde::de::Error::custom),
            None => Ok(c),
        }
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp, reason = "exact, representable closed-form values")]
mod tests {
    use super::*;

    #[test]
    fn report_with_extra_fields_reads_back() {
        let json = r#"{"sensor": "accel", "method": "mp", "input": "md", "model": "9", "units": "m/s^2",
            "parameters": {"bx": 0.07, "by": 0.03, "bz": 0.01, "sx": 0.98, "sy": 0.979, "sz": 0.99,
                           "myx": 0.0014, "mzx": 0.015, "mzy": -0.024},
            "std": {"bx": 0.001}, "warnings": []}"#;
        let rec: SensorCalibration = serde_json::from_str(json).unwrap();
        assert_eq!(rec.calibration.m[(2, 1)], -0.024);
        assert_eq!(rec.calibration.m[(0, 0)], 0.98);
        assert_eq!(rec.calibration.b.x, 0.07);
    }

    #[test]
    fn wrong_names_are_rejected_with_their_name() {
        let json = r#"{"sensor":"accel","model":"9","units":"m/s^2","parameters":{"bx":0,"by":0,"bz":0,"sx":1,"sy":1,"sz":1,"myx":0,"mzx":0,"mzz":0}}"#;
        let err = serde_json::from_str::<SensorCalibration>(json)
            .unwrap_err()
            .to_string();
        assert!(err.contains("`mzz`"), "{err}");
        let json = r#"{"sensor":"accel","model":"9","units":"m/s^2","parameters":{"bx":0,"by":0,"bz":0,"sx":1,"sy":1,"sz":1,"myx":0,"mzx":0,"mzy":0,"mxy":0.1}}"#;
        let err = serde_json::from_str::<SensorCalibration>(json)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("`mxy`") && err.contains("9-parameter"),
            "{err}"
        );
        let json = r#"{"sensor":"accel","model":"9","units":"m/s^2","parameters":{"bx":0}}"#;
        let err = serde_json::from_str::<SensorCalibration>(json)
            .unwrap_err()
            .to_string();
        assert!(err.contains("`by` is missing"), "{err}");
    }

    #[test]
    fn g_sensitivity_belongs_to_a_gyroscope_and_comes_whole() {
        let g = r#""gxx":1e-4,"gxy":0,"gxz":0,"gyx":0,"gyy":0,"gyz":0,"gzx":0,"gzy":0,"gzz":2e-4"#;
        let gyro = format!(
            r#"{{"sensor":"gyro","model":"bias","units":"rad/s","parameters":{{"bx":0,"by":0,"bz":0,{g}}}}}"#
        );
        let rec: SensorCalibration = serde_json::from_str(&gyro).unwrap();
        assert_eq!(rec.g_sensitivity.unwrap()[(2, 2)], 2e-4);
        let accel = gyro
            .replace(r#""gyro""#, r#""accel""#)
            .replace("rad/s", "m/s^2");
        let err = serde_json::from_str::<SensorCalibration>(&accel)
            .unwrap_err()
            .to_string();
        assert!(err.contains("only a gyroscope"), "{err}");
        let partial = gyro.replace(r#","gzz":2e-4"#, "");
        let err = serde_json::from_str::<SensorCalibration>(&partial)
            .unwrap_err()
            .to_string();
        assert!(err.contains("`gzz` is missing"), "{err}");
    }

    #[test]
    fn model_mismatch_is_rejected() {
        let mut cal = Calibration::identity();
        cal.m[(0, 1)] = 0.01;
        assert!(
            SensorCalibration::new(
                SensorKind::Accelerometer,
                ErrorModel::NineParam,
                Units::Counts,
                cal
            )
            .is_err()
        );
    }
}
