//! Opening files without SQLite: whether a file is an SQLite database, reading a whole
//! text file once, and reading one line by line.

use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use crate::IoError;
use crate::error::unreadable;

pub(crate) const SQLITE_MAGIC: &[u8; 16] = b"SQLite format 3\0";

/// The longest text log read (a file, a pipe or standard input), bytes: about 7e7 lines of
/// `t,ax,ay,az`, two days at 400 Hz. Longer text is refused before memory runs out.
pub const MAX_TEXT_BYTES: u64 = 2 << 30;

/// Checks that `path` exists and is readable, and whether it starts like an SQLite file.
/// Only a regular file is opened (a pipe or FIFO is read once, by the text readers).
pub(crate) fn probe(path: &Path) -> Result<bool, IoError> {
    if is_stdin(path) {
        return Ok(false);
    }
    let meta = std::fs::metadata(path).map_err(|e| unreadable(path, e))?;
    if !meta.is_file() {
        return Ok(false);
    }
    let mut f = std::fs::File::open(path).map_err(|e| unreadable(path, e))?;
    let mut head = [0u8; 16];
    let n = f.read(&mut head).map_err(|e| unreadable(path, e))?;
    Ok(n == 16 && &head == SQLITE_MAGIC)
}

/// Reads a whole text file once (so that a pipe or FIFO works): UTF-8 (a byte-order mark
/// is dropped), with `\r\n` and lone `\r` line ends turned into `\n`. An SQLite file is
/// refused with the format to use.
pub(crate) fn read_text_file(path: &Path) -> Result<String, IoError> {
    let mut bytes = Vec::new();
    open_text(path)?
        .read_to_end(&mut bytes)
        .map_err(|e| unreadable(path, e))?;
    if bytes.len() as u64 > MAX_TEXT_BYTES {
        return Err(IoError::TextTooLong {
            path: path.to_path_buf(),
            limit_bytes: MAX_TEXT_BYTES,
        });
    }
    text_of(path, bytes)
}

/// A text file or standard input opened for reading line by line ([`for_each_batch`]), at
/// most [`MAX_TEXT_BYTES`] (a regular file longer than that is refused at once). An SQLite
/// file is refused with the format to use, as [`read_text_file`] does.
pub(crate) fn open_text(path: &Path) -> Result<Box<dyn BufRead>, IoError> {
    let reader: Box<dyn Read> = if is_stdin(path) {
        Box::new(std::io::stdin().lock())
    } else {
        let f = std::fs::File::open(path).map_err(|e| unreadable(path, e))?;
        let regular = f.metadata().is_ok_and(|m| m.is_file());
        if regular && f.metadata().is_ok_and(|m| m.len() > MAX_TEXT_BYTES) {
            return Err(IoError::TextTooLong {
                path: path.to_path_buf(),
                limit_bytes: MAX_TEXT_BYTES,
            });
        }
        Box::new(f)
    };
    // Blocks of 1 MiB: a block's lines are one batch, parsed on several threads when long.
    let mut reader = BufReader::with_capacity(1 << 20, reader.take(MAX_TEXT_BYTES + 1));
    // The first bytes tell an SQLite file (a pipe may give them in pieces).
    let mut head = Vec::with_capacity(SQLITE_MAGIC.len());
    (&mut reader)
        .take(SQLITE_MAGIC.len() as u64)
        .read_to_end(&mut head)
        .map_err(|e| unreadable(path, e))?;
    if head.as_slice() == SQLITE_MAGIC {
        let piped = is_stdin(path) || std::fs::metadata(path).is_ok_and(|m| !m.is_file());
        return Err(if piped {
            IoError::SqliteOnPipe(path.to_path_buf())
        } else {
            IoError::SqliteAsText(path.to_path_buf())
        });
    }
    Ok(Box::new(std::io::Cursor::new(head).chain(reader)))
}

/// Lines of a text in order: line `first_no + i` is `text[ranges[i]]` (its end not
/// included).
pub(crate) struct LineBatch<'a> {
    /// The text the lines are in.
    pub text: &'a str,
    /// The number of the first line (from 1).
    pub first_no: usize,
    /// Each line's bytes in `text`.
    pub ranges: &'a [std::ops::Range<usize>],
}

impl<'a> LineBatch<'a> {
    /// The lines with their numbers.
    pub fn lines(&self) -> impl Iterator<Item = (usize, &'a str)> + '_ {
        let text = self.text;
        self.ranges
            .iter()
            .enumerate()
            .map(move |(i, r)| (self.first_no + i, &text[r.clone()]))
    }

    /// The lines after the first `i`.
    pub fn skip(&self, i: usize) -> LineBatch<'a> {
        LineBatch {
            text: self.text,
            first_no: self.first_no + i,
            ranges: &self.ranges[i.min(self.ranges.len())..],
        }
    }

    /// The lines in `range` of this batch's.
    pub fn part(&self, range: std::ops::Range<usize>) -> LineBatch<'a> {
        LineBatch {
            text: self.text,
            first_no: self.first_no + range.start,
            ranges: &self.ranges[range],
        }
    }

    /// The number of lines.
    pub fn len(&self) -> usize {
        self.ranges.len()
    }
}

/// Calls `f` with every line of `input` in batches, in order, taken from the reader's own
/// buffer a block at a time (no copy of the whole text, none of a line but one that spans
/// two blocks; a batch holds the whole lines of a block, at most [`BATCH_LINES`]): UTF-8
/// checked a block at a time (an error names the offset in the whole text), a byte-order
/// mark dropped, and `\r\n`, `\n` and a lone `\r` all ending a line, numbered as
/// [`text_of`]'s text would number them. Text longer than [`MAX_TEXT_BYTES`] is refused.
pub(crate) fn for_each_batch(
    path: &Path,
    mut input: impl BufRead,
    mut f: impl FnMut(LineBatch<'_>) -> Result<(), IoError>,
) -> Result<(), IoError> {
    let mut lines = Lines {
        path,
        line_no: 0,
        ranges: Vec::new(),
        f: &mut f,
    };
    // The start of a line that the last block did not end, and its offset in the text.
    let mut carry: Vec<u8> = Vec::new();
    let mut carry_at = 0u64;
    let mut offset = 0u64;
    loop {
        let block = input.fill_buf().map_err(|e| unreadable(path, e))?;
        let n = block.len();
        if n == 0 {
            break;
        }
        if offset + n as u64 > MAX_TEXT_BYTES {
            return Err(IoError::TextTooLong {
                path: path.to_path_buf(),
                limit_bytes: MAX_TEXT_BYTES,
            });
        }
        let mut rest = block;
        let mut rest_at = offset;
        if !carry.is_empty() {
            // The line the last block began: completed by this block's first line end.
            match first_line_end(rest) {
                Some(end) => {
                    carry.extend_from_slice(&rest[..=end]);
                    lines.text(&carry, carry_at)?;
                    carry.clear();
                    rest = &rest[end + 1..];
                    rest_at += end as u64 + 1;
                    carry_at = rest_at;
                }
                None => {
                    carry.extend_from_slice(rest);
                    rest = &[];
                }
            }
        }
        // The whole lines in the block, then the start of its last line kept.
        if let Some(end) = memchr::memrchr(b'\n', rest) {
            lines.text(&rest[..=end], rest_at)?;
            rest_at += end as u64 + 1;
            rest = &rest[end + 1..];
        }
        if !rest.is_empty() {
            if carry.is_empty() {
                carry_at = rest_at;
            }
            carry.extend_from_slice(rest);
        }
        offset += n as u64;
        input.consume(n);
    }
    if !carry.is_empty() {
        lines.text(&carry, carry_at)?;
    }
    Ok(())
}

/// The index of the first byte of `bytes` that ends a line whatever follows `bytes`: a
/// `\n`, or a lone `\r` with a byte after it (a `\r` that is the last byte may begin a
/// `\r\n`). A line carried from one block to the next ends there, so that a text of lone
/// `\r` line ends is not carried whole.
fn first_line_end(bytes: &[u8]) -> Option<usize> {
    let i = memchr::memchr2(b'\n', b'\r', bytes)?;
    match (bytes[i], bytes.get(i + 1)) {
        (b'\n', _) => Some(i),
        (_, Some(b'\n')) => Some(i + 1),
        (_, Some(_)) => Some(i),
        (_, None) => None,
    }
}

/// The lines of [`for_each_batch`] handed on, numbered.
struct Lines<'a, F> {
    path: &'a Path,
    line_no: usize,
    /// The ranges of the batch being made (kept for the next).
    ranges: Vec<std::ops::Range<usize>>,
    f: &'a mut F,
}

impl<F: FnMut(LineBatch<'_>) -> Result<(), IoError>> Lines<'_, F> {
    /// Whole lines (the last may lack its end) that start at `at` in the text.
    fn text(&mut self, bytes: &[u8], at: u64) -> Result<(), IoError> {
        let (bytes, at) = match bytes.strip_prefix(b"\xef\xbb\xbf") {
            Some(b) if at == 0 => (b, 3),
            _ => (bytes, at),
        };
        if bytes.is_empty() {
            return Ok(()); // a text of only the mark has no line
        }
        let text = match std::str::from_utf8(bytes) {
            Ok(text) => text,
            Err(e) => {
                // The lines before the one that is not text go first: a problem in them is
                // the first to say.
                let bad = e.valid_up_to();
                if let Some(end) = memchr::memrchr2(b'\n', b'\r', &bytes[..bad]) {
                    self.text(&bytes[..=end], at)?;
                }
                return Err(IoError::NotText {
                    path: self.path.to_path_buf(),
                    offset: at as usize + bad,
                    value: bytes[bad],
                });
            }
        };
        self.ranges.clear();
        for_each_line_range(text, |range| self.line(text, range))?;
        self.flush(text)
    }

    /// Adds a line to the batch, handed on when it is full.
    fn line(&mut self, text: &str, range: std::ops::Range<usize>) -> Result<(), IoError> {
        self.ranges.push(range);
        if self.ranges.len() == BATCH_LINES {
            self.flush(text)?;
        }
        Ok(())
    }

    /// Hands on the batch's lines, if any.
    fn flush(&mut self, text: &str) -> Result<(), IoError> {
        if self.ranges.is_empty() {
            return Ok(());
        }
        let first_no = self.line_no + 1;
        self.line_no += self.ranges.len();
        let r = (self.f)(LineBatch {
            text,
            first_no,
            ranges: &self.ranges,
        });
        self.ranges.clear();
        r
    }
}

/// Calls `f` with the range of each line of `text` (whole lines, the last one's end
/// optional), its end left out: `\r\n`, `\n` and a lone `\r` each end a line. An empty
/// text has no line; `"\n"` has one, empty.
pub(crate) fn for_each_line_range(
    text: &str,
    mut f: impl FnMut(std::ops::Range<usize>) -> Result<(), IoError>,
) -> Result<(), IoError> {
    if text.is_empty() {
        return Ok(());
    }
    let text = text.strip_suffix('\n').unwrap_or(text);
    let mut start = 0;
    if memchr::memchr(b'\r', text.as_bytes()).is_none() {
        // The line ends found by one vectorised scan, not a search per line.
        for end in memchr::memchr_iter(b'\n', text.as_bytes()) {
            f(start..end)?;
            start = end + 1;
        }
        return f(start..text.len());
    }
    // `\r\n` ends one line, a lone `\r` one too.
    let b = text.as_bytes();
    for end in memchr::memchr2_iter(b'\n', b'\r', b) {
        if !(b[end] == b'\n' && end > 0 && b[end - 1] == b'\r') {
            f(start..end)?;
        }
        start = end + 1;
    }
    // A text ending in `\r\n` had its `\n` taken off above: the `\r` ended it.
    if start < text.len() || !text.ends_with('\r') {
        f(start..text.len())?;
    }
    Ok(())
}

/// The most lines in a batch of [`for_each_batch`] (their ranges take 16 bytes a line).
const BATCH_LINES: usize = 1 << 16;

/// A file's bytes as text: UTF-8 (a byte-order mark dropped), `\r\n` and lone `\r` line
/// ends turned into `\n`; `path` names the file in the error.
pub(crate) fn text_of(path: &Path, bytes: Vec<u8>) -> Result<String, IoError> {
    let mut text = String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        IoError::NotText {
            path: path.to_path_buf(),
            offset,
            value: e.as_bytes()[offset],
        }
    })?;
    if text.starts_with('\u{feff}') {
        text.drain(..3);
    }
    if text.contains('\r') {
        text = text.replace("\r\n", "\n").replace('\r', "\n");
    }
    Ok(text)
}

/// Whether a path is `-`: standard input, read by the text readers.
pub(crate) fn is_stdin(path: &Path) -> bool {
    path.as_os_str() == "-"
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use proptest::prelude::*;

    use super::{for_each_batch, text_of};
    use crate::IoError;

    /// The lines of `bytes` as [`text_of`] makes its text (line ends made `\n`, the mark
    /// dropped), numbered from 1, or the offset of its first byte that is not UTF-8.
    fn lines_of_whole(bytes: &[u8]) -> Result<Vec<String>, usize> {
        match text_of(Path::new("t"), bytes.to_vec()) {
            Err(IoError::NotText { offset, .. }) => Err(offset),
            Err(e) => panic!("{e}"),
            Ok(text) if text.is_empty() => Ok(Vec::new()),
            Ok(text) => Ok(text
                .strip_suffix('\n')
                .unwrap_or(&text)
                .split('\n')
                .map(str::to_string)
                .collect()),
        }
    }

    /// [`for_each_batch`] through a reader whose blocks are `block` bytes long.
    fn lines_by_block(bytes: &[u8], block: usize) -> Result<Vec<String>, usize> {
        let mut lines = Vec::new();
        let reader = std::io::BufReader::with_capacity(block, bytes);
        let r = for_each_batch(Path::new("t"), reader, |batch| {
            for (no, line) in batch.lines() {
                assert_eq!(no, lines.len() + 1, "numbered in order");
                lines.push(line.to_string());
            }
            Ok(())
        });
        match r {
            Ok(()) => Ok(lines),
            Err(IoError::NotText { offset, .. }) => {
                // Every line before the one not text was handed on first.
                let whole = String::from_utf8_lossy(&bytes[..offset]).replace("\r\n", "\n");
                let before = whole.replace('\r', "\n").matches('\n').count();
                assert_eq!(lines.len(), before, "the lines before the bad byte");
                Err(offset)
            }
            Err(e) => panic!("{e}"),
        }
    }

    /// A text whose lines end in lone `\r` (old Mac files) is handed on a block at a time,
    /// as one with `\n` ends: no batch holds more than a block and a line.
    #[test]
    fn lone_cr_text_is_handed_on_by_block() {
        let line = "0.125,9.8,-0.5";
        for end in ["\r", "\n", "\r\n"] {
            let text = format!("{line}{end}").repeat(3000);
            let (mut most, mut lines) = (0, 0);
            let reader = std::io::BufReader::with_capacity(256, text.as_bytes());
            for_each_batch(Path::new("t"), reader, |batch| {
                most = most.max(batch.text.len());
                lines += batch.ranges.len();
                assert!(batch.lines().all(|(_, l)| l == line));
                Ok(())
            })
            .unwrap();
            assert_eq!(lines, 3000, "{end:?}");
            assert!(
                most <= 256 + line.len() + 2,
                "{end:?}: a batch of {most} bytes"
            );
        }
    }

    proptest! {
        /// Whatever the block size, a line split between blocks, `\r\n` split between
        /// them, a byte-order mark and bytes that are not UTF-8: the lines (or the bad
        /// byte's offset) of the whole text.
        #[test]
        fn lines_read_by_block_are_the_lines_of_the_whole_text(
            parts in proptest::collection::vec(
                prop_oneof![
                    Just(&b"a"[..]), Just(&b"1.5,"[..]), Just(&b"\n"[..]), Just(&b"\r"[..]),
                    Just(&b"\r\n"[..]), Just(&b"\xc3\xa9"[..]), Just(&b"\xff"[..]),
                    Just(&b"\xef\xbb\xbf"[..]), Just(&b"\xc3"[..]),
                ],
                0..40,
            ),
            bom in any::<bool>(),
            block in 1usize..12,
        ) {
            let mut bytes = if bom { b"\xef\xbb\xbf".to_vec() } else { Vec::new() };
            for p in parts {
                bytes.extend_from_slice(p);
            }
            let whole = lines_of_whole(&bytes);
            prop_assert_eq!(lines_by_block(&bytes, block), whole.clone());
            prop_assert_eq!(lines_by_block(&bytes, 1 << 16), whole);
        }
    }
}
