//! One line's fields: read in one pass where the line has the common shape
//! ([`parse_plain`]), else split and parsed field by field (the general way, in
//! [`crate::text`]), with the helpers both use.

use crate::text::{Column, Separator};

/// The fields of a line in the common shape parsed into `values`, in one pass over its
/// bytes: whether it had that shape (each field a number the parser reads whole, or any
/// text in a skipped column; one comma or semicolon, or a run of spaces and tabs, between
/// fields; nothing around them). Any other line is left to the general way, field by field;
/// where this way takes a line the general way takes it too, with the same values (the
/// fields split alike, each number read by a correctly rounded parser).
pub(crate) fn parse_plain(
    body: &[u8],
    columns: &[Column],
    sep: Separator,
    values: &mut Vec<f64>,
) -> bool {
    let is_sep = |b: u8| match sep {
        Separator::Comma => b == b',',
        Separator::Semicolon => b == b';',
        Separator::Whitespace => b == b' ' || b == b'\t',
    };
    values.clear();
    let mut rest = body;
    for (k, col) in columns.iter().enumerate() {
        if *col == Column::Skip {
            let end = rest.iter().position(|&b| is_sep(b)).unwrap_or(rest.len());
            rest = &rest[end..];
            values.push(0.0); // never parsed: `_` skips whatever the column holds
        } else {
            match fast_float2::parse_partial::<f64, _>(rest) {
                Ok((v, n)) => {
                    values.push(v);
                    rest = &rest[n..];
                }
                Err(_) => return false,
            }
        }
        if k + 1 == columns.len() {
            return rest.is_empty();
        }
        let gap = match sep {
            Separator::Whitespace => rest.iter().take_while(|&&b| is_sep(b)).count(),
            _ => usize::from(rest.first().is_some_and(|&b| is_sep(b))),
        };
        if gap == 0 {
            return false;
        }
        rest = &rest[gap..];
    }
    false
}

/// `str::trim`, with the common case (no white space at either end, told by the end bytes)
/// taken without decoding characters.
pub(crate) fn trim(field: &str) -> &str {
    let may_be_space = |b: &u8| b.is_ascii_whitespace() || *b >= 0x80;
    let b = field.as_bytes();
    if b.first().is_some_and(may_be_space) || b.last().is_some_and(may_be_space) {
        field.trim()
    } else {
        field
    }
}

/// A field as a number; with semicolons a decimal comma is a point (`scratch` holds the
/// field so changed).
pub(crate) fn parse_field(sep: Separator, field: &str, scratch: &mut String) -> Option<f64> {
    if sep == Separator::Semicolon && field.contains(',') {
        scratch.clear();
        scratch.extend(field.chars().map(|c| if c == ',' { '.' } else { c }));
        scratch.parse().ok()
    } else {
        field.parse().ok()
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use proptest::prelude::*;

    use super::parse_plain;
    use crate::table::TextTable;
    use crate::text::{ColumnSpec, Separator};

    const SPECS: [&str; 3] = ["t,ax,ay,az", "t,_,ax,ay,az,gx,gy,gz", "ax,ay,az"];

    /// Fields as loggers write them, and as they should not.
    fn field() -> impl Strategy<Value = String> {
        prop_oneof![
            any::<f64>().prop_map(|v| format!("{v}")),
            any::<f64>().prop_map(|v| format!("{v:e}")),
            (-1e4..1e4f64).prop_map(|v| format!("{v:.6}")),
            (-1e4..1e4f64).prop_map(|v| format!("{v:.2}")),
            any::<i64>().prop_map(|v| format!("{v}")),
            prop::sample::select(vec![
                "nan",
                "NaN",
                "+nan",
                "-nan",
                "inf",
                "-inf",
                "+inf",
                "infinity",
                "Infinity",
                "infinit",
                "+1.5",
                "-.5",
                "1.",
                ".",
                "-",
                "+",
                "1e",
                "1e+5",
                "1E-3",
                "1e-400",
                "1.5e500",
                "0x10",
                "1_0",
                "9,81",
                " 1.5",
                "1.5 ",
                "",
                "abc",
                "1.5.2",
                "--1",
                "3.14159265358979323846264338327950288",
                "00012.5000",
                "1e0000000000000000001",
            ])
            .prop_map(str::to_string),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2048))]

        /// Wherever the one-pass way takes a line, the general way takes it too with the
        /// same values, to the bit (any NaN a NaN).
        #[test]
        fn a_plain_line_reads_as_the_general_way_reads_it(
            spec in prop::sample::select(SPECS.to_vec()),
            sep in prop::sample::select(vec![
                Separator::Comma, Separator::Semicolon, Separator::Whitespace,
            ]),
            fields in proptest::collection::vec(field(), 10),
            extra in prop::sample::select(vec![-1i32, 0, 0, 0, 0, 1]),
            gaps in proptest::collection::vec(
                prop::sample::select(vec!["", " ", "  ", "\t", ",", ";", ", "]), 10),
            use_sep in proptest::collection::vec(prop::bool::weighted(0.95), 10),
        ) {
            let spec: ColumnSpec = spec.parse().expect("a spec");
            let sep_text = match sep {
                Separator::Comma => ",",
                Separator::Semicolon => ";",
                Separator::Whitespace => " ",
            };
            let n = (spec.columns.len() as i32 + extra) as usize;
            let mut line = String::new();
            for (k, f) in fields.iter().take(n).enumerate() {
                if k > 0 {
                    line.push_str(if use_sep[k] { sep_text } else { gaps[k] });
                }
                line.push_str(f);
            }
            let body = line.trim();
            let mut plain = Vec::new();
            if parse_plain(body.as_bytes(), &spec.columns, sep, &mut plain) {
                let mut table = TextTable::new(Path::new("t"), &spec, None, sep);
                let (n, bad) = table.parse_split(body);
                prop_assert_eq!(n, spec.columns.len(), "{:?}", body);
                prop_assert!(bad.is_none(), "{:?}: {:?}", body, bad);
                let general = table.values();
                prop_assert_eq!(general.len(), plain.len());
                for (a, b) in plain.iter().zip(general) {
                    prop_assert!(
                        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                        "{:?}: {} and {}", body, a, b
                    );
                }
            }
        }
    }

    /// The common lines do take the one-pass way (the property above is not empty).
    #[test]
    fn common_lines_are_plain() {
        let spec: ColumnSpec = "t,ax,ay,az".parse().expect("a spec");
        let mut v = Vec::new();
        for (line, sep) in [
            ("0.01,0.050015,-0.024639,9.810495", Separator::Comma),
            ("1700000000.123;-1e-3;+2.5;9.81", Separator::Semicolon),
            ("12 0.1\t-0.2   9.8", Separator::Whitespace),
        ] {
            assert!(
                parse_plain(line.as_bytes(), &spec.columns, sep, &mut v),
                "{line}"
            );
            assert_eq!(v.len(), 4);
        }
        assert_eq!(v, [12.0, 0.1, -0.2, 9.8]);
        // Spaces around a field, a decimal comma, a field too many: the general way.
        for (line, sep) in [
            ("0.01, 0.05,-0.02,9.81", Separator::Comma),
            ("0,01;0,05;-0,02;9,81", Separator::Semicolon),
            ("0.01,0.05,-0.02,9.81,1", Separator::Comma),
            ("0.01,0.05,-0.02", Separator::Comma),
        ] {
            assert!(
                !parse_plain(line.as_bytes(), &spec.columns, sep, &mut v),
                "{line}"
            );
        }
    }
}
