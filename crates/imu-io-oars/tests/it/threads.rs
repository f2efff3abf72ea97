//! Text read on several threads: the same log, and the same first error, as on one.

use imu_io_oars::*;

/// `rows` data lines for `spec` (numbers of the common shape, some written otherwise so
/// that the general way reads them), a header, comments and blank lines among them;
/// the data line of each index in `bad` is not a number in its second field. With the
/// line number of each bad line.
fn text(spec: &str, rows: usize, bad: &[usize]) -> (String, Vec<usize>) {
    text_with(spec, ",", rows, bad)
}

/// `text` with fields separated by `sep` (with `;`, decimal commas).
fn text_with(spec: &str, sep: &str, rows: usize, bad: &[usize]) -> (String, Vec<usize>) {
    let columns = spec.split(',').count();
    let mut lcg = crate::testing::Lcg(11);
    let mut next = move || lcg.uniform();
    let mut out = format!("{}\n", spec.replace(',', sep));
    let (mut line_no, mut bad_lines) = (1, Vec::new());
    for r in 0..rows {
        if r % 997 == 5 {
            out.push_str("# a comment\n");
            line_no += 1;
        }
        if r % 1501 == 7 {
            out.push('\n');
            line_no += 1;
        }
        let fields: Vec<String> = (0..columns)
            .map(|c| match (c, spec.starts_with('t'), r % 409) {
                (0, true, _) if spec.starts_with("t_ns") => (r as i64 * 10_000_000).to_string(),
                (0, true, _) => format!("{:.3}", r as f64 * 0.01),
                (0, false, _) if spec.starts_with('i') => (r + r / 50).to_string(),
                (_, _, 3) => format!(" {:e} ", 9.8 * next()),
                _ => format!("{:.6}", 9.8 * next()),
            })
            .map(|f: String| if sep == ";" { f.replace('.', ",") } else { f })
            .collect();
        line_no += 1;
        if bad.contains(&r) {
            let mut f = fields.clone();
            f[1] = "x1".into();
            out.push_str(&f.join(sep));
            bad_lines.push(line_no);
        } else {
            out.push_str(&fields.join(sep));
        }
        out.push('\n');
    }
    (out, bad_lines)
}

/// `text` written to a file in a folder of its own (kept while the folder lives).
fn file(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().expect("a folder");
    let path = dir.path().join("log.csv");
    std::fs::write(&path, text).expect("written");
    (dir, path)
}

/// The file read by `spec` on `threads` threads (1 MiB blocks, as every text file is read:
/// batches long enough for several threads).
fn read(
    path: &std::path::Path,
    spec: &str,
    rate_hz: Option<f64>,
    threads: usize,
) -> Result<Log, IoError> {
    let opts = ReadOptions {
        threads: Some(threads),
        ..ReadOptions::default()
    };
    let format = Format::Text {
        spec: spec.parse()?,
        rate_hz,
    };
    read_log(path, format, &opts)
}

const SPECS: [(&str, Option<f64>); 4] = [
    ("t,ax,ay,az", None),
    ("t_ns,_,ax,ay,az", None),
    ("ax,ay,az,gx,gy,gz", Some(100.0)),
    ("i,ax,ay,az", Some(50.0)),
];

/// Parts parsed on threads make the rows one thread makes, times of the row count
/// included (no time column: each part's rows learn their place when they join).
#[test]
fn rows_read_on_threads_are_those_read_on_one() {
    for (spec, rate) in SPECS {
        let (text, _) = text(spec, 60_000, &[]);
        let (_dir, path) = file(&text);
        let one = read(&path, spec, rate, 1).expect("read");
        let n = one.streams.values().next().map_or(0, |s| s.len());
        assert_eq!(n, 60_000, "{spec}");
        for threads in [2, 3, 7] {
            assert!(
                read(&path, spec, rate, threads).expect("read") == one,
                "{spec} {threads}"
            );
        }
    }
    // Fields by runs of white space, and by semicolons with decimal commas (the general
    // way, each thread with a scratch field of its own).
    for sep in [" ", ";"] {
        let (text, _) = text_with("t,ax,ay,az", sep, 60_000, &[]);
        let (_dir, path) = file(&text);
        let one = read(&path, "t,ax,ay,az", None, 1).expect("read");
        assert_eq!(
            one.streams.values().next().map_or(0, |s| s.len()),
            60_000,
            "{sep:?}"
        );
        for threads in [2, 3] {
            assert!(
                read(&path, "t,ax,ay,az", None, threads).expect("read") == one,
                "{sep:?} {threads}"
            );
        }
    }
}

/// Lines drawn from what loggers write and what they should not (bad numbers, missing
/// and extra fields, blank lines, comments, `\r\n`): read on threads, the same log or the
/// same error as on one.
#[test]
fn any_lines_read_on_threads_as_on_one() {
    let pieces = [
        "1.5", "-0.25", "9.81", "1e-3", " 2 ", "x", "", "nan", "+inf", "0x10", "1,5", "-",
    ];
    for seed in 1..=8u64 {
        let mut lcg = crate::testing::Lcg(seed);
        let mut text = String::from("t,ax,ay,az\n");
        // Lines that do not read only from a row on that moves with the seed, so that the
        // first falls in one thread's part or another's.
        let from = seed * 2_400;
        for row in 0..20_000u64 {
            let r = lcg.next_u64();
            let kind = if row < from { 999 } else { (r >> 32) % 1000 };
            match kind {
                0 => text.push_str("# note\n"),
                1 => text.push('\n'),
                2 if seed.is_multiple_of(2) => text.push_str("1,2,3\n"),
                3 if seed.is_multiple_of(3) => {
                    text.push_str(pieces[(r % 12) as usize]);
                    text.push_str(",1,2,3\n");
                }
                _ => {
                    let end = if r.is_multiple_of(7) { "\r\n" } else { "\n" };
                    text.push_str(&format!("{:.2},0.1,-0.2,9.8{end}", row as f64 * 0.01));
                }
            }
        }
        let (_dir, path) = file(&text);
        let one = read(&path, "t,ax,ay,az", None, 1).map_err(|e| e.to_string());
        for threads in [2, 3] {
            let many = read(&path, "t,ax,ay,az", None, threads).map_err(|e| e.to_string());
            assert!(many == one, "seed {seed}, {threads} threads");
        }
    }
}

/// Whichever part a bad line falls in, and whatever the other parts hold, the error is
/// that of the first bad line, as on one thread.
#[test]
fn the_first_bad_line_is_the_one_reported_on_any_number_of_threads() {
    for bad in [
        vec![20],
        vec![20_000],
        vec![20_000, 25_000],
        vec![14_000, 5_000],
        vec![59_999],
    ] {
        let (spec, rate) = SPECS[0];
        let (text, lines) = text(spec, 60_000, &bad);
        let (_dir, path) = file(&text);
        let first = *lines.iter().min().expect("a bad line");
        for threads in [1, 2, 3] {
            match read(&path, spec, rate, threads) {
                Err(IoError::Parse { line, column, .. }) => {
                    assert_eq!((line, column.as_str()), (first, "2"), "{bad:?} {threads}");
                }
                other => panic!("{bad:?} on {threads}: {other:?}"),
            }
        }
    }
}
