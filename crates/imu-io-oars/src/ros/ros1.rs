//! ROS 1 bags (format 2.0), read front to back: the file is a sequence of records, each a
//! header (`name=value` fields, `op` saying what the record is) and a data block. Chunk
//! records (op 5) hold, compressed by `none`, `bz2` or `lz4` (LZ4 frames), the connection
//! records (op 7: `topic` in the header, the message type in the data's `type` field) and
//! the message data records (op 2: `conn` and `time` in the header, the serialised message
//! as data). The index section after the chunks repeats the connections and is skipped.
//!
//! Every length is checked against the file before it is read, and a chunk's declared size
//! against what its compression can produce, so that a damaged or hostile bag is an error,
//! never an allocation of what it claims.

use std::collections::HashMap;
use std::io::{BufReader, Read};
use std::path::Path;

use super::{Collector, Encoding};
use crate::IoError;

/// Record kinds (the header's `op` field).
const OP_MESSAGE_DATA: u8 = 0x02;
const OP_BAG_HEADER: u8 = 0x03;
const OP_CHUNK: u8 = 0x05;
const OP_CONNECTION: u8 = 0x07;

/// No record header is this long (ROS writes a few hundred bytes).
const MAX_HEADER_BYTES: u32 = 1 << 20;
/// No chunk expands to more than this (ROS writes 768 KiB chunks by default).
const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// A record's header fields.
struct Header<'a> {
    fields: Vec<(&'a [u8], &'a [u8])>,
}

impl<'a> Header<'a> {
    fn parse(mut b: &'a [u8]) -> Option<Self> {
        let mut fields = Vec::new();
        while !b.is_empty() {
            let n = u32::from_le_bytes(b.get(..4)?.try_into().ok()?) as usize;
            let field = b.get(4..4usize.checked_add(n)?)?;
            let eq = field.iter().position(|c| *c == b'=')?;
            fields.push((&field[..eq], &field[eq + 1..]));
            b = &b[4 + n..];
        }
        Some(Self { fields })
    }

    fn get(&self, name: &str) -> Option<&'a [u8]> {
        self.fields
            .iter()
            .find(|(k, _)| *k == name.as_bytes())
            .map(|(_, v)| *v)
    }

    fn op(&self) -> Option<u8> {
        self.get("op").and_then(|v| v.first().copied())
    }

    fn u32(&self, name: &str) -> Option<u32> {
        Some(u32::from_le_bytes(self.get(name)?.try_into().ok()?))
    }

    fn text(&self, name: &str) -> Option<String> {
        self.get(name)
            .map(|v| String::from_utf8_lossy(v).into_owned())
    }

    /// A ROS `time` field (uint32 sec, uint32 nsec), ns.
    fn time_ns(&self, name: &str) -> Option<i64> {
        let v = self.get(name)?;
        let sec = u32::from_le_bytes(v.get(..4)?.try_into().ok()?);
        let nsec = u32::from_le_bytes(v.get(4..8)?.try_into().ok()?);
        Some(i64::from(sec) * 1_000_000_000 + i64::from(nsec))
    }
}

/// The topic and type of each connection id.
type Connections = HashMap<u32, (String, String)>;

/// A record as read: its header bytes and its data.
type RawRecord = (Vec<u8>, Vec<u8>);

/// Reads one record of `r` (`None` at the end of the file).
fn next_record(
    r: &mut impl Read,
    remaining: &mut u64,
    path: &Path,
) -> Result<Option<RawRecord>, IoError> {
    let bad = |detail: String| IoError::Ros {
        path: path.to_path_buf(),
        detail,
    };
    let mut len = [0u8; 4];
    match r.read(&mut len[..1]) {
        Ok(0) => return Ok(None),
        Ok(_) => {}
        Err(e) => return Err(read_error(path, e)),
    }
    r.read_exact(&mut len[1..])
        .map_err(|e| truncated(path, e))?;
    let header_len = u32::from_le_bytes(len);
    if header_len > MAX_HEADER_BYTES || u64::from(header_len) + 8 > *remaining {
        return Err(bad(format!(
            "a record header of {header_len} bytes where {remaining} bytes remain: the bag is damaged or truncated"
        )));
    }
    let mut header = vec![0u8; header_len as usize];
    r.read_exact(&mut header).map_err(|e| truncated(path, e))?;
    r.read_exact(&mut len).map_err(|e| truncated(path, e))?;
    let data_len = u64::from(u32::from_le_bytes(len));
    *remaining -= u64::from(header_len) + 8;
    if data_len > *remaining {
        return Err(bad(format!(
            "a record of {data_len} bytes where {remaining} bytes remain: the bag is truncated (a recording that was stopped before it closed the bag?)"
        )));
    }
    let mut data = vec![0u8; data_len as usize];
    r.read_exact(&mut data).map_err(|e| truncated(path, e))?;
    *remaining -= data_len;
    Ok(Some((header, data)))
}

fn read_error(path: &Path, e: std::io::Error) -> IoError {
    IoError::Unreadable {
        path: path.to_path_buf(),
        source: e,
    }
}

fn truncated(path: &Path, e: std::io::Error) -> IoError {
    if e.kind() == std::io::ErrorKind::UnexpectedEof {
        IoError::Ros {
            path: path.to_path_buf(),
            detail: "the bag ends inside a record: it is truncated".into(),
        }
    } else {
        read_error(path, e)
    }
}

/// Handles a connection or message data record (top level or inside a chunk).
fn record(
    path: &Path,
    h: &Header<'_>,
    data: &[u8],
    conns: &mut Connections,
    c: &mut Collector,
) -> Result<(), IoError> {
    match h.op() {
        Some(OP_CONNECTION) => {
            let (Some(id), Some(topic)) = (h.u32("conn"), h.text("topic")) else {
                return Err(IoError::Ros {
                    path: path.to_path_buf(),
                    detail: "a connection record without its `conn` or `topic`".into(),
                });
            };
            let msgtype = Header::parse(data)
                .and_then(|d| d.text("type"))
                .unwrap_or_default();
            c.topic(&topic, &msgtype);
            conns.insert(id, (topic, msgtype));
        }
        Some(OP_MESSAGE_DATA) => {
            let (Some(id), Some(t)) = (h.u32("conn"), h.time_ns("time")) else {
                return Err(IoError::Ros {
                    path: path.to_path_buf(),
                    detail: "a message record without its `conn` or `time`".into(),
                });
            };
            if let Some((topic, msgtype)) = conns.get(&id) {
                c.message(topic, msgtype, Encoding::Ros1, t, data);
            }
        }
        _ => {}
    }
    Ok(())
}

/// At most `size` bytes a decompressor gives (room made as they come: a chunk's declared
/// size is not trusted for an allocation).
fn expand(r: impl Read, size: u64) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::with_capacity(size.min(1 << 24) as usize);
    r.take(size).read_to_end(&mut out)?;
    Ok(out)
}

/// A chunk's records, decompressed.
fn chunk_records(
    path: &Path,
    h: &Header<'_>,
    data: &[u8],
    conns: &mut Connections,
    c: &mut Collector,
) -> Result<(), IoError> {
    let bad = |detail: String| IoError::Ros {
        path: path.to_path_buf(),
        detail,
    };
    let compression = h.text("compression").unwrap_or_else(|| "none".into());
    let size = u64::from(h.u32("size").unwrap_or(0));
    if size > MAX_CHUNK_BYTES {
        return Err(bad(format!("a chunk declared as {size} bytes")));
    }
    let plain: std::borrow::Cow<'_, [u8]> = match compression.as_str() {
        "none" => data.into(),
        "bz2" => expand(bzip2::read::BzDecoder::new(data), size)
            .map_err(|e| bad(format!("a bz2 chunk that does not decompress ({e})")))?
            .into(),
        "lz4" => expand(lz4_flex::frame::FrameDecoder::new(data), size)
            .map_err(|e| bad(format!("an lz4 chunk that does not decompress ({e})")))?
            .into(),
        other => {
            return Err(bad(format!(
                "a chunk compressed by `{other}`, which ROS 1 does not write"
            )));
        }
    };
    let mut inner: &[u8] = &plain;
    let mut remaining = inner.len() as u64;
    while let Some((hb, db)) = next_record(&mut inner, &mut remaining, path)? {
        let ih = Header::parse(&hb)
            .ok_or_else(|| bad("a malformed record header inside a chunk".into()))?;
        record(path, &ih, &db, conns, c)?;
    }
    Ok(())
}

/// Reads a ROS 1 bag into `c`.
pub(crate) fn read(path: &Path, c: &mut Collector) -> Result<(), IoError> {
    let file = std::fs::File::open(path).map_err(|e| read_error(path, e))?;
    let mut remaining = file.metadata().map_err(|e| read_error(path, e))?.len();
    let mut r = BufReader::with_capacity(1 << 20, file);
    let mut magic = [0u8; super::ROS1_MAGIC.len()];
    r.read_exact(&mut magic).map_err(|e| truncated(path, e))?;
    remaining -= magic.len() as u64;
    let size = remaining + magic.len() as u64;
    let mut conns = Connections::new();
    let mut chunks = 0usize;
    loop {
        let at = size - remaining;
        let (hb, data) = match next_record(&mut r, &mut remaining, path) {
            Ok(Some(rec)) => rec,
            Ok(None) => break,
            // An unclosed bag ends where its recorder stopped, possibly inside a record.
            Err(IoError::Ros { .. }) if c.unclosed => break,
            Err(e) => return Err(e),
        };
        let h = Header::parse(&hb).ok_or_else(|| IoError::Ros {
            path: path.to_path_buf(),
            detail: "a malformed record header".into(),
        })?;
        match h.op() {
            Some(OP_CHUNK) => {
                chunks += 1;
                // A chunk that does not decompress or parse is left out (its length,
                // outside it, still leads to the next): the other chunks are read.
                if let Err(IoError::Ros { detail, .. }) =
                    chunk_records(path, &h, &data, &mut conns, c)
                {
                    c.damaged_chunk(at, detail);
                }
            }
            Some(OP_BAG_HEADER) => {
                if h.get("index_pos")
                    .is_some_and(|v| v.iter().all(|b| *b == 0))
                {
                    // An unclosed bag (its recorder still writing, or stopped): the chunks
                    // written so far are still read.
                    c.unclosed = true;
                }
            }
            _ => record(path, &h, &data, &mut conns, c)?,
        }
    }
    if chunks == 0 && c.is_empty() {
        return Err(IoError::Ros {
            path: path.to_path_buf(),
            detail: "a ROS 1 bag without messages".into(),
        });
    }
    Ok(())
}
