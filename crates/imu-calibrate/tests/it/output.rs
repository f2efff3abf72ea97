//! A command's outputs (`imu_calibrate::output`): never an input, an input's SQLite side
//! file or a special file; all together or none; staging removed on a signal; and never a
//! corrected value no sensor gives.

use std::path::Path;
use std::sync::Mutex;

use imu_calibrate::output::{OutputError, OutputSet, remove_staged};

/// The staging registry is one per process: these tests take turns.
static TURN: Mutex<()> = Mutex::new(());

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn an_input_is_refused_as_output_even_through_a_link_or_as_its_side_file() {
    let _t = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let d = tempfile::tempdir().unwrap();
    let log = d.path().join("log.sqlite");
    std::fs::write(&log, b"data").unwrap();
    let link = d.path().join("link.sqlite");
    std::os::unix::fs::symlink(&log, &link).unwrap();
    let mut g = OutputSet::new(true);
    g.input(&log);
    assert!(matches!(g.check(&link), Err(OutputError::IsInput { .. })));
    // The side files SQLite would take for the log's own: existing or not, named through
    // the log or through a link to it, even with replacing allowed.
    std::fs::write(d.path().join("log.sqlite-wal"), b"wal").unwrap();
    for side in [
        "log.sqlite-wal",
        "log.sqlite-journal",
        "log.sqlite-shm",
        "link.sqlite-journal",
    ] {
        let mut g = OutputSet::new(true);
        g.input(&log);
        g.input(&link);
        let e = g.check(&d.path().join(side)).unwrap_err();
        assert!(
            matches!(
                e,
                OutputError::IsInput { .. } | OutputError::SideFileOfInput { .. }
            ),
            "{side}: {e}"
        );
    }
    std::fs::create_dir(d.path().join("sub")).unwrap();
    let mut g = OutputSet::new(true);
    g.input(&log);
    let e = g
        .check(&d.path().join("sub/../log.sqlite-journal"))
        .unwrap_err();
    assert!(e.to_string().contains("SQLite journal file"), "{e}");
    assert!(g.check(&d.path().join("log.sqlite-journal.json")).is_ok());
    assert_eq!(std::fs::read(&log).unwrap(), b"data");
}

#[test]
fn a_special_file_is_never_replaced() {
    let _t = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let d = tempfile::tempdir().unwrap();
    let fifo = d.path().join("fifo");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let null = d.path().join("null");
    std::os::unix::fs::symlink("/dev/null", &null).unwrap();
    for (p, kind) in [(&fifo, "FIFO"), (&null, "character device")] {
        let mut g = OutputSet::new(true);
        match g.check(p) {
            Err(OutputError::NotRegular { kind: k, .. }) => assert_eq!(k, kind),
            other => panic!("{}: {other:?}", p.display()),
        }
    }
    let mut g = OutputSet::new(true);
    assert!(matches!(
        g.check(Path::new("/dev/null")),
        Err(OutputError::NotRegular { .. })
    ));
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    assert!(
        std::fs::symlink_metadata(&null)
            .unwrap()
            .file_type()
            .is_symlink()
    );
}

#[test]
fn outputs_appear_all_together_or_not_at_all() {
    let _t = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let d = tempfile::tempdir().unwrap();
    let names = ["a.json", "b.svg", "c.yaml"];
    // A command that fails after staging two of three: nothing appears, nothing is left.
    let mut g = OutputSet::new(false);
    for n in &names[..2] {
        std::fs::write(g.stage(&d.path().join(n)).unwrap(), n).unwrap();
    }
    drop(g);
    assert!(entries(d.path()).is_empty(), "{:?}", entries(d.path()));
    // Outputs in a folder that does not exist yet: the folder too appears at the commit.
    let figs = d.path().join("figs");
    let mut g = OutputSet::new(false);
    g.check_folder(&figs).unwrap();
    std::fs::write(g.stage(&figs.join("r.svg")).unwrap(), "svg").unwrap();
    assert!(!figs.exists());
    drop(g);
    assert!(entries(d.path()).is_empty(), "{:?}", entries(d.path()));
    // One that succeeds: all three.
    let mut g = OutputSet::new(false);
    for n in names {
        std::fs::write(g.stage(&d.path().join(n)).unwrap(), n).unwrap();
    }
    assert!(
        entries(d.path())
            .iter()
            .all(|e| e.starts_with(".imu-calib-"))
    );
    g.commit(|_| Ok(())).unwrap();
    assert_eq!(entries(d.path()), names);
    let mut g = OutputSet::new(false);
    g.check_folder(&figs).unwrap();
    std::fs::write(g.stage(&figs.join("r.svg")).unwrap(), "svg").unwrap();
    g.commit(|_| Ok(())).unwrap();
    assert_eq!(entries(&figs), ["r.svg"]);
    std::fs::remove_dir_all(&figs).unwrap();
    // Existing outputs are kept without replacing; with it, replaced.
    let mut g = OutputSet::new(false);
    assert!(matches!(
        g.check(&d.path().join("a.json")),
        Err(OutputError::Exists(_))
    ));
    let mut g = OutputSet::new(true);
    std::fs::write(g.stage(&d.path().join("a.json")).unwrap(), "two").unwrap();
    g.commit(|_| Ok(())).unwrap();
    assert_eq!(
        std::fs::read_to_string(d.path().join("a.json")).unwrap(),
        "two"
    );
    // A file made meanwhile stops the commit before any output is moved.
    let mut g = OutputSet::new(false);
    std::fs::write(g.stage(&d.path().join("d.json")).unwrap(), "d").unwrap();
    std::fs::write(g.stage(&d.path().join("e.json")).unwrap(), "e").unwrap();
    std::fs::write(d.path().join("e.json"), "someone else's").unwrap();
    assert!(matches!(
        g.commit(|_| Ok(())),
        Err(OutputError::Appeared(_))
    ));
    assert!(!d.path().join("d.json").exists());
    assert_eq!(
        std::fs::read_to_string(d.path().join("e.json")).unwrap(),
        "someone else's"
    );
    assert_eq!(entries(d.path()), ["a.json", "b.svg", "c.yaml", "e.json"]);
}

#[test]
fn a_signal_handler_removes_every_staged_output_standard_output_too() {
    let _t = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let d = tempfile::tempdir().unwrap();
    let mut g = OutputSet::new(false);
    let file = g.stage(&d.path().join("out.csv")).unwrap();
    let piped = g.stage(Path::new("-")).unwrap();
    std::fs::write(&file, "x").unwrap();
    std::fs::write(&piped, "y").unwrap();
    assert!(remove_staged());
    assert!(!file.parent().unwrap().exists());
    assert!(!piped.parent().unwrap().exists(), "{}", piped.display());
    assert!(entries(d.path()).is_empty());
    drop(g);
    // What is committed stays: standard output's contents go to the writer given.
    let mut g = OutputSet::new(false);
    std::fs::write(g.stage(Path::new("-")).unwrap(), "table").unwrap();
    let mut printed = Vec::new();
    g.commit(|b| {
        printed.extend_from_slice(b);
        Ok(())
    })
    .unwrap();
    assert_eq!(printed, b"table");
    assert!(!remove_staged());
}

/// A corrected value no sensor gives (non-finite, or beyond 1e4 m/s^2) is refused, never
/// returned.
#[test]
fn implausible_corrected_readings_are_refused() {
    use imu_calibrate::{InputUnit, Recording, SensorKind, Settings, calibrate};
    let (t, v) = imu_calibrate::doc_support::attitudes();
    let rec =
        Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default()).unwrap();
    let file = imu_calibrate::device::DeviceCalibration::from_report(
        &calibrate(&rec, &Settings::new(SensorKind::Accelerometer)).unwrap(),
    )
    .unwrap();
    let c = file
        .corrector(
            SensorKind::Accelerometer,
            Some(InputUnit::MetersPerSecondSquared),
        )
        .unwrap();
    assert!(c.correct_rows(&[[0.0, 0.0, 9.8]]).is_ok());
    for bad in [
        [0.0, 0.0, 2e4],
        [f64::NAN, 0.0, 9.8],
        [f64::INFINITY, 0.0, 0.0],
    ] {
        let e = c.correct_rows(&[[0.0, 0.0, 9.8], bad]).unwrap_err();
        assert!(e.to_string().contains("reading 1"), "{e}");
    }
}

/// A move that fails at commit (here: a folder put where the second output goes, after
/// the checks, so that even root's rename fails) undoes the moves before it: the first
/// output, which replaced a file, holds that file's contents again, and a new output made
/// before the failure is gone.
#[test]
fn a_commit_that_fails_midway_leaves_every_output_as_it_was() {
    let _t = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let d = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        d.path().join("a.json"),
        d.path().join("b.json"),
        d.path().join("c.json"),
    );
    std::fs::write(&a, "old a").unwrap();
    let mut g = OutputSet::new(true);
    std::fs::write(g.stage(&a).unwrap(), "new a").unwrap();
    std::fs::write(g.stage(&b).unwrap(), "new b").unwrap();
    std::fs::write(g.stage(&c).unwrap(), "new c").unwrap();
    std::fs::create_dir(&c).unwrap();
    std::fs::write(c.join("keep"), "x").unwrap();
    assert!(g.commit(|_| Ok(())).is_err());
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
    assert!(!b.exists());
    assert_eq!(std::fs::read_to_string(c.join("keep")).unwrap(), "x");
    assert_eq!(entries(d.path()), ["a.json", "c.json"]);
}
