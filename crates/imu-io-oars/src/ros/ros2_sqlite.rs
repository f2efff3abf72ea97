//! ROS 2 bags in the SQLite storage (`.db3`): the table `topics` (`id`, `name`, `type`,
//! `serialization_format`) and `messages` (`topic_id`, `timestamp` in ns, `data` in CDR),
//! read in time order, a row at a time.

use std::path::Path;

use rusqlite::{Connection, OpenFlags};

use super::{Collector, Encoding};
use crate::IoError;

fn open(path: &Path) -> rusqlite::Result<Connection> {
    Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
}

/// Whether an SQLite file has the tables of a ROS 2 bag.
pub(crate) fn is_ros2(path: &Path) -> bool {
    let Ok(c) = open(path) else { return false };
    let count: rusqlite::Result<i64> = c.query_row(
        "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name IN ('topics', 'messages')",
        [],
        |r| r.get(0),
    );
    count.is_ok_and(|n| n == 2)
}

/// Reads a ROS 2 SQLite bag into `c`.
pub(crate) fn read(path: &Path, c: &mut Collector) -> Result<(), IoError> {
    let sql = |e: rusqlite::Error| IoError::Ros {
        path: path.to_path_buf(),
        detail: format!("not a readable ROS 2 bag ({e})"),
    };
    let conn = open(path).map_err(sql)?;
    let mut topics = std::collections::HashMap::new();
    {
        let mut st = conn
            .prepare("SELECT id, name, type, serialization_format FROM topics")
            .map_err(sql)?;
        let rows = st
            .query_map([], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, String>(2)?,
                    r.get::<_, String>(3)?,
                ))
            })
            .map_err(sql)?;
        for row in rows {
            let (id, name, msgtype, format) = row.map_err(sql)?;
            c.topic(&name, &msgtype);
            topics.insert(id, (name, msgtype, format == "cdr"));
        }
    }
    let mut st = conn
        .prepare("SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id")
        .map_err(sql)?;
    let mut rows = st.query([]).map_err(sql)?;
    while let Some(r) = rows.next().map_err(sql)? {
        let id: i64 = r.get(0).map_err(sql)?;
        let t: i64 = r.get(1).map_err(sql)?;
        let data = r.get_ref(2).map_err(sql)?.as_blob().unwrap_or(&[]);
        if let Some((name, msgtype, cdr)) = topics.get(&id) {
            let msgtype = if *cdr { msgtype.as_str() } else { "" };
            c.message(name, msgtype, Encoding::Cdr, t, data);
        }
    }
    Ok(())
}
