//! Local gravity from the log's location fixes.

use imu_model::{ModelError, ReferenceSource, normal_gravity_mps2};
use serde::Serialize;

use crate::log::LocationFix;

/// Gravity at the recording site.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LocalGravity {
    /// WGS84 normal gravity, m/s^2.
    pub value_mps2: f64,
    /// Where it came from.
    pub source: ReferenceSource,
    /// Spread of the fixes: median absolute deviation of latitude, m.
    pub horizontal_spread_m: f64,
    /// Median absolute deviation of height, m (NaN without heights).
    pub height_spread_m: f64,
    /// Fixes that had a height.
    pub fixes_with_height: usize,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// WGS84 normal gravity at the median latitude and median ellipsoidal height of the fixes
/// (medians resist the outliers of a phone's first fixes). `None` without fixes; heights
/// missing on every fix count as 0 m (reported through `fixes_with_height = 0`).
///
/// ```
/// use imu_io_oars::{local_gravity, LocationFix};
/// let fixes: Vec<LocationFix> = (0..10).map(|i| LocationFix { timestamp_ns: i, latitude_deg: 35.7,
///     longitude_deg: 51.4, altitude_m: Some(1190.0), horizontal_accuracy_m: None }).collect();
/// let g = local_gravity(&fixes).unwrap().unwrap();
/// assert!((g.value_mps2 - 9.7943).abs() < 1e-4);
/// ```
pub fn local_gravity(fixes: &[LocationFix]) -> Result<Option<LocalGravity>, ModelError> {
    let good: Vec<&LocationFix> = fixes
        .iter()
        .filter(|f| f.latitude_deg.is_finite() && f.latitude_deg.abs() <= 90.0)
        .collect();
    if good.is_empty() {
        return Ok(None);
    }
    let mut lat: Vec<f64> = good.iter().map(|f| f.latitude_deg).collect();
    let mut h: Vec<f64> = good
        .iter()
        .filter_map(|f| f.altitude_m)
        .filter(|h| h.is_finite())
        .collect();
    let lat_c = median(&mut lat);
    let with_h = h.len();
    let h_c = if h.is_empty() { 0.0 } else { median(&mut h) };
    let mut dl: Vec<f64> = lat.iter().map(|l| (l - lat_c).abs() * 111_320.0).collect();
    let mut dh: Vec<f64> = h.iter().map(|x| (x - h_c).abs()).collect();
    let value = normal_gravity_mps2(lat_c, h_c)?;
    Ok(Some(LocalGravity {
        value_mps2: value,
        source: ReferenceSource::Location {
            fixes: good.len(),
            latitude_deg: lat_c,
            height_m: h_c,
        },
        horizontal_spread_m: median(&mut dl),
        height_spread_m: median(&mut dh),
        fixes_with_height: with_h,
    }))
}
