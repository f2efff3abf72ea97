//! MCAP files (a ROS 2 bag's MCAP storage, or any producer's), read front to back by the
//! `mcap` crate's streaming reader (chunks decompressed one at a time: zstd or lz4). A
//! channel's `message_encoding` says how its messages are serialised: `cdr` (ROS 2) or
//! `ros1`; its schema's name is the message type. A file without its footer (its writer
//! still writing it, or stopped before it finished) gives the messages of its complete
//! records, and says so.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::{Collector, Encoding};
use crate::IoError;

/// No record of an IMU recording is this long: a longer one is a damaged file.
const MAX_RECORD_BYTES: usize = 1 << 30;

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
        LinearReaderOptions::default().with_record_length_limit(MAX_RECORD_BYTES),
    );
    let mut schemas: HashMap<u16, String> = HashMap::new();
    // Channel id: topic, message type, encoding (None: not one imu-calib decodes).
    let mut channels: HashMap<u16, (String, String, Option<Encoding>)> = HashMap::new();
    let (mut bytes, mut records, mut footer) = (0u64, 0u64, false);
    while let Some(event) = reader.next_event() {
        let event = match event {
            Ok(e) => e,
            // A file its writer has not finished (or that was cut short) ends inside a
            // record: what came before it is read, and said so.
            Err(mcap::McapError::UnexpectedEof) if records > 0 => break,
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
                match mcap::parse_record(opcode, data)
                    .map_err(|e| bad(format!("a damaged MCAP record ({e})")))?
                {
                    Record::Schema { header, .. } => {
                        schemas.insert(header.id, header.name);
                    }
                    Record::Channel(ch) => {
                        let msgtype = schemas.get(&ch.schema_id).cloned().unwrap_or_default();
                        let encoding = match ch.message_encoding.as_str() {
                            "cdr" => Some(Encoding::Cdr),
                            "ros1" => Some(Encoding::Ros1),
                            _ => None,
                        };
                        c.topic(&ch.topic, &msgtype);
                        channels.insert(ch.id, (ch.topic, msgtype, encoding));
                    }
                    Record::Message { header, data } => {
                        if let Some((topic, msgtype, encoding)) = channels.get(&header.channel_id) {
                            let t = i64::try_from(header.log_time).unwrap_or(i64::MAX);
                            match encoding {
                                Some(e) => c.message(topic, msgtype, *e, t, &data),
                                // Counted, never decoded (JSON, protobuf, ...).
                                None => c.message(topic, "", Encoding::Cdr, t, &data),
                            }
                        }
                    }
                    Record::Footer(_) => footer = true,
                    _ => {}
                }
            }
        }
    }
    if !footer {
        let name = path.file_name().unwrap_or(path.as_os_str());
        c.without_footer = Some((name.to_string_lossy().into_owned(), bytes));
    }
    Ok(())
}
