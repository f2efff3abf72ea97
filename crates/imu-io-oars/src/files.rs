//! Opening files without SQLite: whether a file is an SQLite database, and reading a whole
//! text file once.

use std::io::Read;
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
    let too_long = || IoError::TextTooLong {
        path: path.to_path_buf(),
        limit_bytes: MAX_TEXT_BYTES,
    };
    let bytes = if is_stdin(path) {
        // An endless stream (`yes ... |`) ends here, not when memory runs out.
        let mut b = Vec::new();
        std::io::stdin()
            .lock()
            .take(MAX_TEXT_BYTES + 1)
            .read_to_end(&mut b)
            .map_err(|e| unreadable(path, e))?;
        if b.len() as u64 > MAX_TEXT_BYTES {
            return Err(too_long());
        }
        b
    } else {
        let f = std::fs::File::open(path).map_err(|e| unreadable(path, e))?;
        let regular = f.metadata().is_ok_and(|m| m.is_file());
        if regular && f.metadata().is_ok_and(|m| m.len() > MAX_TEXT_BYTES) {
            return Err(too_long());
        }
        let mut b = Vec::new();
        f.take(MAX_TEXT_BYTES + 1)
            .read_to_end(&mut b)
            .map_err(|e| unreadable(path, e))?;
        if b.len() as u64 > MAX_TEXT_BYTES {
            return Err(too_long());
        }
        b
    };
    if bytes.starts_with(SQLITE_MAGIC) {
        let piped = is_stdin(path) || std::fs::metadata(path).is_ok_and(|m| !m.is_file());
        return Err(if piped {
            IoError::SqliteOnPipe(path.to_path_buf())
        } else {
            IoError::SqliteAsText(path.to_path_buf())
        });
    }
    text_of(path, bytes)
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
