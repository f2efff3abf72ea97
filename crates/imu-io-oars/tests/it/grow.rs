//! Logs read as they grow: the pieces, appended, are the log read whole.

use std::collections::BTreeMap;

use imu_io_oars::*;
use imu_model::nalgebra::Vector3;
use rusqlite::Connection;

use crate::{faces, synthetic};

/// A reproducible stream of piece lengths from 1 to `max`.
fn pieces(seed: u64, max: usize) -> impl FnMut() -> usize {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        1 + (s >> 33) as usize % max
    }
}

fn same_streams(a: &Log, b: &Log, what: &str) {
    assert_eq!(
        a.streams.keys().collect::<Vec<_>>(),
        b.streams.keys().collect::<Vec<_>>(),
        "{what}"
    );
    for (k, s) in &a.streams {
        let t = &b.streams[k];
        assert_eq!(s.timestamps_ns, t.timestamps_ns, "{what}: {k} times");
        assert_eq!(s.samples, t.samples, "{what}: {k} values, bit for bit");
        assert_eq!(s.row_ids, t.row_ids, "{what}: {k} rowids");
    }
}

/// Text tables read a line at a time in pieces of every size, and as text cut anywhere a
/// line ends (a `\r\n` cut between its two bytes too), give the rows a read of the whole
/// text gives: a header table whose time unit comes from its rows, a spec'd table without a
/// time column (the row count is the time base across pieces), and a semicolon table with
/// decimal commas. A bad line is left out with its own line number, a repeated or backward
/// time stamp across a piece's start is dropped and counted as in the whole read.
#[test]
fn text_read_as_it_grows_equals_text_read_whole() {
    let (log, _) = synthetic(&faces()[..3], 3.0);
    let acc = &log.streams[&StreamKind::Accelerometer];
    let row = |i: usize, sep: &str| {
        let v = acc.samples[i];
        let t = acc.timestamps_ns[i] as f64 * 1e-9;
        let cells = [
            format!("{t:.4}"),
            format!("{:.6}", v.x),
            format!("{:.6}", v.y),
            format!("{:.6}", v.z),
        ];
        if sep == ";" {
            cells
                .iter()
                .map(|c| c.replace('.', ","))
                .collect::<Vec<_>>()
                .join(";")
        } else {
            cells.join(sep)
        }
    };
    let n = acc.len();
    let table = |header: &str, sep: &str, nl: &str| {
        let mut text = format!("# a comment first\n{header}{nl}");
        for i in 0..n {
            text.push_str(&row(i, sep));
            text.push_str(nl);
            if i == 700 {
                // The same time again, then one stepping back: dropped in the whole read.
                text.push_str(&row(i, sep));
                text.push_str(nl);
                text.push_str(&row(i - 3, sep));
                text.push_str(nl);
            }
        }
        text
    };
    let cases = [
        (table("time,ax,ay,az", ",", "\n"), Format::Auto),
        (table("time;ax;ay;az", ";", "\r\n"), Format::Auto),
        (
            table("", " ", "\n").replacen("\n\n", "\n", 1),
            Format::Text {
                spec: "_,ax,ay,az".parse().unwrap(),
                rate_hz: Some(100.0),
            },
        ),
    ];
    for (k, (text, format)) in cases.iter().enumerate() {
        let whole = read_log_text("piece", text, format.clone()).unwrap();
        // Without a time column the rows' count is the time: none repeats.
        assert!(
            k == 2
                || whole
                    .findings
                    .iter()
                    .any(|f| matches!(f, Finding::BackwardTimestamps { count: 1, .. })),
            "case {k}: the whole read drops a row: {:?}",
            whole.findings
        );
        // By lines, in pieces.
        let mut f = TextFollower::new("piece", format.clone(), None).unwrap();
        let mut grown = Log::default();
        let mut next = pieces(k as u64, 400);
        let lines: Vec<&str> = text.lines().collect();
        let mut at = 0;
        while at < lines.len() {
            let m = next().min(lines.len() - at);
            for l in &lines[at..at + m] {
                f.push_line(l).unwrap();
            }
            at += m;
            if let Some(Growth::More(piece)) = f.take().unwrap() {
                grown.append(piece);
            }
        }
        if let Some(Growth::More(piece)) = f.finish().unwrap() {
            grown.append(piece);
        }
        assert!(f.take_left_out().is_empty());
        same_streams(&whole, &grown, &format!("case {k}, by lines"));
        assert_eq!(whole.findings, grown.findings, "case {k}");
        // As text cut at line ends, a `\r\n` between its bytes too.
        let mut f = TextFollower::new("piece", format.clone(), None).unwrap();
        let mut grown = Log::default();
        let bytes = text.as_bytes();
        let mut at = 0;
        while at < bytes.len() {
            let mut end = (at + next() * 40).min(bytes.len());
            while end < bytes.len() && !matches!(bytes[end - 1], b'\n' | b'\r') {
                end += 1;
            }
            f.push_text(&text[at..end]).unwrap();
            at = end;
            if let Some(Growth::More(piece)) = f.take().unwrap() {
                grown.append(piece);
            }
        }
        if let Some(Growth::More(piece)) = f.finish().unwrap() {
            grown.append(piece);
        }
        same_streams(&whole, &grown, &format!("case {k}, as text"));
        assert_eq!(
            f.lines(),
            text.lines().count(),
            "case {k}: every line counted once"
        );
    }
    // A bad line: left out with its number, the others read.
    let text = &cases[0].0;
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines.insert(500, "12.0,0,zero,9.8".into());
    let mut f = TextFollower::new("piece", Format::Auto, None).unwrap();
    let mut grown = Log::default();
    for (i, l) in lines.iter().enumerate() {
        f.push_line(l).unwrap();
        if i % 97 == 0
            && let Some(Growth::More(piece)) = f.take().unwrap()
        {
            grown.append(piece);
        }
    }
    if let Some(Growth::More(piece)) = f.finish().unwrap() {
        grown.append(piece);
    }
    let left = f.take_left_out();
    assert!(
        matches!(&left[..], [IoError::Parse { line: 501, .. }]),
        "{left:?}"
    );
    same_streams(
        &read_log_text("piece", text, Format::Auto).unwrap(),
        &grown,
        "bad line",
    );
}

/// An OARS log read past the rowids read before, as a logger adds rows between the reads
/// (samples, events, fixes), is the log read whole, rowids too.
#[test]
fn oars_read_after_its_rowids_equals_read_whole() {
    let (log, _) = synthetic(&faces()[..2], 3.0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("grow.sqlite");
    // The first third of every stream written as a file, the rest added in pieces.
    let mut first = log.clone();
    for s in first.streams.values_mut() {
        let k = s.len() / 3;
        s.timestamps_ns.truncate(k);
        s.samples.truncate(k);
    }
    first.location.truncate(2);
    write_oars(&path, &first).unwrap();
    let opts = ReadOptions {
        row_ids: true,
        ..ReadOptions::default()
    };
    let mut after = BTreeMap::new();
    let mut grown = read_oars_after(&path, &opts, &mut after).unwrap();
    let conn = Connection::open(&path).unwrap();
    let mut next = pieces(7, 300);
    let mut at: BTreeMap<StreamKind, usize> =
        first.streams.iter().map(|(k, s)| (*k, s.len())).collect();
    let mut events = 0;
    loop {
        let mut added = false;
        for (kind, s) in &log.streams {
            let from = at[kind];
            let to = (from + next()).min(s.len());
            for i in from..to {
                let v = s.samples[i];
                conn.execute(
                    &format!(
                        "INSERT INTO {} (timestamp_ns, x, y, z) VALUES (?1, ?2, ?3, ?4)",
                        kind.table()
                    ),
                    rusqlite::params![s.timestamps_ns[i], v.x, v.y, v.z],
                )
                .unwrap();
            }
            added |= to > from;
            at.insert(*kind, to);
        }
        if events < 3 {
            conn.execute(
                "INSERT INTO events (timestamp_ns, kind) VALUES (?1, 'pause')",
                [events * 1000],
            )
            .unwrap();
            events += 1;
        }
        grown.append(read_oars_after(&path, &opts, &mut after).unwrap());
        if !added {
            break;
        }
    }
    let whole = read_log(&path, Format::Oars, &opts).unwrap();
    same_streams(&whole, &grown, "OARS");
    for s in whole.streams.values() {
        assert_eq!(s.len(), log.streams[&s.kind].len());
    }
    assert_eq!(whole.events, grown.events);
    assert_eq!(whole.events.len(), 3);
    assert_eq!(whole.location, grown.location);
    let _ = Vector3::<f64>::zeros();
}
