//! Crash-safe MCAP logs: the visible `NAME.mcap.partial` a running log is written to,
//! the scan for the ones earlier crashes left, and their recovery (`qcar recover`).
//!
//! A log is written to `NAME.mcap.partial` next to its target and renamed to `NAME.mcap`
//! when the run finishes (also when it is interrupted by a signal: then it is a complete,
//! indexed file marked `interrupted`). A run killed hard (SIGKILL, the out-of-memory killer,
//! a power cut of the node) leaves the `.partial` file: every chunk it holds but the last,
//! unfinished one is complete, because [`crate::mcap::McapSink`] closes a chunk at least every
//! [`crate::mcap::CHUNK_SIM_S`] of simulated time and every [`crate::mcap::CHUNK_WALL_S`] of
//! wall time and hands it to the operating system. [`recover`] rewrites such a file as a
//! valid, indexed MCAP file up to its last complete chunk.
//!
//! A `.partial` file found when a new run of the same target starts is not overwritten: it
//! is moved aside to `NAME.crashed-N.mcap.partial` (the first free N), and [`stale_files`]
//! lists every such file (and the hidden `.qcar-*.tmp` files of interrupted atomic writes)
//! so that the command line can report them; nothing is deleted silently.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

use qcar_core::formats::atomic::AtomicFile;
use qcar_core::formats::files::Files;

use crate::error::{Error, Result};

/// The suffix of a log being written: `NAME.mcap` is written as `NAME.mcap.partial`.
pub const PARTIAL_SUFFIX: &str = ".partial";

/// The file `target` is written to until it is finished: `target` + [`PARTIAL_SUFFIX`].
pub fn partial_path(target: &Path) -> PathBuf {
    let mut name = target.as_os_str().to_owned();
    name.push(PARTIAL_SUFFIX);
    PathBuf::from(name)
}

/// Where the `n`-th stale partial file of `target` is moved: `NAME.crashed-N.mcap.partial`
/// for a target `NAME.mcap`, `FILE.crashed-N.partial` for any other name.
fn crashed_path(target: &Path, n: u32) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let moved = match name.strip_suffix(".mcap") {
        Some(stem) => format!("{stem}.crashed-{n}.mcap{PARTIAL_SUFFIX}"),
        None => format!("{name}.crashed-{n}{PARTIAL_SUFFIX}"),
    };
    target.with_file_name(moved)
}

/// A log file being written: created as `NAME.mcap.partial`, renamed over `NAME.mcap` by
/// [`PartialFile::commit`]. Dropped without a commit (a run that failed with an error), it
/// removes the partial file; only a process killed before either leaves it behind.
#[derive(Debug)]
pub struct PartialFile {
    file: File,
    partial: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl PartialFile {
    /// Creates `target`'s partial file (its folder must exist). A partial file already there
    /// (left by a killed run) is first moved aside to `NAME.crashed-N.mcap.partial`, whose
    /// path is returned with the new file. Refuses a target that is an input recorded in
    /// `files`.
    pub fn create(files: &Files, target: &Path) -> io::Result<(Self, Option<PathBuf>)> {
        let partial = partial_path(target);
        // an output never overwrites an input, through any path
        files.refuse_input(target)?;
        files.refuse_input(&partial)?;
        qcar_core::formats::atomic::refuse_non_regular(target)?;
        qcar_core::formats::atomic::refuse_non_regular(&partial)?;
        let mut moved = None;
        if partial.exists() {
            // a live writer holds a lock on its partial file: never move that one aside
            let other = File::options().read(true).write(true).open(&partial)?;
            match other.try_lock() {
                Ok(()) => drop(other),
                Err(std::fs::TryLockError::WouldBlock) => {
                    return Err(io::Error::new(
                        io::ErrorKind::ResourceBusy,
                        format!(
                            "another qcar process is writing {} (it holds the file's lock): \
                             two runs cannot write one output; wait for it to finish or give \
                             another output folder",
                            partial.display()
                        ),
                    ));
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(e),
            }
            let free = (1..=u32::MAX)
                .map(|n| crashed_path(target, n))
                .find(|p| !p.exists())
                .ok_or_else(|| io::Error::other("no free name for the stale partial file"))?;
            std::fs::rename(&partial, &free)?;
            moved = Some(free);
        }
        let file = File::options()
            .write(true)
            .read(true)
            .create_new(true)
            .open(&partial)?;
        // held until the file is closed (the run ends or the process dies): tells a second
        // run into the same folder that this log is live, not a crashed run's leftover
        file.try_lock().map_err(|e| match e {
            std::fs::TryLockError::WouldBlock => io::Error::new(
                io::ErrorKind::ResourceBusy,
                format!("another qcar process is writing {}", partial.display()),
            ),
            std::fs::TryLockError::Error(e) => e,
        })?;
        Ok((
            Self {
                file,
                partial,
                target: target.to_path_buf(),
                committed: false,
            },
            moved,
        ))
    }

    /// The open partial file.
    pub fn file(&self) -> &File {
        &self.file
    }

    /// The partial file's path.
    pub fn path(&self) -> &Path {
        &self.partial
    }

    /// Syncs the partial file to disk and renames it over the target.
    pub fn commit(mut self) -> io::Result<()> {
        self.file.sync_all()?;
        std::fs::rename(&self.partial, &self.target)?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for PartialFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

/// Whether a file name is that of a leftover of a killed run: a partial log (`*.partial`) or
/// the hidden temporary file of an atomic write (`.qcar-*.tmp`).
fn is_stale_name(name: &str) -> bool {
    name.ends_with(PARTIAL_SUFFIX)
        || name.starts_with(qcar_core::formats::atomic::TMP_PREFIX)
        // the rule before every temporary file had the one prefix
        || (name.starts_with(".qcar-") && name.ends_with(".tmp"))
}

/// The leftovers of killed runs in `dir` (not recursive), sorted: partial MCAP logs, which
/// [`recover`] can rewrite, and temporary files of atomic writes. A folder that cannot be
/// read has none.
pub fn stale_files(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut found: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .filter(|e| is_stale_name(&e.file_name().to_string_lossy()))
        .map(|e| e.path())
        .collect();
    found.sort();
    found
}

/// What [`recover`] kept of a partial log.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovered {
    /// The file written.
    pub output: PathBuf,
    /// Messages of the run kept (besides them the recovered log ends in a `/log` entry
    /// of `qcar recover`'s saying the run was killed, when the log has qcar's `/log`).
    pub messages: u64,
    /// Log time of the first and the last message kept [ns] (`None` without messages).
    pub span_ns: Option<(u64, u64)>,
    /// Bytes of the input after the last complete record, dropped (the unfinished chunk).
    pub dropped_bytes: u64,
    /// What the dropped bytes were, when nothing was damaged.
    pub tail: Tail,
    /// Why reading stopped at damaged data before the end of the input, if it did (a chunk
    /// whose CRC does not match; a record that cannot be where it is: zeroed or overwritten
    /// bytes, a footer in mid-file, a chunk whose length disagrees with its header, a length
    /// over [`MAX_RECORD_BYTES`]), with the byte where it is: nothing after it was
    /// recovered. `None` when reading ended at the end of the file or at a torn tail
    /// ([`Tail`]).
    pub damaged: Option<String>,
    /// Whether the recovered log ends in `qcar recover`'s `/log` entry saying the run was
    /// killed (a log with qcar's `/log` channel and messages).
    pub noted: bool,
}

/// The default output of [`recover`]: `NAME.mcap` for `NAME.mcap.partial` (and for any
/// other `X.partial`, `X` with `.mcap` added when it lacks it), else `INPUT.recovered.mcap`.
pub fn default_output(input: &Path) -> PathBuf {
    let name = input
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let out = match name.strip_suffix(PARTIAL_SUFFIX) {
        Some(stem) if stem.ends_with(".mcap") => stem.to_string(),
        Some(stem) if !stem.is_empty() => format!("{stem}.mcap"),
        _ => format!("{name}.recovered.mcap"),
    };
    input.with_file_name(out)
}

/// Largest record [bytes] (a chunk, compressed or not, or any other record) that
/// [`recover`] reads: 256 MiB. qcar's chunks hold 0.5 s of log (some 300 kB, at most the
/// writer's 1 MiB); the bound keeps the memory of a recovery bounded whatever the input.
pub const MAX_RECORD_BYTES: usize = 256 << 20;

/// Rewrites the MCAP log `input` that a killed run left (a `.partial` file: no summary, no
/// footer, an unfinished last chunk) as a valid, indexed MCAP file `output` (zstd chunks,
/// summary, statistics and a `qcar` metadata record with `status` `recovered`): every
/// message of every complete chunk, in the order written. Refuses to overwrite an existing
/// `output` or the input itself. The input is streamed (mcap's sans-io `LinearReader`), one
/// chunk in memory at a time, each chunk's CRC checked before any of its messages is kept;
/// a record over [`MAX_RECORD_BYTES`] ends the recovery there.
///
/// Errors: the input is not an MCAP file (no MCAP magic) or cannot be read; the output
/// cannot be written. The input is recorded in `files`.
pub fn recover(files: &Files, input: &Path, output: &Path) -> Result<Recovered> {
    use std::io::Read as _;

    if output.exists() {
        return Err(Error::OutputExists {
            path: output.into(),
        });
    }
    let read_error = |cause| Error::Read {
        path: input.into(),
        cause,
    };
    let (mut file, len) = open_partial(files, input)?;
    let scan = scan_records(&mut file, len).map_err(read_error)?;
    let kept = scan.end;
    io::Seek::rewind(&mut file).map_err(read_error)?;
    // only the complete records are read: the unfinished last one of a killed run (a chunk
    // whose header still holds placeholder lengths) is dropped, not read as damage; damage
    // the walk found ends the reading where it is
    let mut file = file.take(kept);

    let tmp = AtomicFile::create(files, output, ".qcar-", ".mcap.tmp").map_err(|cause| {
        qcar_core::Error::CreateOutput {
            folder: AtomicFile::folder(output).into(),
            cause,
        }
    })?;
    let write_error = |cause| Error::Write {
        path: output.into(),
        cause,
    };
    let mcap_error = |cause| Error::WriteMcap {
        path: output.into(),
        cause,
    };
    let out = tmp.file().try_clone().map_err(write_error)?;
    let mut writer = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .create(BufWriter::new(out))
        .map_err(mcap_error)?;

    let copied = copy_records(&mut file, &mut writer, input, output)?;
    let mut damaged = copied.damaged.or(scan.damage.clone());
    if let Some(why) = copied.reader_damage {
        let mut file = file.into_inner();
        let at = record_holding(&mut file, copied.fed.saturating_sub(1)).map_err(read_error)?;
        damaged = Some(format!("at byte {at} of {len}: {why}"));
    }
    let (messages, span) = (copied.messages, copied.span);
    let what = match &damaged {
        Some(why) => format!("the file is damaged ({why}), nothing after it recovered"),
        None => format!(
            "the last {} bytes dropped: {}",
            len - kept,
            scan.tail.describe()
        ),
    };
    // the kill, last in `/log`, where both viewers show it (they show no metadata)
    // (a finished log, copied as a partial one, was not killed: no note)
    let noted = copied.log_channel.is_some() && span.is_some() && scan.tail != Tail::Finished;
    if let (true, Some(channel_id), Some((_, last))) = (noted, copied.log_channel, span) {
        write_kill_note(&mut writer, output, channel_id, last, messages, &what)?;
    }
    let mut status = std::collections::BTreeMap::from([
        ("status".to_string(), "recovered".to_string()),
        ("recovered_from".to_string(), input.display().to_string()),
        ("messages".to_string(), messages.to_string()),
        (
            "tool_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
    ]);
    match &damaged {
        Some(why) => status.insert("damaged".to_string(), why.clone()),
        None => status.insert(
            "dropped".to_string(),
            format!("{} bytes: {}", len - kept, scan.tail.describe()),
        ),
    };
    writer
        .write_metadata(&mcap::records::Metadata {
            name: "qcar".into(),
            metadata: status,
        })
        .map_err(mcap_error)?;
    writer.finish().map_err(mcap_error)?;
    let mut w = writer.into_inner();
    io::Write::flush(&mut w).map_err(write_error)?;
    drop(w);
    tmp.commit().map_err(write_error)?;
    Ok(Recovered {
        output: output.to_path_buf(),
        messages,
        span_ns: span,
        dropped_bytes: len - kept,
        tail: scan.tail,
        damaged,
        noted,
    })
}

/// Opens the partial log `input` for [`recover`]: a regular file (recorded in `files`) that
/// starts with the MCAP magic and that no live run holds (a run holds an exclusive lock on
/// its partial log, `PartialFile::create`). Returns it with its length [bytes].
fn open_partial(files: &Files, input: &Path) -> Result<(File, u64)> {
    use std::io::Read as _;

    let read_error = |cause| Error::Read {
        path: input.into(),
        cause,
    };
    let meta = std::fs::metadata(input).map_err(read_error)?;
    if !meta.is_file() {
        return Err(Error::NotRegularFile { path: input.into() });
    }
    files.record_input(input);
    let mut file = File::open(input).map_err(read_error)?;
    let mut magic = [0u8; 8];
    let n = file.read(&mut magic).map_err(read_error)?;
    if n < mcap::MAGIC.len() || magic[..] != mcap::MAGIC[..] {
        return Err(Error::NotMcap { path: input.into() });
    }
    if let Err(std::fs::TryLockError::WouldBlock) = file.try_lock_shared() {
        return Err(Error::StillWritten { path: input.into() });
    }
    Ok((file, meta.len()))
}

/// What [`copy_records`] copied, and where it stopped.
struct Copied {
    /// Messages copied.
    messages: u64,
    /// Log time of the first and the last message copied [ns].
    span: Option<(u64, u64)>,
    /// The output's id of qcar's `/log` channel (foxglove.Log), if the input has it.
    log_channel: Option<u16>,
    /// A record that refers to what the file never defined (a channel's schema, a message's
    /// channel): the copy stopped before it.
    damaged: Option<String>,
    /// Why the reader stopped inside the complete records (a CRC, a record MCAP does not
    /// define inside a chunk): the record at byte `fed - 1` holds it.
    reader_damage: Option<String>,
    /// Bytes handed to the reader.
    fed: u64,
}

/// Copies the schemas, channels and messages of the complete records in `file` to
/// `writer`, in the order written, with the ids the writer gives them (mcap's sans-io
/// `LinearReader`: one chunk in memory at a time, each chunk's CRC checked before any of
/// its messages is copied, a record over [`MAX_RECORD_BYTES`] refused). Indexes, statistics
/// and the summary are written anew by the writer; metadata of a run (written at its end)
/// cannot be in a partial file.
fn copy_records(
    file: &mut io::Take<File>,
    writer: &mut mcap::Writer<BufWriter<File>>,
    input: &Path,
    output: &Path,
) -> Result<Copied> {
    use std::collections::HashMap;
    use std::io::Read as _;

    let read_error = |cause| Error::Read {
        path: input.into(),
        cause,
    };
    let mcap_error = |cause| Error::WriteMcap {
        path: output.into(),
        cause,
    };
    let options = mcap::sans_io::LinearReaderOptions::default()
        .with_skip_end_magic(true)
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(MAX_RECORD_BYTES);
    let mut reader = mcap::sans_io::LinearReader::new_with_options(options);
    // ids in the input -> ids in the output
    let mut schemas: HashMap<u16, u16> = HashMap::new();
    let mut channels: HashMap<u16, u16> = HashMap::new();
    let mut copied = Copied {
        messages: 0,
        span: None,
        log_channel: None,
        damaged: None,
        reader_damage: None,
        fed: 0,
    };
    while let Some(event) = reader.next_event() {
        let record = match event {
            Ok(mcap::sans_io::LinearReadEvent::ReadRequest(need)) => {
                let buf = reader.insert(need);
                let read = file.read(buf).map_err(read_error)?;
                reader.notify_read(read);
                copied.fed += read as u64;
                continue;
            }
            // a record MCAP does not define inside a chunk (whose CRC held): damage too
            Ok(mcap::sans_io::LinearReadEvent::Record { opcode, .. })
                if opcode == 0 || (op::LAST < opcode && opcode < op::PRIVATE) =>
            {
                copied.reader_damage = Some(format!(
                    "a record of opcode {opcode:#04x}, which MCAP does not define, inside a \
                     chunk"
                ));
                break;
            }
            // only the records copied are parsed: mcap's parser sizes a string from its
            // length prefix before it reads it, so a record's prefixes are checked against
            // its bytes first (a 31-byte file whose header named a 4 GiB string aborted on
            // the allocation)
            Ok(mcap::sans_io::LinearReadEvent::Record { data, opcode }) => {
                if ![op::SCHEMA, op::CHANNEL, op::MESSAGE].contains(&opcode) {
                    continue;
                }
                if let Some(damage) = strings_overrun(opcode, data) {
                    copied.reader_damage = Some(damage);
                    break;
                }
                mcap::parse_record(opcode, data)
            }
            Err(e) => Err(e),
        };
        let record = match record {
            Ok(r) => r,
            // the reader's input ends at a record boundary (the walk's): running out of it
            // inside a record is damage the walk could not see (a record inside a chunk)
            Err(mcap::McapError::UnexpectedEof) => {
                copied.reader_damage =
                    Some("a record that runs past the complete records (inside a chunk?)".into());
                break;
            }
            Err(e) => {
                copied.reader_damage = Some(e.to_string());
                break;
            }
        };
        // a CRC or other error inside the complete records is reported before the walk's
        // damage, which lies after it
        match record {
            mcap::records::Record::Schema { header, data } => {
                let id = writer
                    .add_schema(&header.name, &header.encoding, &data)
                    .map_err(mcap_error)?;
                schemas.insert(header.id, id);
            }
            mcap::records::Record::Channel(c) => {
                // schema id 0: a channel without a schema
                let schema = match c.schema_id {
                    0 => Some(0),
                    id => schemas.get(&id).copied(),
                };
                let Some(schema) = schema else {
                    copied.damaged = Some(format!(
                        "channel {} (`{}`) names schema {}, which the file never defined",
                        c.id, c.topic, c.schema_id
                    ));
                    break;
                };
                let id = writer
                    .add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)
                    .map_err(mcap_error)?;
                channels.insert(c.id, id);
                if c.topic == "/log" && c.message_encoding == "protobuf" {
                    copied.log_channel = Some(id);
                }
            }
            mcap::records::Record::Message { header, data } => {
                let Some(&channel_id) = channels.get(&header.channel_id) else {
                    copied.damaged = Some(format!(
                        "a message on channel {}, which the file never defined",
                        header.channel_id
                    ));
                    break;
                };
                let header = mcap::records::MessageHeader {
                    channel_id,
                    ..header
                };
                writer
                    .write_to_known_channel(&header, &data)
                    .map_err(mcap_error)?;
                copied.messages += 1;
                copied.span = Some(match copied.span {
                    None => (header.log_time, header.log_time),
                    Some((a, b)) => (a.min(header.log_time), b.max(header.log_time)),
                });
            }
            _ => {}
        }
    }
    Ok(copied)
}

/// Writes `qcar recover`'s `/log` entry (a warning at the last message's time `last` [ns])
/// saying the run was killed after `messages` messages and `what` was dropped.
fn write_kill_note(
    writer: &mut mcap::Writer<BufWriter<File>>,
    output: &Path,
    channel_id: u16,
    last: u64,
    messages: u64,
    what: &str,
) -> Result<()> {
    let entry = foxglove::messages::Log {
        timestamp: Some(foxglove::messages::Timestamp::new(
            (last / 1_000_000_000) as u32,
            (last % 1_000_000_000) as u32,
        )),
        level: foxglove::messages::log::Level::Warning as i32,
        message: crate::summary::recovered_line(last as f64 * 1e-9, messages, what),
        name: "qcar recover".into(),
        file: String::new(),
        line: 0,
    };
    let mut data = Vec::new();
    foxglove::Encode::encode(&entry, &mut data).map_err(|e| Error::WriteMcap {
        path: output.into(),
        cause: mcap::McapError::Io(io::Error::other(e.to_string())),
    })?;
    let header = mcap::records::MessageHeader {
        channel_id,
        sequence: 0,
        log_time: last,
        publish_time: last,
    };
    writer
        .write_to_known_channel(&header, &data)
        .map_err(|cause| Error::WriteMcap {
            path: output.into(),
            cause,
        })
}

/// How the complete records of a partial log end: what [`recover`] found after them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Tail {
    /// The file is a finished MCAP file (a footer and the closing magic): nothing dropped.
    Finished,
    /// The file ends after a complete record: nothing dropped.
    Clean,
    /// A chunk the writer had started and not finished (its length still the writer's
    /// placeholder): a run killed while writing it.
    UnfinishedChunk,
    /// The file ends inside a record (or inside a record's 9-byte header): a run killed
    /// while the operating system was writing it, or a copy cut short.
    CutRecord,
    /// Only zeros follow (a file system that had grown the file and not yet written it when
    /// the machine stopped).
    Zeros,
}

impl Tail {
    /// What the dropped bytes were, for the recover report.
    pub fn describe(&self) -> &'static str {
        match self {
            Tail::Finished | Tail::Clean => "nothing",
            Tail::UnfinishedChunk => "an unfinished chunk: the run was killed writing it",
            Tail::CutRecord => {
                "the file ends inside a record: the run was killed writing it, or the file \
                 was cut short"
            }
            Tail::Zeros => {
                "zeros at the end, and the record they cut if any: the machine stopped before \
                 the file system wrote them"
            }
        }
    }
}

/// The complete records of a log: where they end and what follows them.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Scan {
    /// The end [bytes from the start of the file] of the last complete record.
    end: u64,
    /// What follows `end` when the file holds nothing damaged before its end.
    tail: Tail,
    /// Damage found at `end` (a record that cannot be there): nothing after `end` is read.
    damage: Option<String>,
}

/// Where a Schema or Channel record's length-prefixed strings (and the Channel's metadata
/// map) do not fit in the record's `data`: the damage, or `None`. The Schema's data field is
/// checked by mcap's parser itself; a Message has no prefixed field.
fn strings_overrun(opcode: u8, data: &[u8]) -> Option<String> {
    type Walk = std::result::Result<(), String>;
    let record = if opcode == op::SCHEMA {
        "schema"
    } else {
        "channel"
    };
    let overrun = |what: &str, need: u64, at: usize, end: usize| {
        format!(
            "a {record} record whose {what} needs {need} bytes at byte {at} of its {} (the \
             field ends at byte {end})",
            data.len()
        )
    };
    // a 4-byte length at `at`, within `..end`
    let length = |what: &str, at: usize, end: usize| -> std::result::Result<u64, String> {
        match data.get(at..at + 4) {
            Some(b) if at + 4 <= end => Ok(u64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
            _ => Err(overrun(what, 4, at, end)),
        }
    };
    // a string at `*at` within `..end`: its length and its bytes
    let string = |what: &str, at: &mut usize, end: usize| -> Walk {
        let n = length(what, *at, end)?;
        if n > (end - *at - 4) as u64 {
            return Err(overrun(what, 4 + n, *at, end));
        }
        *at += 4 + n as usize;
        Ok(())
    };
    let end = data.len();
    let walk = || -> Walk {
        if opcode == op::SCHEMA {
            let mut at = 2; // the schema id
            string("name", &mut at, end)?;
            string("encoding", &mut at, end)
        } else if opcode == op::CHANNEL {
            let mut at = 4; // the channel and schema ids
            string("topic", &mut at, end)?;
            string("message encoding", &mut at, end)?;
            let map = length("metadata", at, end)?;
            if map > (end - at - 4) as u64 {
                return Err(overrun("metadata", 4 + map, at, end));
            }
            at += 4;
            let map_end = at + map as usize;
            while at < map_end {
                string("metadata key", &mut at, map_end)?;
                string("metadata value", &mut at, map_end)?;
            }
            Ok(())
        } else {
            Ok(())
        }
    };
    walk().err()
}

/// MCAP's record opcodes (the specification's 0x01 … 0x0F).
mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const LAST: u8 = 0x0f;
    /// Opcodes from here on are private records of other writers (skipped by readers).
    pub const PRIVATE: u8 = 0x80;
}

/// The most bytes a torn tail holds [bytes]: 4 MiB. A killed qcar run leaves one unfinished
/// chunk (the writer closes a chunk at 1 MiB of messages at most, compressed to less), so a
/// record that runs past the end of the file with more than this after its start is a
/// damaged length, not a cut.
pub const MAX_TORN_TAIL_BYTES: u64 = 4 << 20;

/// Fewest zeros at the end of a file [bytes] that are read as a file system's unwritten tail
/// rather than as data that happens to end in zeros.
const MIN_ZERO_TAIL_BYTES: u64 = 64;

/// Walks the records of an MCAP file of `len` bytes (after the magic) by their headers (an
/// opcode byte, a little-endian u64 length, that many bytes), reading only the headers and
/// seeking over the bodies, and tells a torn tail (what a killed run or a cut copy leaves,
/// see [`Tail`]) from damage in the middle: an opcode MCAP does not define (0x00, 0x10 …
/// 0x7F: zeros or overwritten bytes), a header record after the start, a footer that is not
/// the file's last record, a chunk or message index whose length disagrees with the sizes
/// inside it, the writer's placeholder length on a chunk whose header is not the
/// placeholder's, a length over [`MAX_RECORD_BYTES`], and a record that runs past the end
/// of the file more than [`MAX_TORN_TAIL_BYTES`] from it. Zeros from anywhere to the end of
/// the file (at least [`MIN_ZERO_TAIL_BYTES`]) are a torn tail: the records up to the first
/// of them are walked.
fn scan_records(file: &mut File, len: u64) -> io::Result<Scan> {
    let zeros_from = trailing_zeros_start(file, len)?;
    let zero_tail = len - zeros_from >= MIN_ZERO_TAIL_BYTES;
    let end = if zero_tail { zeros_from } else { len };
    let mut scan = walk_records(file, end, len, zeros_from)?;
    if zero_tail && scan.damage.is_none() {
        // a complete record whose own last few bytes are zeros (an index entry of zeros)
        // ends inside the run of zeros: it is kept
        if scan.tail == Tail::CutRecord && scan.end + 9 <= zeros_from {
            use std::io::{Read as _, Seek as _, SeekFrom};
            let mut header = [0u8; 9];
            file.seek(SeekFrom::Start(scan.end))?;
            file.read_exact(&mut header)?;
            let length = u64::from_le_bytes(header[1..].try_into().unwrap());
            if let Some(record_end) = (scan.end + 9).checked_add(length)
                && record_end <= len
                && record_end - zeros_from.min(record_end) < MIN_ZERO_TAIL_BYTES
            {
                scan = walk_records(file, record_end, len, zeros_from)?;
            }
        }
        if scan.damage.is_none() {
            scan.tail = Tail::Zeros;
            // more zeros than a killed run's tail: data the file system lost, or overwritten
            if len - zeros_from > MAX_TORN_TAIL_BYTES {
                scan.damage = Some(format!(
                    "at byte {zeros_from} of {len}: the last {} bytes are zeros, more than a \
                     killed run leaves ({MAX_TORN_TAIL_BYTES} bytes): the file system lost \
                     data, or the file was overwritten",
                    len - zeros_from
                ));
            }
        }
    }
    Ok(scan)
}

/// [`scan_records`] over the first `end` bytes of a file of `len` bytes.
fn walk_records(file: &mut File, end: u64, len: u64, zeros_from: u64) -> io::Result<Scan> {
    let walk = Walk {
        end,
        len,
        zeros_from,
    };
    let mut at = mcap::MAGIC.len() as u64;
    loop {
        if at == end {
            return Ok(walk.torn(at, Tail::Clean));
        }
        if end - at < 9 {
            return Ok(walk.torn(at, Tail::CutRecord));
        }
        let mut header = [0u8; 9];
        read_at(file, at, &mut header)?;
        let record = Header {
            at,
            opcode: header[0],
            length: u64_at(&header, 1),
        };
        if let Some(scan) = walk.check(file, &record)? {
            return Ok(scan);
        }
        at = record.body() + record.length;
    }
}

/// A record's header in the walk of [`walk_records`].
struct Header {
    /// Where the record starts [bytes from the start of the file].
    at: u64,
    /// Its opcode.
    opcode: u8,
    /// The length of its body it declares [bytes].
    length: u64,
}

impl Header {
    /// Where the body starts, after the opcode and the length.
    fn body(&self) -> u64 {
        self.at + 9
    }
}

/// The bounds of the walk of [`walk_records`]: the first `end` bytes of a file of `len`
/// bytes whose trailing zeros start at `zeros_from`.
struct Walk {
    end: u64,
    len: u64,
    zeros_from: u64,
}

impl Walk {
    /// The walk ends at `at` with a torn tail (or none).
    fn torn(&self, at: u64, tail: Tail) -> Scan {
        Scan {
            end: at,
            tail,
            damage: None,
        }
    }

    /// The walk ends at `at`, at damage.
    fn damaged(&self, at: u64, why: String) -> Scan {
        Scan {
            end: at,
            tail: Tail::CutRecord,
            damage: Some(format!("at byte {at} of {}: {why}", self.len)),
        }
    }

    /// A record cut by the end of the data is a torn tail only if it could be the last one
    /// written: no more than a torn tail's bytes from its start to the end.
    fn cut(&self, at: u64, what: &str, length: u64) -> Scan {
        if self.end - at <= MAX_TORN_TAIL_BYTES {
            self.torn(at, Tail::CutRecord)
        } else {
            self.damaged(
                at,
                format!(
                    "{what} that declares {length} bytes, more than the {} left; a torn tail \
                     is at most {MAX_TORN_TAIL_BYTES} bytes, so the length is damaged",
                    self.end - at - 9
                ),
            )
        }
    }

    /// Whether the body of record `r` ends within the data.
    fn fits(&self, r: &Header) -> bool {
        r.body()
            .checked_add(r.length)
            .is_some_and(|e| e <= self.end)
    }

    /// The end of the walk at record `r`, or `None` to go on after it.
    fn check(&self, file: &mut File, r: &Header) -> io::Result<Option<Scan>> {
        let at = r.at;
        if r.opcode == 0 && at >= self.zeros_from {
            // a few zeros after a complete record, to the end: the unwritten tail too
            return Ok(Some(self.torn(at, Tail::Zeros)));
        }
        if r.opcode == 0 || (op::LAST < r.opcode && r.opcode < op::PRIVATE) {
            return Ok(Some(self.damaged(
                at,
                format!(
                    "{:#04x} is not an MCAP record (zeroed or overwritten bytes)",
                    r.opcode
                ),
            )));
        }
        let end = match r.opcode {
            op::HEADER if at != mcap::MAGIC.len() as u64 => {
                Some(self.damaged(at, "a second header record".to_string()))
            }
            op::FOOTER => Some(self.footer(file, r)?),
            op::CHUNK if r.length == u64::MAX => Some(self.placeholder_chunk(file, r)?),
            op::CHUNK => self.chunk(file, r)?,
            op::MESSAGE_INDEX => self.message_index(file, r)?,
            _ => None,
        };
        if end.is_some() {
            return Ok(end);
        }
        if !self.fits(r) {
            if r.length > MAX_RECORD_BYTES as u64 {
                return Ok(Some(self.damaged(
                    at,
                    format!(
                        "a record (opcode {:#04x}) that declares {} bytes, more than the file \
                         holds and than any record qcar reads ({MAX_RECORD_BYTES} bytes)",
                        r.opcode, r.length
                    ),
                )));
            }
            let what = format!("a record (opcode {:#04x})", r.opcode);
            return Ok(Some(self.cut(at, &what, r.length)));
        }
        Ok(None)
    }

    /// A footer (20 bytes) is the last record, followed only by the magic.
    fn footer(&self, file: &mut File, r: &Header) -> io::Result<Scan> {
        let (at, len) = (r.at, self.len);
        let after = r.body() + 20;
        if r.length == 20 && after + 8 == len && self.end == len {
            let mut magic = [0u8; 8];
            read_at(file, after, &mut magic)?;
            if magic[..] == mcap::MAGIC[..] {
                return Ok(self.torn(len, Tail::Finished));
            }
        }
        if self.end - at <= 9 + 20 + 8 && r.length == 20 {
            // the footer or the magic after it cut short: a finish that was killed
            return Ok(self.torn(at, Tail::CutRecord));
        }
        Ok(self.damaged(
            at,
            format!(
                "a footer record {} bytes before the end of the file",
                len - at
            ),
        ))
    }

    /// A chunk with the writer's placeholder length: start and end time 0, uncompressed
    /// size and CRC all ones (what of it the file holds), and the file's last record.
    fn placeholder_chunk(&self, file: &mut File, r: &Header) -> io::Result<Scan> {
        let at = r.at;
        let mut fixed = [0u8; 28];
        let n = (self.end - r.body()).min(28) as usize;
        read_at(file, r.body(), &mut fixed[..n])?;
        let placeholder = [0u8; 16]
            .iter()
            .chain([0xffu8; 12].iter())
            .copied()
            .collect::<Vec<u8>>();
        if fixed[..n] != placeholder[..n] {
            return Ok(self.damaged(
                at,
                "a chunk with the writer's placeholder length whose header is not the \
                 placeholder's (bytes of 0xff over a chunk?)"
                    .to_string(),
            ));
        }
        if self.end - at > MAX_TORN_TAIL_BYTES {
            return Ok(self.damaged(
                at,
                format!(
                    "an unfinished chunk {} bytes before the end: a killed run's unfinished \
                     chunk is its last record, at most {MAX_TORN_TAIL_BYTES} bytes",
                    self.end - at
                ),
            ));
        }
        Ok(self.torn(at, Tail::UnfinishedChunk))
    }

    /// A chunk: start, end time, uncompressed size (3 × u64), CRC (u32), the compression
    /// (u32 length + name), the compressed size (u64), then the records, whose length must
    /// be the chunk's less its header.
    fn chunk(&self, file: &mut File, r: &Header) -> io::Result<Option<Scan>> {
        let (at, body, length) = (r.at, r.body(), r.length);
        let fits = self.fits(r);
        let mut fixed = [0u8; 32];
        if self.end - body < 32 {
            return Ok(Some(self.cut(at, "a chunk", length)));
        }
        read_at(file, body, &mut fixed)?;
        let name_len = u64::from(u32::from_le_bytes(fixed[28..32].try_into().unwrap()));
        if name_len > 64 || (fits && 32 + name_len + 8 > length) {
            return Ok(Some(self.damaged(
                at,
                format!("a chunk whose compression name is {name_len} bytes long"),
            )));
        }
        let size_at = body + 32 + name_len;
        if size_at + 8 > self.end {
            return Ok(Some(self.cut(at, "a chunk", length)));
        }
        let mut size = [0u8; 8];
        read_at(file, size_at, &mut size)?;
        let compressed = u64::from_le_bytes(size);
        if (32 + name_len + 8).checked_add(compressed) != Some(length) {
            return Ok(Some(self.damaged(
                at,
                format!(
                    "a chunk {length} bytes long whose header says {compressed} bytes of \
                     records"
                ),
            )));
        }
        if !fits {
            return Ok(Some(self.cut(at, "a chunk", length)));
        }
        // an uncompressed chunk's records are read from the file as they are: their headers
        // must tile the chunk exactly (a length past the chunk's end made the reader run on
        // into the next records, or into the end of the file)
        if name_len == 0
            && let Some(why) = untiled_records(file, size_at + 8, body + length)?
        {
            return Ok(Some(
                self.damaged(at, format!("an uncompressed chunk {why}")),
            ));
        }
        Ok(None)
    }

    /// A message index: channel id (u16), the entries' byte length (u32), 16 bytes per
    /// entry; checked whenever the file holds them, whether or not the record fits.
    fn message_index(&self, file: &mut File, r: &Header) -> io::Result<Option<Scan>> {
        let (at, body, length) = (r.at, r.body(), r.length);
        if length < 6 {
            return Ok(Some(
                self.damaged(at, format!("a message index {length} bytes long")),
            ));
        }
        if self.end - body >= 6 {
            let mut fixed = [0u8; 6];
            read_at(file, body, &mut fixed)?;
            let entries = u64::from(u32::from_le_bytes(fixed[2..6].try_into().unwrap()));
            if entries + 6 != length || entries % 16 != 0 {
                return Ok(Some(self.damaged(
                    at,
                    format!(
                        "a message index {length} bytes long whose entries take {entries} \
                         bytes"
                    ),
                )));
            }
        }
        if !self.fits(r) {
            return Ok(Some(self.cut(at, "a message index", length)));
        }
        Ok(None)
    }
}

/// Reads `buf.len()` bytes of `file` at `pos`.
fn read_at(file: &mut File, pos: u64, buf: &mut [u8]) -> io::Result<()> {
    use std::io::{Read as _, Seek as _, SeekFrom};
    file.seek(SeekFrom::Start(pos))?;
    file.read_exact(buf)
}

/// The little-endian u64 at byte `i` of `b`.
fn u64_at(b: &[u8], i: usize) -> u64 {
    u64::from_le_bytes(b[i..i + 8].try_into().unwrap())
}

/// Whether the record headers in `[from, to)` of `file` tile it exactly: `None` if they
/// do, else what is wrong. Reads the range at once (a chunk, at most the record bound the
/// walk allows).
fn untiled_records(file: &mut File, from: u64, to: u64) -> io::Result<Option<String>> {
    use std::io::{Read as _, Seek as _, SeekFrom};
    let n = (to - from) as usize;
    if n > MAX_RECORD_BYTES {
        return Ok(Some(format!("of {n} bytes, more than {MAX_RECORD_BYTES}")));
    }
    let mut buf = vec![0u8; n];
    file.seek(SeekFrom::Start(from))?;
    file.read_exact(&mut buf)?;
    let mut at = 0usize;
    while at < n {
        if n - at < 9 {
            return Ok(Some(format!(
                "whose last {} bytes are too few for a record header",
                n - at
            )));
        }
        let length = u64::from_le_bytes(buf[at + 1..at + 9].try_into().unwrap());
        // a chunk holds schemas, channels and messages (and other writers' private records)
        let opcode = buf[at];
        if !matches!(opcode, 0x03..=0x05) && opcode < op::PRIVATE {
            return Ok(Some(format!(
                "that holds a record of opcode {opcode:#04x} at offset {at} (a chunk holds \
                 schemas, channels and messages)"
            )));
        }
        match (at as u64 + 9).checked_add(length) {
            Some(next) if next <= n as u64 => at = next as usize,
            _ => {
                return Ok(Some(format!(
                    "whose record at offset {at} (opcode {:#04x}) declares {length} bytes, past \
                     the chunk's end",
                    buf[at]
                )));
            }
        }
    }
    Ok(None)
}

/// Where the run of zeros that ends the file of `len` bytes starts (`len` when its last byte
/// is not zero), read backwards in blocks.
fn trailing_zeros_start(file: &mut File, len: u64) -> io::Result<u64> {
    use std::io::{Read as _, Seek as _, SeekFrom};
    let floor = mcap::MAGIC.len() as u64;
    let mut start = len;
    let mut block = vec![0u8; 64 << 10];
    while start > floor {
        let n = (start - floor).min(block.len() as u64) as usize;
        file.seek(SeekFrom::Start(start - n as u64))?;
        file.read_exact(&mut block[..n])?;
        match block[..n].iter().rposition(|&b| b != 0) {
            Some(i) => return Ok(start - n as u64 + i as u64 + 1),
            None => start -= n as u64,
        }
    }
    Ok(start)
}

/// The start of the record of the complete records (from the magic on) that holds byte
/// `pos` (the last record's start when `pos` lies beyond them).
fn record_holding(file: &mut File, pos: u64) -> io::Result<u64> {
    use std::io::{Read as _, Seek as _, SeekFrom};
    let mut at = mcap::MAGIC.len() as u64;
    loop {
        let mut header = [0u8; 9];
        file.seek(SeekFrom::Start(at))?;
        if file.read_exact(&mut header).is_err() {
            return Ok(at);
        }
        let length = u64::from_le_bytes(header[1..].try_into().unwrap());
        match (at + 9).checked_add(length) {
            Some(next) if next <= pos => at = next,
            _ => return Ok(at),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_of_partial_crashed_and_recovered_files() {
        let t = Path::new("out/run/bump.mcap");
        assert_eq!(partial_path(t), Path::new("out/run/bump.mcap.partial"));
        assert_eq!(
            crashed_path(t, 2),
            Path::new("out/run/bump.crashed-2.mcap.partial")
        );
        assert_eq!(
            crashed_path(Path::new("log.bin"), 1),
            Path::new("log.bin.crashed-1.partial")
        );
        assert_eq!(
            default_output(Path::new("o/bump.mcap.partial")),
            Path::new("o/bump.mcap")
        );
        assert_eq!(
            default_output(Path::new("o/bump.crashed-1.mcap.partial")),
            Path::new("o/bump.crashed-1.mcap")
        );
        assert_eq!(
            default_output(Path::new("o/x.partial")),
            Path::new("o/x.mcap")
        );
        assert_eq!(
            default_output(Path::new("o/x.bin")),
            Path::new("o/x.bin.recovered.mcap")
        );
    }

    #[test]
    fn a_stale_partial_is_moved_aside_and_listed_and_a_dropped_one_removed() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("a.mcap");
        std::fs::write(partial_path(&target), b"old").unwrap();
        std::fs::write(dir.path().join(".qcar-x.json.tmp"), b"").unwrap();
        let (f, moved) = PartialFile::create(&Files::new(), &target).unwrap();
        let moved = moved.unwrap();
        assert_eq!(moved, dir.path().join("a.crashed-1.mcap.partial"));
        assert_eq!(std::fs::read(&moved).unwrap(), b"old");
        assert_eq!(
            stale_files(dir.path()),
            [
                dir.path().join(".qcar-x.json.tmp"),
                moved.clone(),
                partial_path(&target)
            ]
        );
        drop(f);
        assert!(!partial_path(&target).exists());
        let (f, again) = PartialFile::create(&Files::new(), &target).unwrap();
        assert_eq!(again, None);
        f.commit().unwrap();
        assert!(target.exists());
        assert_eq!(stale_files(dir.path()).len(), 2);
    }

    #[test]
    fn a_live_partial_is_never_moved_aside_and_a_non_regular_output_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("run.mcap");
        let (live, moved) = PartialFile::create(&Files::new(), &target).unwrap();
        assert!(moved.is_none());
        let e = PartialFile::create(&Files::new(), &target).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::ResourceBusy, "{e}");
        assert!(
            e.to_string().contains("another qcar process is writing"),
            "{e}"
        );
        assert!(live.path().exists(), "the live log stays where it is");
        assert!(!crashed_path(&target, 1).exists());
        drop(live);
        #[cfg(unix)]
        {
            let link = dir.path().join("link.mcap");
            std::os::unix::fs::symlink("/dev/null", &link).unwrap();
            let e = PartialFile::create(&Files::new(), &link).unwrap_err();
            assert!(
                e.to_string().contains("is a symbolic link (to /dev/null)"),
                "{e}"
            );
            let e = qcar_core::formats::atomic::write_text(&Files::new(), &link, "x").unwrap_err();
            assert!(format!("{e:#}").contains("is a symbolic link"), "{e:#}");
            assert!(
                std::fs::symlink_metadata(&link)
                    .unwrap()
                    .file_type()
                    .is_symlink()
            );
            let e =
                qcar_core::formats::atomic::write_text(&Files::new(), dir.path(), "x").unwrap_err();
            assert!(format!("{e:#}").contains("is a folder"), "{e:#}");
        }
    }

    use qcar_testkit::small_mcap;

    /// What the writer leaves of a chunk it was killed writing: the chunk opcode, the
    /// placeholder length and header (times 0, sizes and CRC all ones, the compression),
    /// then `data`.
    fn placeholder_chunk(data: &[u8]) -> Vec<u8> {
        let mut b = vec![op::CHUNK];
        b.extend_from_slice(&[0xff; 8]);
        b.extend_from_slice(&[0u8; 16]);
        b.extend_from_slice(&[0xff; 12]);
        b.extend_from_slice(&4u32.to_le_bytes());
        b.extend_from_slice(b"zstd");
        b.extend_from_slice(&[0xff; 8]);
        b.extend_from_slice(data);
        b
    }

    fn recovered_messages(path: &Path) -> usize {
        let bytes = std::fs::read(path).unwrap();
        let mut n = 0;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            m.unwrap();
            n += 1;
        }
        n
    }

    #[test]
    fn recover_keeps_a_whole_log_and_stops_at_damage_without_reading_it_as_a_length() {
        let dir = tempfile::tempdir().unwrap();
        let whole = small_mcap(2000);
        let input = dir.path().join("whole.mcap");
        std::fs::write(&input, &whole).unwrap();
        let r = recover(&Files::new(), &input, &dir.path().join("a.mcap")).unwrap();
        assert_eq!((r.messages, r.dropped_bytes), (2000, 0));
        assert!(r.damaged.is_none());
        assert_eq!(recovered_messages(&dir.path().join("a.mcap")), 2000);

        // a block of zeros in the middle (what a crashed file system leaves): lengths read
        // from it must not be allocated
        let mut zeroed = whole.clone();
        let mid = zeroed.len() / 2;
        zeroed[mid..mid + 4096].fill(0);
        let input = dir.path().join("zeroed.mcap.partial");
        std::fs::write(&input, &zeroed).unwrap();
        let r = recover(&Files::new(), &input, &dir.path().join("b.mcap")).unwrap();
        assert!(r.damaged.is_some(), "{r:?}");
        assert!(r.messages > 100 && r.messages < 2000, "{r:?}");
        assert_eq!(
            recovered_messages(&dir.path().join("b.mcap")),
            r.messages as usize
        );

        // one flipped byte inside a chunk: that chunk's CRC fails, none of it is kept
        let mut flipped = whole.clone();
        flipped[mid] ^= 0xff;
        let input = dir.path().join("flipped.mcap.partial");
        std::fs::write(&input, &flipped).unwrap();
        let r = recover(&Files::new(), &input, &dir.path().join("c.mcap")).unwrap();
        assert!(r.damaged.is_some(), "{r:?}");
        assert!(r.messages < 2000, "{r:?}");

        // cut mid-chunk (a killed run): not damage, the tail is dropped
        let input = dir.path().join("cut.mcap.partial");
        std::fs::write(&input, &whole[..mid]).unwrap();
        let r = recover(&Files::new(), &input, &dir.path().join("d.mcap")).unwrap();
        assert!(r.damaged.is_none(), "{r:?}");
        assert!(r.dropped_bytes > 0 && r.messages > 100, "{r:?}");

        // killed just after starting a chunk: its header holds placeholder lengths
        let mut started = whole[..mid].to_vec();
        started.truncate(mid - r.dropped_bytes as usize);
        started.extend_from_slice(&placeholder_chunk(&[0x28, 0xb5, 0x2f, 0xfd]));
        let input = dir.path().join("started.mcap.partial");
        std::fs::write(&input, &started).unwrap();
        let s = recover(&Files::new(), &input, &dir.path().join("e.mcap")).unwrap();
        assert!(s.damaged.is_none(), "{s:?}");
        assert_eq!((s.messages, s.dropped_bytes), (r.messages, 53 + 4));

        // a live log: refused, not called damaged
        let target = dir.path().join("live.mcap");
        let (live, _) = PartialFile::create(&Files::new(), &target).unwrap();
        std::io::Write::write_all(&mut live.file(), &whole[..mid]).unwrap();
        let e = recover(&Files::new(), live.path(), &dir.path().join("f.mcap")).unwrap_err();
        assert!(format!("{e:#}").contains("still being written"), "{e:#}");
        drop(live);
    }

    /// The offsets and opcodes of the records of an MCAP file (after the magic).
    fn records(bytes: &[u8]) -> Vec<(usize, u8)> {
        let mut at = 8;
        let mut found = Vec::new();
        while at + 9 <= bytes.len() - 8 {
            let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
            found.push((at, bytes[at]));
            at += 9 + len;
        }
        found
    }

    fn recover_bytes(dir: &Path, name: &str, bytes: &[u8]) -> Recovered {
        let input = dir.join(format!("{name}.mcap.partial"));
        std::fs::write(&input, bytes).unwrap();
        let r = recover(&Files::new(), &input, &dir.join(format!("{name}.mcap"))).unwrap();
        assert_eq!(
            recovered_messages(&dir.join(format!("{name}.mcap"))),
            r.messages as usize
        );
        r
    }

    #[test]
    fn damage_in_the_middle_is_told_from_a_torn_tail() {
        let dir = tempfile::tempdir().unwrap();
        let whole = small_mcap(2000);
        let recs = records(&whole);
        let chunks: Vec<usize> = recs
            .iter()
            .filter(|r| r.1 == op::CHUNK)
            .map(|r| r.0)
            .collect();
        assert!(chunks.len() > 20, "{}", chunks.len());
        let boundary = chunks[chunks.len() / 2];
        // the messages of the chunks before `boundary`
        let before = recover_bytes(dir.path(), "before", &whole[..boundary]);
        assert_eq!(
            (before.tail.clone(), before.damaged.clone()),
            (Tail::Clean, None)
        );
        assert!(
            before.messages > 500 && before.messages < 1500,
            "{before:?}"
        );

        // 4 KiB of zeros over a record boundary (the hostile pass's case: it was called the
        // unfinished tail of a killed run and half the log dropped without a warning)
        for start in [boundary - 100, boundary, boundary - 1, boundary - 9] {
            let mut zeroed = whole.clone();
            zeroed[start..start + 4096].fill(0);
            let r = recover_bytes(dir.path(), &format!("zeroed{start}"), &zeroed);
            let why = r
                .damaged
                .clone()
                .unwrap_or_else(|| panic!("{start}: {r:?}"));
            assert!(why.contains("at byte "), "{why}");
            assert!(r.messages <= before.messages, "{r:?}");
            assert!(r.messages + 100 >= before.messages, "{r:?}");
        }
        // a bogus length: huge, a little too long, a little too short
        for (i, bogus) in [0x0123_4567_89ab_cdef_u64, 1 << 40, 0]
            .into_iter()
            .enumerate()
        {
            let mut bad = whole.clone();
            bad[boundary + 1..boundary + 9].copy_from_slice(&bogus.to_le_bytes());
            let r = recover_bytes(dir.path(), &format!("length{i}"), &bad);
            assert!(r.damaged.is_some(), "{bogus}: {r:?}");
            assert_eq!(r.messages, before.messages, "{r:?}");
        }
        let true_len = u64::from_le_bytes(whole[boundary + 1..boundary + 9].try_into().unwrap());
        for (i, bogus) in [true_len + 16, true_len - 16].into_iter().enumerate() {
            let mut bad = whole.clone();
            bad[boundary + 1..boundary + 9].copy_from_slice(&bogus.to_le_bytes());
            let r = recover_bytes(dir.path(), &format!("near{i}"), &bad);
            let why = r
                .damaged
                .clone()
                .unwrap_or_else(|| panic!("{bogus}: {r:?}"));
            assert!(why.contains("chunk"), "{why}");
        }
        // a footer record in mid-file
        let mut footer = whole[..boundary].to_vec();
        footer.push(op::FOOTER);
        footer.extend_from_slice(&20u64.to_le_bytes());
        footer.extend_from_slice(&[0u8; 20]);
        footer.extend_from_slice(&whole[boundary..]);
        let r = recover_bytes(dir.path(), "footer", &footer);
        let why = r.damaged.clone().unwrap_or_else(|| panic!("{r:?}"));
        assert!(why.contains("footer"), "{why}");
        assert_eq!(r.messages, before.messages, "{r:?}");
        // a second header
        let mut header = whole[..boundary].to_vec();
        header.extend_from_slice(&whole[8..recs[1].0]);
        header.extend_from_slice(&whole[boundary..]);
        let r = recover_bytes(dir.path(), "header", &header);
        assert!(r.damaged.is_some(), "{r:?}");

        // torn tails, not damage: zeros to the end of the file (a file system that grew the
        // file and had not written it), a killed run's unfinished chunk
        let mut zeros = whole[..boundary].to_vec();
        zeros.extend_from_slice(&[0u8; 4096]);
        let r = recover_bytes(dir.path(), "zeros", &zeros);
        assert_eq!((r.tail.clone(), r.damaged.clone()), (Tail::Zeros, None));
        assert_eq!((r.messages, r.dropped_bytes), (before.messages, 4096));
        let mut killed = whole[..boundary].to_vec();
        killed.extend_from_slice(&placeholder_chunk(&whole[boundary + 60..boundary + 3000]));
        let r = recover_bytes(dir.path(), "killed", &killed);
        assert_eq!(
            (r.tail.clone(), r.damaged.clone()),
            (Tail::UnfinishedChunk, None)
        );
        assert_eq!(r.messages, before.messages);
        // the second hostile pass: a message index whose length runs past the end (it was
        // called a cut record and 99 % of a log dropped), a chunk length of 0xff bytes mid-file
        // (called the unfinished chunk), a placeholder chunk with more after it than a
        // killed run leaves, and zeros to the end from inside a chunk (called damage)
        let index = recs
            .iter()
            .find(|r| r.1 == op::MESSAGE_INDEX && r.0 > boundary)
            .unwrap()
            .0;
        let mut bad = whole.clone();
        bad[index + 1..index + 9].copy_from_slice(&(whole.len() as u64).to_le_bytes());
        let r = recover_bytes(dir.path(), "index", &bad);
        let why = r.damaged.clone().unwrap_or_else(|| panic!("{r:?}"));
        assert!(
            why.contains("message index") && why.contains(&format!("at byte {index}")),
            "{why}"
        );
        let mut bad = whole.clone();
        bad[boundary + 1..boundary + 9].fill(0xff);
        let r = recover_bytes(dir.path(), "ff", &bad);
        let why = r.damaged.clone().unwrap_or_else(|| panic!("{r:?}"));
        assert!(why.contains("placeholder"), "{why}");
        assert_eq!(r.messages, before.messages);
        let mut bad = whole[..boundary].to_vec();
        bad.extend_from_slice(&placeholder_chunk(&vec![
            0x55;
            (MAX_TORN_TAIL_BYTES + 1) as usize
        ]));
        let r = recover_bytes(dir.path(), "far", &bad);
        let why = r.damaged.clone().unwrap_or_else(|| panic!("{r:?}"));
        assert!(why.contains("unfinished chunk"), "{why}");
        for offset in [1, 40, 300, 700] {
            let mut bad = whole.clone();
            bad[boundary + offset..].fill(0);
            let r = recover_bytes(dir.path(), &format!("zeros{offset}"), &bad);
            assert_eq!(
                (r.tail.clone(), r.damaged.clone()),
                (Tail::Zeros, None),
                "{offset}"
            );
            assert_eq!(r.messages, before.messages, "{offset}");
        }
        // the second hostile pass again: zeros from near the start to the end of a log over
        // 4 MiB were a torn tail (all its messages dropped with no warning); a record of
        // opcode 0 inside a chunk whose CRC holds (0: not checked) was skipped silently
        let mut bad = whole[..boundary].to_vec();
        bad.extend_from_slice(&vec![0u8; (MAX_TORN_TAIL_BYTES + 1) as usize]);
        let r = recover_bytes(dir.path(), "manyzeros", &bad);
        let why = r.damaged.clone().unwrap_or_else(|| panic!("{r:?}"));
        assert!(
            why.contains("are zeros, more than a killed run leaves"),
            "{why}"
        );
        assert_eq!(r.messages, before.messages);
        let mut bad = whole.clone();
        // start, end, uncompressed size, CRC, compression "" (no compression), compressed
        // size: the first inner record's opcode follows
        assert_eq!(&bad[boundary + 9 + 28..boundary + 9 + 32], &[0, 0, 0, 0]);
        bad[boundary + 9 + 24..boundary + 9 + 28].fill(0);
        bad[boundary + 9 + 40] = 0;
        let r = recover_bytes(dir.path(), "inner", &bad);
        let why = r.damaged.clone().unwrap_or_else(|| panic!("{r:?}"));
        assert!(
            why.contains("opcode 0x00") && why.contains("chunk"),
            "{why}"
        );
        assert!(why.contains(&format!("at byte {boundary} of")), "{why}");

        // the review: an inner record whose length runs past its (uncompressed) chunk made
        // the reader run on to the end, and the chunk's messages were lost silently; a few
        // zeros after the last complete record were called damage
        for chunk in [boundary, *chunks.last().unwrap()] {
            let mut bad = whole.clone();
            bad[chunk + 9 + 24..chunk + 9 + 28].fill(0);
            bad[chunk + 9 + 41..chunk + 9 + 49].copy_from_slice(&(16u64 << 20).to_le_bytes());
            let r = recover_bytes(dir.path(), &format!("innerlen{chunk}"), &bad);
            let why = r.damaged.clone().unwrap_or_else(|| panic!("{r:?}"));
            assert!(
                why.contains(&format!("at byte {chunk} of"))
                    && why.contains("past the chunk's end"),
                "{why}"
            );
        }
        let mut few = whole[..boundary].to_vec();
        few.extend_from_slice(&[0u8; 53]);
        let r = recover_bytes(dir.path(), "fewzeros", &few);
        assert_eq!((r.tail.clone(), r.damaged.clone()), (Tail::Zeros, None));
        assert_eq!((r.messages, r.dropped_bytes), (before.messages, 53));

        // the third pass: a footer record inside an (uncompressed) chunk lost one message
        // silently; zeros appended to a killed log are measured from where they start
        let mut bad = whole.clone();
        bad[boundary + 9 + 24..boundary + 9 + 28].fill(0);
        bad[boundary + 9 + 40] = op::FOOTER;
        let r = recover_bytes(dir.path(), "innerfooter", &bad);
        let why = r.damaged.clone().unwrap_or_else(|| panic!("{r:?}"));
        assert!(why.contains("opcode 0x02"), "{why}");
        let mut killed_zeros = killed.clone();
        killed_zeros.extend_from_slice(&vec![0u8; (MAX_TORN_TAIL_BYTES - 100) as usize]);
        let r = recover_bytes(dir.path(), "killedzeros", &killed_zeros);
        assert_eq!((r.tail.clone(), r.damaged.clone()), (Tail::Zeros, None));
        assert_eq!(r.messages, before.messages);

        // damage the reader finds (a chunk's CRC) is placed at the chunk's byte too
        let inside = recs
            .iter()
            .rev()
            .find(|r| r.1 == op::CHUNK && r.0 < boundary + 500)
            .unwrap()
            .0;
        let mut bad = whole.clone();
        bad[inside + 600] ^= 0x20;
        let r = recover_bytes(dir.path(), "crc", &bad);
        let why = r.damaged.clone().unwrap_or_else(|| panic!("{r:?}"));
        assert!(
            why.contains(&format!("at byte {inside} of")) && why.contains("CRC"),
            "{why}"
        );

        // a finished file
        let r = recover_bytes(dir.path(), "finished", &whole);
        assert_eq!(
            (r.tail, r.damaged, r.dropped_bytes),
            (Tail::Finished, None, 0)
        );
    }

    #[test]
    fn a_log_cut_at_any_byte_is_a_torn_tail_never_damage() {
        // every cut of a finished file, from the first chunk to the end: the walk keeps the
        // records before the cut and calls the rest torn; the messages kept only grow
        let dir = tempfile::tempdir().unwrap();
        let whole = small_mcap(300);
        let path = dir.path().join("whole.mcap");
        std::fs::write(&path, &whole).unwrap();
        let mut file = File::open(&path).unwrap();
        let recs = records(&whole);
        let mut last_end = 0;
        for cut in 9..=whole.len() as u64 {
            let scan = scan_records(&mut file, cut).unwrap();
            assert_eq!(scan.damage, None, "cut at {cut}: {scan:?}");
            assert!(
                scan.end <= cut && scan.end >= last_end,
                "cut at {cut}: {scan:?}"
            );
            // the end is a record boundary, or the end of the file
            assert!(
                scan.end == cut || recs.iter().any(|r| r.0 as u64 == scan.end),
                "cut at {cut}: {scan:?}"
            );
            last_end = scan.end;
        }
        assert_eq!(last_end, whole.len() as u64);
        // and recovered: a few cuts, each as many messages as the chunks before it hold
        for cut in [whole.len() / 3, whole.len() / 2 + 7, whole.len() - 9] {
            let r = recover_bytes(dir.path(), &format!("cut{cut}"), &whole[..cut]);
            assert!(r.damaged.is_none(), "{r:?}");
            assert!(r.messages > 0, "{r:?}");
        }
    }

    #[test]
    fn absurd_string_lengths_are_damage_never_an_allocation() {
        let dir = tempfile::tempdir().unwrap();
        let record = |opcode: u8, body: &[u8]| {
            let mut r = vec![opcode];
            r.extend_from_slice(&(body.len() as u64).to_le_bytes());
            r.extend_from_slice(body);
            r
        };
        let huge = 0xffff_fff0_u32.to_le_bytes();
        let file = |records: &[Vec<u8>]| {
            let mut f = b"\x89MCAP0\r\n".to_vec();
            records.iter().for_each(|r| f.extend_from_slice(r));
            f
        };
        // a header naming a 4 GiB profile (31 bytes in all): not copied, so not parsed
        let header = record(0x01, &[&huge[..], b"xxxxxxxxxx"].concat());
        let r = recover_bytes(dir.path(), "header", &file(std::slice::from_ref(&header)));
        assert_eq!((r.messages, r.damaged.as_deref()), (0, None));
        // a schema's name and a channel's topic of 4 GiB: damage, named
        let schema = record(0x03, &[&[1, 0][..], &huge, b"name"].concat());
        let r = recover_bytes(dir.path(), "schema", &file(&[header.clone(), schema]));
        let damage = r.damaged.expect("damage");
        assert!(
            damage.contains("a schema record whose name needs 4294967284 bytes"),
            "{damage}"
        );
        let channel = record(0x04, &[&[1, 0, 0, 0][..], &huge, b"/topic"].concat());
        let r = recover_bytes(dir.path(), "channel", &file(&[header.clone(), channel]));
        let damage = r.damaged.expect("damage");
        assert!(
            damage.contains("a channel record whose topic needs"),
            "{damage}"
        );
        // a channel's metadata entry past its map
        let mut body = vec![1, 0, 0, 0];
        for s in [&b"/t"[..], b"protobuf"] {
            body.extend_from_slice(&(s.len() as u32).to_le_bytes());
            body.extend_from_slice(s);
        }
        body.extend_from_slice(&8u32.to_le_bytes());
        body.extend_from_slice(&huge);
        body.extend_from_slice(b"keyk");
        let r = recover_bytes(dir.path(), "map", &file(&[header, record(0x04, &body)]));
        let damage = r.damaged.expect("damage");
        assert!(damage.contains("whose metadata key needs"), "{damage}");
    }

    #[test]
    fn recover_refuses_what_is_not_an_mcap_file_and_an_existing_output() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("x.mcap.partial");
        std::fs::write(&input, b"not an mcap file").unwrap();
        let e = recover(&Files::new(), &input, &dir.path().join("x.mcap")).unwrap_err();
        assert!(format!("{e:#}").contains("not an MCAP file"), "{e:#}");
        std::fs::write(dir.path().join("y.mcap"), b"").unwrap();
        let e = recover(&Files::new(), &input, &dir.path().join("y.mcap")).unwrap_err();
        assert!(format!("{e:#}").contains("exists"), "{e:#}");
    }
}
