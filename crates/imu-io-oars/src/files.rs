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

/// A text file or standard input opened for reading line by line ([`for_each_line`]), at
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
    let mut reader = BufReader::with_capacity(1 << 16, reader.take(MAX_TEXT_BYTES + 1));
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

/// Calls `f(line number, line)` for every line of `input`, read into one buffer that each
/// line reuses (no copy of the whole text): UTF-8 checked line by line (an error names the
/// offset in the whole text), a byte-order mark dropped, and `\r\n`, `\n` and a lone `\r`
/// all ending a line, numbered as [`text_of`]'s text would number them. Text longer than
/// [`MAX_TEXT_BYTES`] is refused.
pub(crate) fn for_each_line(
    path: &Path,
    mut input: impl BufRead,
    mut f: impl FnMut(usize, &str) -> Result<(), IoError>,
) -> Result<(), IoError> {
    let mut buf = Vec::new();
    let (mut offset, mut line_no) = (0u64, 0usize);
    loop {
        buf.clear();
        let n = input
            .read_until(b'\n', &mut buf)
            .map_err(|e| unreadable(path, e))?;
        if n == 0 {
            return Ok(());
        }
        if offset + n as u64 > MAX_TEXT_BYTES {
            return Err(IoError::TextTooLong {
                path: path.to_path_buf(),
                limit_bytes: MAX_TEXT_BYTES,
            });
        }
        let mut bytes = buf.as_slice();
        let mut skipped = 0;
        if offset == 0 && bytes.starts_with(b"\xef\xbb\xbf") {
            bytes = &bytes[3..];
            skipped = 3;
        }
        let text = std::str::from_utf8(bytes).map_err(|e| {
            let at = e.valid_up_to();
            IoError::NotText {
                path: path.to_path_buf(),
                offset: offset as usize + skipped + at,
                value: bytes[at],
            }
        })?;
        offset += n as u64;
        let text = text.strip_suffix('\n').unwrap_or(text);
        let text = text.strip_suffix('\r').unwrap_or(text);
        if text.contains('\r') {
            for part in text.split('\r') {
                line_no += 1;
                f(line_no, part)?;
            }
        } else {
            line_no += 1;
            f(line_no, text)?;
        }
    }
}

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
