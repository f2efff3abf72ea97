//! MCAP files (a ROS 2 bag's MCAP storage, or any producer's), read front to back by the
//! `mcap` crate's streaming reader. A channel's `message_encoding` says how its messages are
//! serialised: `cdr` (ROS 2) or `ros1`; its schema's name is the message type. Each chunk
//! (zstd or lz4) is decompressed by a reader of its own, one at a time, so that a chunk that
//! does not decompress or fails its CRC is left out, and said so, while the other chunks are
//! read. A file without its footer (its writer still writing it, or stopped before it
//! finished) gives the messages of its complete records, and says so.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use mcap::McapError;
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::{Collector, Encoding};
use crate::IoError;

/// No record of an IMU recording is this long: a longer one is a damaged file.
const MAX_RECORD_BYTES: usize = 1 << 30;

/// The MCAP opcode of a chunk record.
const OP_CHUNK: u8 = 0x06;

/// What a file's records have declared so far: schema names, and each channel's topic,
/// message type and encoding (`None`: not one imu-calib decodes).
#[derive(Default)]
struct Declared {
    schemas: HashMap<u16, String>,
    channels: HashMap<u16, (String, String, Option<Encoding>)>,
}

impl Declared {
    /// Takes one record (outside a chunk or inside one); true for the footer.
    fn record(&mut self, record: Record<'_>, c: &mut Collector) -> bool {
        match record {
            Record::Schema { header, .. } => {
                self.schemas.insert(header.id, header.name);
            }
            Record::Channel(ch) => {
                let msgtype = self.schemas.get(&ch.schema_id).cloned().unwrap_or_default();
                let encoding = match ch.message_encoding.as_str() {
                    "cdr" => Some(Encoding::Cdr),
                    "ros1" => Some(Encoding::Ros1),
                    _ => None,
                };
                c.topic(&ch.topic, &msgtype);
                self.channels.insert(ch.id, (ch.topic, msgtype, encoding));
            }
            Record::Message { header, data } => {
                if let Some((topic, msgtype, encoding)) = self.channels.get(&header.channel_id) {
                    let t = i64::try_from(header.log_time).unwrap_or(i64::MAX);
                    match encoding {
                        Some(e) => c.message(topic, msgtype, *e, t, &data),
                        // Counted, never decoded (JSON, protobuf, ...).
                        None => c.message(topic, "", Encoding::Cdr, t, &data),
                    }
                }
            }
            Record::Footer(_) => return true,
            _ => {}
        }
        false
    }

    /// Reads the records inside one chunk (`content`: the chunk record's body) with a
    /// reader of its own, its CRC checked before any record is taken (where the writer
    /// wrote one); an error leaves out the chunk.
    fn chunk(&mut self, content: &[u8], c: &mut Collector) -> Result<(), String> {
        let mut reader = LinearReader::new_with_options(
            LinearReaderOptions::default()
                .with_skip_start_magic(true)
                .with_skip_end_magic(true)
                // A damaged chunk gives none of its messages, not those before the damage.
                .with_prevalidate_chunk_crcs(true)
                .with_record_length_limit(MAX_RECORD_BYTES),
        );
        // The chunk record again, as the reader reads it: opcode, length, body.
        let mut head = [OP_CHUNK; 9];
        head[1..].copy_from_slice(&(content.len() as u64).to_le_bytes());
        let mut pos = 0usize;
        while let Some(event) = reader.next_event() {
            match event.map_err(|e| e.to_string())? {
                LinearReadEvent::ReadRequest(need) => {
                    let part: &[u8] = if pos < 9 {
                        &head[pos..]
                    } else {
                        &content[pos - 9..]
                    };
                    let n = need.min(part.len());
                    reader.insert(n).copy_from_slice(&part[..n]);
                    reader.notify_read(n);
                    pos += n;
                }
                LinearReadEvent::Record { opcode, data } => {
                    let record = mcap::parse_record(opcode, data).map_err(|e| e.to_string())?;
                    self.record(record, c);
                }
            }
        }
        Ok(())
    }
}

/// Reads an MCAP file into `c`.
pub(crate) fn read(path: &Path, c: &mut Collector) -> Result<(), IoError> {
    let bad = |detail: String| IoError::Ros {
        path: path.to_path_buf(),
        detail,
    };
    // Unchunked files ask for each record's header and body separately: buffer the file so
    // that a message costs no system call.
    let mut file = std::fs::File::open(path)
        .map(|f| std::io::BufReader::with_capacity(1 << 20, f))
        .map_err(|e| IoError::Unreadable {
            path: path.to_path_buf(),
            source: e,
        })?;
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_record_length_limit(MAX_RECORD_BYTES),
    );
    let mut declared = Declared::default();
    // Where the next top-level record starts (past the 8 bytes of magic), and the bytes read.
    let (mut at, mut bytes, mut records, mut footer) = (8u64, 0u64, 0u64, false);
    while let Some(event) = reader.next_event() {
        let event = match event {
            Ok(e) => e,
            // A file its writer has not finished (or that was cut short) ends inside a
            // record: what came before it is read, and said so.
            Err(McapError::UnexpectedEof) if records > 0 => break,
            Err(e) => return Err(bad(format!("not a readable MCAP file ({e})"))),
        };
        match event {
            LinearReadEvent::ReadRequest(need) => {
                let n = file
                    .read(reader.insert(need))
                    .map_err(|e| IoError::Unreadable {
                        path: path.to_path_buf(),
                        source: e,
                    })?;
                reader.notify_read(n);
                bytes += n as u64;
            }
            LinearReadEvent::Record { opcode, data } => {
                records += 1;
                let offset = at;
                at += 9 + data.len() as u64;
                if opcode == OP_CHUNK {
                    if let Err(detail) = declared.chunk(data, c) {
                        c.damaged_chunk(
                            offset,
                            format!("an MCAP chunk that does not read ({detail})"),
                        );
                    }
                    continue;
                }
                let record = mcap::parse_record(opcode, data)
                    .map_err(|e| bad(format!("a damaged MCAP record ({e})")))?;
                footer |= declared.record(record, c);
            }
        }
    }
    if !footer {
        let name = path.file_name().unwrap_or(path.as_os_str());
        c.without_footer = Some((name.to_string_lossy().into_owned(), bytes));
    }
    Ok(())
}
