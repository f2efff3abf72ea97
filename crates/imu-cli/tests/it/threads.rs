//! A machine that refuses threads (a limit on processes or threads, as in a container, or
//! no memory for a thread's stack) makes a run slower, never a failure: the work a refused
//! thread would have done is done on the calling thread, and the outputs are those of a run
//! with threads. `RUST_MIN_STACK` asks every thread the binary starts for a stack larger than
//! any address space, so that the system refuses each one.

use std::path::Path;
use std::process::{Command, Output};

use crate::common::{normal_source, stderr_of};

/// A stack no system can map: every thread of the run is refused.
const REFUSED_STACK: &str = "70368744177664";

fn run(dir: &Path, args: &[&str], refuse_threads: bool) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_imu-calib"));
    c.args(args).current_dir(dir);
    if refuse_threads {
        c.env("RUST_MIN_STACK", REFUSED_STACK);
    } else {
        c.env_remove("RUST_MIN_STACK");
    }
    c.output().unwrap()
}

/// Twelve attitudes, 25 s still each at 100 Hz with a second of turning between them: 31,000
/// accelerometer lines (more than the adjustment's threshold for threads, and text read in
/// several blocks).
fn session(path: &Path) {
    let mut noise = normal_source(41);
    let dirs: [[f64; 3]; 12] = [
        [1., 0., 0.],
        [-1., 0., 0.],
        [0., 1., 0.],
        [0., -1., 0.],
        [0., 0., 1.],
        [0., 0., -1.],
        [1., 1., 0.],
        [1., 0., 1.],
        [0., 1., 1.],
        [-1., -1., 1.],
        [1., -1., -1.],
        [-1., 1., -1.],
    ];
    let unit = |d: [f64; 3]| {
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        [d[0] / n, d[1] / n, d[2] / n]
    };
    let mut text = String::from("t,ax,ay,az\n");
    let mut i = 0usize;
    let mut line = |a: [f64; 3], text: &mut String, noise: &mut dyn FnMut() -> f64| {
        let (b, s) = ([0.07, -0.03, 0.11], [0.98, 1.01, 0.99]);
        text.push_str(&format!(
            "{:.2},{:.6},{:.6},{:.6}\n",
            i as f64 / 100.0,
            b[0] + s[0] * 9.81 * a[0] + 0.02 * noise(),
            b[1] + s[1] * 9.81 * a[1] + 0.02 * noise(),
            b[2] + s[2] * 9.81 * a[2] + 0.02 * noise(),
        ));
        i += 1;
    };
    for (k, d) in dirs.iter().enumerate() {
        let a = unit(*d);
        for _ in 0..2500 {
            line(a, &mut text, &mut noise);
        }
        let next = unit(dirs[(k + 1) % dirs.len()]);
        for j in 0..100 {
            // Turning: the attitude sweeps to the next one with a shake on top.
            let f = j as f64 / 100.0;
            let shake = 3.0 * (j as f64 * 0.7).sin();
            let m = [
                a[0] + f * (next[0] - a[0]),
                a[1] + f * (next[1] - a[1]) + 0.1 * shake,
                a[2] + f * (next[2] - a[2]),
            ];
            line(m, &mut text, &mut noise);
        }
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn a_run_whose_threads_are_refused_gives_the_outputs_of_one_with_threads() {
    let dir = tempfile::tempdir().unwrap();
    session(&dir.path().join("session.csv"));
    // A still stream longer than the denoiser's threshold for threads (2^18 samples).
    let mut noise = normal_source(7);
    let mut still = String::from("t,ax,ay,az\n");
    for i in 0..270_000 {
        still.push_str(&format!(
            "{:.2},{:.5},{:.5},{:.5}\n",
            i as f64 / 100.0,
            0.01 * noise(),
            0.01 * noise(),
            9.81 + 0.01 * noise()
        ));
    }
    std::fs::write(dir.path().join("still.csv"), still).unwrap();
    let cases: [(&[&str], &str); 3] = [
        (
            &[
                "calibrate",
                "session.csv",
                "--units",
                "si",
                "--sensor",
                "accel",
                "--method",
                "mp",
                "--input",
                "rd",
                "--json",
                "-q",
            ],
            "",
        ),
        (&["inspect", "still.csv", "--units", "si", "--json"], ""),
        (
            &["denoise", "still.csv", "--units", "si", "-q", "--out"],
            "denoised.csv",
        ),
    ];
    for (args, out) in cases {
        let mut outputs = Vec::new();
        for refuse in [false, true] {
            let out_name = format!("{refuse}-{out}");
            let mut a: Vec<&str> = args.to_vec();
            if !out.is_empty() {
                a.push(&out_name);
            }
            let o = run(dir.path(), &a, refuse);
            assert!(
                o.status.success(),
                "{args:?} (threads refused: {refuse}): {}",
                stderr_of(&o)
            );
            let written = if out.is_empty() {
                Vec::new()
            } else {
                std::fs::read(dir.path().join(&out_name)).unwrap()
            };
            outputs.push((o.stdout, written));
        }
        assert!(
            outputs[0] == outputs[1],
            "{args:?}: the outputs differ with threads refused"
        );
    }
}

/// Following standard input needs a thread of its own to read it: refused, the session ends
/// at once with the reason, and nothing panics.
#[test]
fn a_refused_reader_thread_ends_a_followed_session_with_the_reason() {
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_imu-calib"))
        .args(["plan", "--follow", "-", "--units", "si"])
        .current_dir(dir.path())
        .env("RUST_MIN_STACK", REFUSED_STACK)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The session may end before it reads anything: a closed pipe is no failure here.
    let _ = child
        .stdin
        .take()
        .unwrap()
        .write_all(b"t,ax,ay,az\n0.00,0,0,9.81\n");
    let o = child.wait_with_output().unwrap();
    let err = stderr_of(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("standard input: reading the lines as they come: no thread could be started"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}
