//! The sqlite3 storage of a bag (`rosbag2_storage_sqlite3`, Humble's default, schema versions
//! 2 to 4): opening one database (its `topics`, message counts and, from Jazzy's schema 4 on,
//! `message_definitions`) and its message cursor, in `(timestamp, id)` order one page of rows
//! at a time.

use super::{Catalog, TopicInfo};
use crate::bag::qos::parse_profiles_str;
use crate::bag::{BagError, BagMessage};
use std::collections::{HashMap, VecDeque};
use std::fs::File;
use std::path::{Path, PathBuf};

/// Rows fetched from sqlite3 per query.
const SQLITE_PAGE: i64 = 4096;

/// One open sqlite3 storage file.
pub(super) struct SqliteStorage {
    pub(super) path: PathBuf,
    conn: rusqlite::Connection,
    id_topic: HashMap<i64, usize>,
    /// The decompressed copy of a file-mode database (removed when dropped).
    _decompressed: Option<tempfile::TempPath>,
}

/// Where a read of one database is: the page of rows fetched and the last row's key.
#[derive(Default)]
pub(super) struct SqliteCursor {
    page: VecDeque<BagMessage>,
    after: Option<(i64, i64)>,
    exhausted: bool,
}

impl SqliteStorage {
    /// `path` names the storage file, open as `file`; `decompressed` says `file` is the
    /// decompressed copy of a file-mode one (sqlite3 opens databases by name, so the copy is
    /// written to a named temporary file first). Its topics go into `cat`.
    pub(super) fn open(
        path: &Path,
        mut file: File,
        decompressed: bool,
        cat: &mut Catalog,
    ) -> Result<Self, BagError> {
        let mut copy = None;
        if decompressed {
            let tmp = tempfile::NamedTempFile::new()
                .map_err(|e| BagError::invalid(path, format!("no temporary file ({e})")))?;
            let mut out = tmp.reopen().map_err(|e| BagError::io(path, e))?;
            std::io::copy(&mut file, &mut out).map_err(|e| BagError::io(path, e))?;
            copy = Some(tmp.into_temp_path());
        }
        drop(file);
        let real = copy.as_deref().unwrap_or(path);
        let mut storage = Self::open_db(path, real, cat)?;
        storage._decompressed = copy;
        Ok(storage)
    }

    /// `path` names the storage file, `real` is the database to open (the same, or the
    /// decompressed copy).
    fn open_db(path: &Path, real: &Path, cat: &mut Catalog) -> Result<Self, BagError> {
        use rusqlite::OpenFlags;
        let err = |e: rusqlite::Error| BagError::Sqlite {
            path: path.to_path_buf(),
            message: format!("not a readable rosbag2 sqlite3 database: {e}"),
        };
        let conn = rusqlite::Connection::open_with_flags(
            real,
            OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .map_err(err)?;
        let columns = |table: &str| -> Result<Vec<String>, BagError> {
            let mut st = conn
                .prepare(&format!("PRAGMA table_info({table})"))
                .map_err(err)?;
            let cols = st
                .query_map([], |r| r.get::<_, String>(1))
                .map_err(err)?
                .collect::<Result<Vec<_>, _>>()
                .map_err(err)?;
            Ok(cols)
        };
        let topic_cols = columns("topics")?;
        let message_cols = columns("messages")?;
        for (table, cols, need) in [
            (
                "topics",
                &topic_cols,
                &["id", "name", "type", "serialization_format"][..],
            ),
            (
                "messages",
                &message_cols,
                &["id", "topic_id", "timestamp", "data"][..],
            ),
        ] {
            if cols.is_empty() {
                return Err(BagError::Sqlite {
                    path: path.to_path_buf(),
                    message: format!("no `{table}` table: not a rosbag2 sqlite3 bag"),
                });
            }
            if let Some(c) = need.iter().find(|c| !cols.iter().any(|x| x == *c)) {
                return Err(BagError::Sqlite {
                    path: path.to_path_buf(),
                    message: format!(
                        "table `{table}` has no column `{c}`: not a rosbag2 sqlite3 bag"
                    ),
                });
            }
        }
        let has_qos = topic_cols.iter().any(|c| c == "offered_qos_profiles");
        let has_hash = topic_cols.iter().any(|c| c == "type_description_hash");
        let sql = format!(
            "SELECT id, name, type, serialization_format, {}, {} FROM topics ORDER BY id",
            if has_qos {
                "offered_qos_profiles"
            } else {
                "''"
            },
            if has_hash {
                "type_description_hash"
            } else {
                "''"
            },
        );
        let rows: Vec<(i64, String, String, String, String, String)> = {
            let mut st = conn.prepare(&sql).map_err(err)?;
            let r = st
                .query_map([], |r| {
                    Ok((
                        r.get(0)?,
                        r.get(1)?,
                        r.get(2)?,
                        r.get(3)?,
                        r.get(4)?,
                        r.get(5)?,
                    ))
                })
                .map_err(err)?
                .collect::<Result<Vec<_>, _>>()
                .map_err(err)?;
            r
        };
        let counts: HashMap<i64, u64> = {
            let mut st = conn
                .prepare("SELECT topic_id, COUNT(*) FROM messages GROUP BY topic_id")
                .map_err(err)?;
            let r = st
                .query_map([], |r| {
                    Ok((r.get::<_, i64>(0)?, r.get::<_, i64>(1)? as u64))
                })
                .map_err(err)?
                .collect::<Result<HashMap<_, _>, _>>()
                .map_err(err)?;
            r
        };
        // Jazzy's sqlite3 storage (schema 4) keeps the message definitions.
        let mut defs: HashMap<String, (String, String)> = HashMap::new();
        if !columns("message_definitions")?.is_empty() {
            let mut st = conn
                .prepare("SELECT topic_type, encoding, encoded_message_definition FROM message_definitions")
                .map_err(err)?;
            let r = st
                .query_map([], |r| {
                    Ok((
                        r.get::<_, String>(0)?,
                        r.get::<_, String>(1)?,
                        r.get::<_, String>(2)?,
                    ))
                })
                .map_err(err)?;
            for row in r {
                let (t, e, d) = row.map_err(err)?;
                if !e.is_empty() && !d.is_empty() {
                    defs.insert(t, (e, d));
                }
            }
        }
        let mut id_topic = HashMap::new();
        for (id, name, type_name, format, qos, hash) in rows {
            if format != "cdr" {
                cat.warnings.push(format!(
                    "{}: topic {name} has serialization format `{format}`, not cdr; skipped",
                    path.display()
                ));
                continue;
            }
            let qos =
                match parse_profiles_str(&qos, &format!("offered_qos_profiles of topic {name}")) {
                    Ok(q) => q,
                    Err(e) => {
                        cat.warnings.push(format!("{}: {e}", path.display()));
                        Vec::new()
                    }
                };
            let info = TopicInfo {
                schema: defs.get(&type_name).cloned(),
                name,
                type_name,
                serialization_format: format,
                qos,
                type_hash: hash,
                message_count: counts.get(&id).copied().unwrap_or(0),
            };
            let i = cat.topic_index(info, path);
            id_topic.insert(id, i);
        }
        Ok(SqliteStorage {
            path: path.to_path_buf(),
            conn,
            id_topic,
            _decompressed: None,
        })
    }

    /// Earliest and latest message timestamp, ns (None without messages).
    pub(super) fn time_range_ns(&self) -> Result<Option<(u64, u64)>, BagError> {
        let r: (Option<i64>, Option<i64>) = self
            .conn
            .query_row(
                "SELECT MIN(timestamp), MAX(timestamp) FROM messages",
                [],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .map_err(|e| BagError::Sqlite {
                path: self.path.clone(),
                message: e.to_string(),
            })?;
        Ok(match r {
            (Some(a), Some(b)) => Some((a.max(0) as u64, b.max(0) as u64)),
            _ => None,
        })
    }

    /// The next message at `cursor` (None after the last row).
    pub(super) fn next(&self, cursor: &mut SqliteCursor) -> Result<Option<BagMessage>, BagError> {
        let SqliteCursor {
            page,
            after,
            exhausted,
        } = cursor;
        loop {
            if let Some(m) = page.pop_front() {
                return Ok(Some(m));
            }
            if *exhausted {
                return Ok(None);
            }
            let err = |e: rusqlite::Error| BagError::Sqlite {
                path: self.path.clone(),
                message: format!("reading messages: {e}"),
            };
            let (t0, id0) = after.unwrap_or((i64::MIN, i64::MIN));
            let mut st = self
                .conn
                .prepare_cached(
                    "SELECT id, topic_id, timestamp, data FROM messages \
                     WHERE timestamp > ?1 OR (timestamp = ?1 AND id > ?2) \
                     ORDER BY timestamp, id LIMIT ?3",
                )
                .map_err(err)?;
            let mut rows = st
                .query(rusqlite::params![t0, id0, SQLITE_PAGE])
                .map_err(err)?;
            let mut n = 0;
            while let Some(r) = rows.next().map_err(err)? {
                n += 1;
                let id: i64 = r.get(0).map_err(err)?;
                let topic_id: i64 = r.get(1).map_err(err)?;
                let t: i64 = r.get(2).map_err(err)?;
                *after = Some((t, id));
                let Some(&topic) = self.id_topic.get(&topic_id) else {
                    continue;
                };
                let data: Vec<u8> = r.get(3).map_err(err)?;
                page.push_back(BagMessage {
                    topic,
                    log_time_ns: t.max(0) as u64,
                    publish_time_ns: t.max(0) as u64,
                    data,
                });
            }
            if n < SQLITE_PAGE {
                *exhausted = true;
            }
        }
    }
}
