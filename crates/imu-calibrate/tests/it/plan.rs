//! The planner is the same in every unit: a recording in raw counts (k counts per m/s^2 and
//! an offset) is planned as its SI twin, every std k times the SI one, the same poses next;
//! before the fit there is one, its nominal sensor is the sphere its means lie on.

use imu_calibrate::plan::{PlanRequest, plan_after};
use imu_calibrate::units::DeclaredUnits;
use imu_calibrate::{ErrorModel, InputUnit, Recording, SensorKind};

/// The doc-support attitudes (14 poses in m/s^2), and the same readings in counts:
/// `k a + offset`.
fn twins(k: f64, offset: [f64; 3], poses: usize) -> (Recording, Recording) {
    let (t, a) = imu_calibrate::doc_support::attitudes();
    // Each pose is 5 s then a 2 s turn at 100 Hz: keep the first `poses` of them.
    let n = (poses * 700).min(t.len());
    let (t, a) = (&t[..n], &a[..n]);
    let counts: Vec<[f64; 3]> = a
        .iter()
        .map(|v| std::array::from_fn(|i| k * v[i] + offset[i]))
        .collect();
    let si =
        Recording::from_samples(SensorKind::Accelerometer, t, a, DeclaredUnits::default()).unwrap();
    let units = DeclaredUnits::default().with(SensorKind::Accelerometer, InputUnit::Counts);
    let c = Recording::from_samples(SensorKind::Accelerometer, t, &counts, units).unwrap();
    (si, c)
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

#[test]
fn counts_are_planned_as_their_si_twin() {
    let k = 1670.0;
    for poses in [14, 6] {
        let (si, counts) = twins(k, [120.0, -80.0, 45.0], poses);
        assert_eq!(
            si.segments(SensorKind::Accelerometer).len(),
            counts.segments(SensorKind::Accelerometer).len()
        );
        let req = PlanRequest::new(ErrorModel::NineParam);
        let a = plan_after(Some(&si), None, &req).unwrap().plan;
        let b = plan_after(Some(&counts), None, &req).unwrap().plan;
        // With 14 poses the fit's scale, with 6 (fewer than the 9 unknowns) the sphere's:
        // both the same in counts as in m/s^2 to the iterations' convergence.
        let rel = 1e-7;
        // Six faces already determine the biases.
        for (name, y) in b.names.iter().zip(&b.std_now) {
            assert!(
                !name.starts_with('b') || b.is_determined(*y),
                "{poses}: {name} {y}"
            );
        }
        for (x, y) in a.std_now.iter().zip(&b.std_now) {
            assert!(close(k * x, *y, rel), "{poses}: std now {} vs {y}", k * x);
            assert_eq!(
                a.is_determined(*x),
                b.is_determined(*y),
                "{poses}: {x} vs {y}"
            );
        }
        for (p, q) in a.next.iter().zip(&b.next) {
            assert_eq!(p.attitude.words, q.attitude.words, "{poses}");
            for (x, y) in p.std.iter().zip(&q.std) {
                assert!(close(k * x, *y, rel), "{poses}: next {} vs {y}", k * x);
            }
        }
        assert!(
            close(b.readings_per_si, k * a.readings_per_si, rel),
            "{poses}: {} vs {}",
            b.readings_per_si,
            k * a.readings_per_si
        );
    }
}

/// A pose whose readings are all the same (a stuck sensor) is left out of the plan and
/// named; the plan goes on with the others (it failed with "the covariance of a planned
/// pose's mean must be positive definite").
#[test]
fn a_stuck_pose_is_left_out_of_the_plan_and_named() {
    let (t, mut a) = imu_calibrate::doc_support::attitudes();
    // The third pose (5 s from 14 s) stuck at its first reading.
    let stuck = a[1450];
    for v in &mut a[1420..1880] {
        *v = stuck;
    }
    let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &a, DeclaredUnits::default())
        .unwrap();
    let detected = rec.segments(SensorKind::Accelerometer).len();
    let after = plan_after(Some(&rec), None, &PlanRequest::new(ErrorModel::NineParam)).unwrap();
    assert_eq!(after.recorded, detected - 1);
    let said: Vec<&str> = after
        .warnings
        .iter()
        .filter(|w| w.code == imu_calibrate::WarningCode::PoseLeftOut)
        .map(|w| w.message.as_str())
        .collect();
    assert_eq!(said.len(), 1, "{said:?}");
    assert!(said[0].contains("do not scatter"), "{}", said[0]);
}
