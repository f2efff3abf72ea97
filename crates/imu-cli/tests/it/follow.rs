//! `plan --follow`: a guided recording, end to end. A simulated user holds a simulated
//! phone in each attitude the command asks for and writes the samples only after reading
//! the command's answer to the pose before, through standard input or into an SQLite log
//! growing on disk. No sleeps: every wait is for a line of the command's output (bounded by
//! a timeout that only a hung command reaches).

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::Duration;

use imu_calibrate::nalgebra::{Matrix3, Vector3};

const RATE_HZ: f64 = 100.0;
const G: f64 = 9.80665;
/// Longest wait for one line: a hung command fails the test instead of hanging it.
const LINE_TIMEOUT: Duration = Duration::from_secs(120);

/// The simulated phone: `l = M (g u) + B + noise`.
struct Phone {
    m: Matrix3<f64>,
    b: Vector3<f64>,
    noise: f64,
    rng: u64,
    t: i64,
    up: Vector3<f64>,
}

impl Phone {
    fn new() -> Self {
        #[rustfmt::skip]
        let m = Matrix3::new(
            0.985, 0.0, 0.0,
            0.012, 0.979, 0.0,
            -0.015, 0.021, 0.992,
        );
        Self {
            m,
            b: Vector3::new(0.07, -0.035, 0.012),
            noise: 0.01,
            rng: 0x9e3779b97f4a7c15,
            t: 0,
            up: Vector3::z(),
        }
    }

    fn gauss(&mut self) -> f64 {
        // Box-Muller on a 64-bit LCG: reproducible.
        let mut u = || {
            self.rng = self
                .rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.rng >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }

    fn sample(&mut self, up: Vector3<f64>, extra: Vector3<f64>) -> (i64, [f64; 3]) {
        let l = self.m * (up * G) + self.b + extra;
        let n = Vector3::new(self.gauss(), self.gauss(), self.gauss()) * self.noise;
        let t = self.t;
        self.t += (1e9 / RATE_HZ) as i64;
        let r = l + n;
        (t, [r.x, r.y, r.z])
    }

    /// Turns to `up` (2 s), holds still `secs`, then lifts the phone away (3.5 s of a
    /// hand's motion), with a knock after `tap_at` seconds of the hold when given.
    fn pose(&mut self, up: Vector3<f64>, secs: f64, tap_at: Option<f64>) -> Vec<(i64, [f64; 3])> {
        let mut out = Vec::new();
        let from = self.up;
        // Through a midway axis (perpendicular when turning the phone over).
        let mid = (from + up).try_normalize(0.1).unwrap_or_else(|| {
            from.cross(&Vector3::x())
                .try_normalize(0.1)
                .unwrap_or(Vector3::y())
        });
        let n = RATE_HZ as usize;
        for (a, b) in [(from, mid), (mid, up)] {
            for i in 0..n {
                let f = (i as f64 + 1.0) / n as f64;
                let u = (a * (1.0 - f) + b * f).normalize();
                out.push(self.sample(u, Vector3::zeros()));
            }
        }
        let n = (secs * RATE_HZ) as usize;
        let tap = tap_at.map(|s| (s * RATE_HZ) as usize);
        for i in 0..n {
            let knock = match tap {
                Some(k) if (k..k + 10).contains(&i) => {
                    Vector3::new(3.0, -3.0, 2.0) * ((i - k) as f64 * 0.6).sin()
                }
                _ => Vector3::zeros(),
            };
            out.push(self.sample(up, knock));
        }
        let n = (3.5 * RATE_HZ) as usize;
        for i in 0..n {
            let s = i as f64 / RATE_HZ;
            let wobble =
                Vector3::new((7.0 * s).sin(), (5.0 * s).cos() - 1.0, (3.0 * s).sin()) * 1.5;
            out.push(self.sample(up, wobble));
        }
        self.up = up;
        out
    }
}

/// The command's standard output, line by line, on a channel.
fn lines_of(child: &mut Child) -> Receiver<String> {
    let out = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

fn next_line(rx: &Receiver<String>, seen: &mut Vec<String>) -> Option<String> {
    match rx.recv_timeout(LINE_TIMEOUT) {
        Ok(l) => {
            seen.push(l.clone());
            Some(l)
        }
        Err(RecvTimeoutError::Disconnected) => None,
        Err(RecvTimeoutError::Timeout) => {
            panic!("no line for {LINE_TIMEOUT:?}; so far:\n{}", seen.join("\n"))
        }
    }
}

/// `(up axis, pose number)` of a `next: pose k: ... (up x y z; ...)` line.
fn asked(line: &str) -> Option<(usize, Vector3<f64>)> {
    let rest = line.strip_prefix("next: pose ")?;
    let (k, rest) = rest.split_once(':')?;
    let up = rest.split("(up ").nth(1)?.split(';').next()?;
    let v: Vec<f64> = up.split_whitespace().map(|x| x.parse().unwrap()).collect();
    // Printed to three decimals: a unit vector again (0.577 * sqrt(3) is 6e-4 short).
    Some((k.parse().ok()?, Vector3::new(v[0], v[1], v[2]).normalize()))
}

fn write_text(stdin: &mut ChildStdin, samples: &[(i64, [f64; 3])]) {
    let mut s = String::new();
    for (t, v) in samples {
        s.push_str(&format!(
            "{:.6},{:.6},{:.6},{:.6}\n",
            *t as f64 * 1e-9,
            v[0],
            v[1],
            v[2]
        ));
    }
    stdin.write_all(s.as_bytes()).unwrap();
    stdin.flush().unwrap();
}

/// A parameter and its std from the calibration table (`bx (m/s^2)  0.069 ± 0.0002`).
fn table_value(lines: &[String], name: &str) -> (f64, f64) {
    let l = lines
        .iter()
        .find(|l| l.split_whitespace().next() == Some(name))
        .unwrap_or_else(|| panic!("no {name} in:\n{}", lines.join("\n")));
    let w: Vec<&str> = l.split_whitespace().collect();
    (w[2].parse().unwrap(), w[4].parse().unwrap())
}

/// Starts `imu-calib` with `args`, its standard error into `err_path`.
fn start(
    args: &[&std::ffi::OsStr],
    stdin: Stdio,
    err_path: &std::path::Path,
) -> (Child, Receiver<String>) {
    let mut child = Command::new(assert_cmd::cargo::cargo_bin("imu-calib"))
        .args(args)
        .stdin(stdin)
        .stdout(Stdio::piped())
        .stderr(Stdio::from(std::fs::File::create(err_path).unwrap()))
        .spawn()
        .unwrap();
    let rx = lines_of(&mut child);
    (child, rx)
}

/// The simulated phone's parameters, by name.
fn truth(phone: &Phone) -> [(&'static str, f64); 9] {
    [
        ("bx", phone.b.x),
        ("by", phone.b.y),
        ("bz", phone.b.z),
        ("sx", phone.m[(0, 0)]),
        ("sy", phone.m[(1, 1)]),
        ("sz", phone.m[(2, 2)]),
        ("myx", phone.m[(1, 0)]),
        ("mzx", phone.m[(2, 0)]),
        ("mzy", phone.m[(2, 1)]),
    ]
}

#[test]
fn a_session_on_standard_input_is_guided_pose_by_pose_and_calibrated() {
    let dir = tempfile::tempdir().unwrap();
    let err_path = dir.path().join("stderr.txt");
    let args = [
        "plan",
        "--follow",
        "-",
        "--target-std",
        "bias=0.002,scale=0.0005,misalignment=0.0005",
        "--gravity",
        "9.80665",
        "--samples",
        "600",
    ];
    let args: Vec<&std::ffi::OsStr> = args.iter().map(std::ffi::OsStr::new).collect();
    let (mut child, rx) = start(&args, Stdio::piped(), &err_path);
    let errors = || std::fs::read_to_string(&err_path).unwrap_or_default();
    let mut stdin = child.stdin.take().unwrap();
    stdin.write_all(b"t,ax,ay,az\n").unwrap();
    let mut phone = Phone::new();
    let mut seen = Vec::new();
    let mut poses = 0;
    let mut disturbed = Vec::new();
    // The third pose is knocked after 3 s, the fifth is held too briefly: each is asked for
    // again (the same pose number) before the session goes on.
    let mut line = next_line(&rx, &mut seen).unwrap();
    loop {
        if line.starts_with("targets met") {
            break;
        }
        let (k, up) =
            asked(&line).unwrap_or_else(|| panic!("not a request: {line}\n{}", seen.join("\n")));
        assert_eq!(k, poses + 1, "{}", seen.join("\n"));
        assert!(k <= 30, "targets not met in 30 poses:\n{}", seen.join("\n"));
        let (secs, tap) = match k {
            3 if disturbed.is_empty() => (7.0, Some(3.0)),
            5 if !seen.iter().any(|l| l.contains("too short")) => (2.8, None),
            _ => (6.0, None),
        };
        write_text(&mut stdin, &phone.pose(up, secs, tap));
        if k == 2 {
            // A garbled line mid-stream is left out and said; the session goes on.
            stdin.write_all(b"1e9,not a number,0,9.8\n").unwrap();
        }
        // Answers until the next request: the pose kept, or why not.
        loop {
            line = next_line(&rx, &mut seen).unwrap_or_else(|| {
                panic!(
                    "the command ended mid-session:\n{}\n{}",
                    seen.join("\n"),
                    errors()
                )
            });
            if line.starts_with("next:") || line.starts_with("targets met") {
                break;
            }
            if line.contains("disturbed") {
                assert!(
                    line.starts_with(&format!("pose {k}: disturbed at ")),
                    "{line}"
                );
                disturbed.push(k);
            } else if line.contains("too short") {
                // Said in the measure a kept pose is: still seconds after trimming.
                assert!(
                    line.starts_with(&format!("pose {k}: "))
                        && line.contains("s still, too short (a pose needs 2.0 s or more)"),
                    "{line}"
                );
            } else {
                assert!(
                    line.starts_with(&format!("pose {k}: ")) && line.contains("s still, kept"),
                    "{line}"
                );
                poses = k;
            }
        }
        if k == 3 {
            assert_eq!(
                disturbed,
                [3],
                "the knock at pose 3 is reported:\n{}",
                seen.join("\n")
            );
        }
    }
    assert!(
        seen.iter()
            .any(|l| l.starts_with("pose 5: ") && l.contains("too short")),
        "{}",
        seen.join("\n")
    );
    // The D-optimal design meets these targets in about a dozen poses.
    assert!(
        (9..=20).contains(&poses),
        "{poses} poses:\n{}",
        seen.join("\n")
    );
    assert!(
        errors().contains("is not a number; the line is left out"),
        "{}",
        errors()
    );
    drop(stdin);
    let mut rest = Vec::new();
    while let Some(l) = next_line(&rx, &mut rest) {
        let _ = l;
    }
    assert!(child.wait().unwrap().success(), "{}", rest.join("\n"));
    // The calibration of the session, against the simulated phone (4 sigma).
    for (name, want) in truth(&phone) {
        let (got, std) = table_value(&rest, name);
        assert!(
            std > 0.0 && std < 2e-3,
            "{name}: std {std}\n{}\n{}",
            seen.join("\n"),
            rest.join("\n")
        );
        assert!(
            (got - want).abs() < 4.0 * std,
            "{name}: {got} ± {std}, truth {want}"
        );
    }
}

/// The same session written into an OARS log on disk, rows appended (one transaction per
/// pose) while the command re-reads the file; its answers as JSON lines.
#[test]
fn a_growing_sqlite_log_is_followed_and_calibrated_json() {
    use imu_io_oars::{Log, StreamKind, write_oars};
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("session.sqlite");
    // The logger has created its file but written no sample yet.
    write_oars(&log, &Log::default()).unwrap();
    let err_path = dir.path().join("stderr.txt");
    let mut args: Vec<&std::ffi::OsStr> = ["plan", "--follow"].map(std::ffi::OsStr::new).to_vec();
    args.push(log.as_os_str());
    args.extend(
        [
            "--poll",
            "0.02",
            "--idle",
            "60",
            "--target-std",
            "bias=0.003,scale=0.001,misalignment=0.001",
            "--gravity",
            "9.80665",
            "--avoid-hard",
            "--json",
        ]
        .map(std::ffi::OsStr::new),
    );
    let (mut child, rx) = start(&args, Stdio::null(), &err_path);
    let errors = || std::fs::read_to_string(&err_path).unwrap_or_default();
    let mut conn = rusqlite::Connection::open(&log).unwrap();
    let mut phone = Phone::new();
    let mut seen = Vec::new();
    let mut kept = 0;
    let parse = |l: &str| -> serde_json::Value {
        serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}"))
    };
    let mut msg = parse(&next_line(&rx, &mut seen).unwrap());
    while msg["event"] == "next" {
        let k = msg["pose"].as_u64().unwrap() as usize;
        assert_eq!(k, kept + 1);
        assert!(k <= 30, "{}", seen.join("\n"));
        assert_ne!(msg["attitude"]["hold"], "on_corner", "--avoid-hard");
        let up: Vec<f64> = msg["attitude"]["up"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let samples = phone.pose(Vector3::new(up[0], up[1], up[2]), 6.0, None);
        let tx = conn.transaction().unwrap();
        {
            let mut ins = tx
                .prepare(&format!(
                    "INSERT INTO {} (timestamp_ns, x, y, z) VALUES (?1, ?2, ?3, ?4)",
                    StreamKind::Accelerometer.table()
                ))
                .unwrap();
            for (t, v) in &samples {
                ins.execute((t, v[0], v[1], v[2])).unwrap();
            }
        }
        tx.commit().unwrap();
        loop {
            let line = next_line(&rx, &mut seen)
                .unwrap_or_else(|| panic!("ended mid-session:\n{}\n{}", seen.join("\n"), errors()));
            msg = parse(&line);
            match msg["event"].as_str().unwrap() {
                "kept" => {
                    assert_eq!(msg["pose"], k);
                    kept = k;
                }
                "next" | "complete" => break,
                other => panic!("{other} in a clean session: {line}"),
            }
        }
    }
    assert_eq!(msg["event"], "complete", "{}", seen.join("\n"));
    assert!((9..=20).contains(&kept), "{kept}");
    let report =
        parse(&next_line(&rx, &mut seen).unwrap_or_else(|| panic!("no calibration: {}", errors())));
    assert_eq!(report["event"], "calibration");
    assert!(child.wait().unwrap().success(), "{}", errors());
    let fit = &report["report"]["fits"][0];
    for (name, want) in truth(&phone) {
        let got = fit["parameters"][name].as_f64().unwrap();
        let std = fit["std"][name].as_f64().unwrap();
        assert!(std > 0.0 && std < 3e-3, "{name}: std {std}");
        assert!(
            (got - want).abs() < 4.0 * std,
            "{name}: {got} ± {std}, truth {want}"
        );
    }
}

/// A followed text log replaced while followed (a logger rotating its file): said, and
/// the session ends with what was read before (its poses calibrated), instead of "N poses
/// recorded, as asked" and a failed calibration of the new, short file.
#[test]
fn a_log_replaced_while_followed_ends_the_session_with_what_was_read() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    let err_path = dir.path().join("stderr.txt");
    let errors = || std::fs::read_to_string(&err_path).unwrap_or_default();
    let text = |samples: &[(i64, [f64; 3])]| -> String {
        let mut s = String::from("t,ax,ay,az\n");
        for (t, v) in samples {
            s += &format!(
                "{:.6},{:.6},{:.6},{:.6}\n",
                *t as f64 * 1e-9,
                v[0],
                v[1],
                v[2]
            );
        }
        s
    };
    let mut phone = Phone::new();
    let mut samples = Vec::new();
    for up in [Vector3::z(), Vector3::x(), -Vector3::y()] {
        samples.extend(phone.pose(up, 6.0, None));
    }
    std::fs::write(&log, text(&samples)).unwrap();
    let args = [
        "plan",
        "--follow",
        "log.csv",
        "--poll",
        "0.1",
        "--idle",
        "20",
        "--count",
        "12",
        "--gravity",
        "9.80665",
    ];
    let args: Vec<std::ffi::OsString> = args.iter().map(std::ffi::OsString::from).collect();
    let mut child = Command::new(assert_cmd::cargo::cargo_bin("imu-calib"))
        .args(&args)
        .current_dir(dir.path())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::from(std::fs::File::create(&err_path).unwrap()))
        .spawn()
        .unwrap();
    let rx = lines_of(&mut child);
    let mut seen = Vec::new();
    // The three poses already there are read and kept.
    while !seen.iter().any(|l: &String| l.starts_with("pose 3: ")) {
        next_line(&rx, &mut seen).unwrap_or_else(|| panic!("{}\n{}", seen.join("\n"), errors()));
    }
    // The logger starts a new file under the same name.
    let mut fresh = Phone::new();
    let short = fresh.pose(Vector3::z(), 4.0, None);
    let tmp = dir.path().join("log.csv.new");
    std::fs::write(&tmp, text(&short)).unwrap();
    std::fs::rename(&tmp, &log).unwrap();
    while next_line(&rx, &mut seen).is_some() {}
    let status = child.wait().unwrap();
    assert!(
        errors().contains("was replaced or truncated while followed"),
        "{}",
        errors()
    );
    assert!(
        seen.iter().any(|l| l.contains("ended after 3 kept poses")),
        "{}",
        seen.join("\n")
    );
    // Three poses cannot give nine parameters: the calibration of what was read fails with
    // that reason (the new file holds one pose).
    assert_eq!(status.code(), Some(1));
    assert!(errors().contains("3 static poses given"), "{}", errors());
}

/// A guided session whose reader went away (`| head -1`) stops at its next answer instead
/// of following standard input on for nobody.
#[test]
fn a_session_stops_when_its_output_is_closed() {
    let dir = tempfile::tempdir().unwrap();
    let err_path = dir.path().join("stderr.txt");
    let args = ["plan", "--follow", "-", "--gravity", "9.80665"];
    let args: Vec<&std::ffi::OsStr> = args.iter().map(std::ffi::OsStr::new).collect();
    let mut child = Command::new(assert_cmd::cargo::cargo_bin("imu-calib"))
        .args(&args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::from(std::fs::File::create(&err_path).unwrap()))
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut first = String::new();
    out.read_line(&mut first).unwrap();
    assert!(first.starts_with("next: pose 1"), "{first}");
    drop(out);
    stdin.write_all(b"t,ax,ay,az\n").unwrap();
    let mut phone = Phone::new();
    // Poses keep coming; the command must end on its own, standard input still open.
    for up in [Vector3::z(), Vector3::x(), Vector3::y(), -Vector3::z()] {
        let text: String = phone
            .pose(up, 6.0, None)
            .iter()
            .map(|(t, v)| format!("{:.6},{},{},{}\n", *t as f64 * 1e-9, v[0], v[1], v[2]))
            .collect();
        // Once it has ended, its standard input is closed too.
        if stdin.write_all(text.as_bytes()).is_err() || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(300));
    }
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(
            start.elapsed() < LINE_TIMEOUT,
            "still following for nobody: {}",
            std::fs::read_to_string(&err_path).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    drop(stdin);
}
