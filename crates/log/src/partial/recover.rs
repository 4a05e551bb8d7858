//! The recovery of a partial log ([`recover`]): its complete records copied into a new,
//! indexed MCAP file, with a note of where and why the run ended.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

use qcar_core::formats::atomic::AtomicFile;
use qcar_core::formats::files::Files;

use super::scan::{MAX_RECORD_BYTES, Tail, op, record_holding, scan_records, strings_overrun};
use crate::error::{Error, Result};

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
