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
    /// Messages kept.
    pub messages: u64,
    /// Log time of the first and the last message kept [ns] (`None` without messages).
    pub span_ns: Option<(u64, u64)>,
    /// Bytes of the input after the last complete record, dropped (the unfinished chunk).
    pub dropped_bytes: u64,
    /// Why reading stopped at damaged data before the end of the input, if it did (a chunk
    /// whose CRC does not match, a record longer than the file or than
    /// [`MAX_RECORD_BYTES`]): nothing after it was recovered. `None` when reading ended at
    /// the end of the file or at the unfinished record of a killed run.
    pub damaged: Option<String>,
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
    use std::collections::HashMap;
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
    // a live run holds an exclusive lock on its partial log (`PartialFile::create`)
    if let Err(std::fs::TryLockError::WouldBlock) = file.try_lock_shared() {
        return Err(Error::StillWritten { path: input.into() });
    }
    let kept = last_complete_record_end(&mut file, meta.len()).map_err(read_error)?;
    io::Seek::rewind(&mut file).map_err(read_error)?;
    // only the complete records are read: the unfinished last one of a killed run (a chunk
    // whose header still holds placeholder lengths) is dropped, not read as damage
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

    let options = mcap::sans_io::LinearReaderOptions::default()
        .with_skip_end_magic(true)
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(MAX_RECORD_BYTES);
    let mut reader = mcap::sans_io::LinearReader::new_with_options(options);
    // ids in the input -> ids in the output
    let mut schemas: HashMap<u16, u16> = HashMap::new();
    let mut channels: HashMap<u16, u16> = HashMap::new();
    let mut messages = 0u64;
    let mut span: Option<(u64, u64)> = None;
    let mut damaged = None;
    while let Some(event) = reader.next_event() {
        let record = match event {
            Ok(mcap::sans_io::LinearReadEvent::ReadRequest(need)) => {
                let buf = reader.insert(need);
                let read = file.read(buf).map_err(read_error)?;
                reader.notify_read(read);
                continue;
            }
            Ok(mcap::sans_io::LinearReadEvent::Record { data, opcode }) => {
                mcap::parse_record(opcode, data)
            }
            Err(e) => Err(e),
        };
        let record = match record {
            Ok(r) => r,
            // the unfinished last record of a killed run
            Err(mcap::McapError::UnexpectedEof) => break,
            Err(e) => {
                damaged = Some(e.to_string());
                break;
            }
        };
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
                    damaged = Some(format!(
                        "channel {} (`{}`) names schema {}, which the file never defined",
                        c.id, c.topic, c.schema_id
                    ));
                    break;
                };
                let id = writer
                    .add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)
                    .map_err(mcap_error)?;
                channels.insert(c.id, id);
            }
            mcap::records::Record::Message { header, data } => {
                let Some(&channel_id) = channels.get(&header.channel_id) else {
                    damaged = Some(format!(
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
                messages += 1;
                span = Some(match span {
                    None => (header.log_time, header.log_time),
                    Some((a, b)) => (a.min(header.log_time), b.max(header.log_time)),
                });
            }
            // indexes, statistics and the summary are written anew; metadata of a run
            // (written at its end) cannot be in a partial file
            _ => {}
        }
    }
    let status = std::collections::BTreeMap::from([
        ("status".to_string(), "recovered".to_string()),
        ("recovered_from".to_string(), input.display().to_string()),
        ("messages".to_string(), messages.to_string()),
        (
            "tool_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
    ]);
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
        dropped_bytes: meta.len() - kept,
        damaged,
    })
}

/// The end [bytes from the start] of the last complete record of an MCAP file of `len`
/// bytes (after the magic), found by reading each record's header and seeking over its
/// body: a record is an opcode byte, a little-endian u64 length and that many bytes.
fn last_complete_record_end(file: &mut File, len: u64) -> io::Result<u64> {
    use std::io::{Read as _, Seek as _, SeekFrom};
    let mut at = mcap::MAGIC.len() as u64;
    loop {
        let mut header = [0u8; 9];
        if at + 9 > len {
            // a finished file ends in the magic again: nothing of it is dropped
            let mut end = [0u8; 8];
            if len - at == 8 {
                file.seek(SeekFrom::Start(at))?;
                file.read_exact(&mut end)?;
                if end[..] == mcap::MAGIC[..] {
                    return Ok(len);
                }
            }
            return Ok(at);
        }
        file.seek(SeekFrom::Start(at))?;
        file.read_exact(&mut header)?;
        let mut body = [0u8; 8];
        body.copy_from_slice(&header[1..]);
        match (at + 9).checked_add(u64::from_le_bytes(body)) {
            Some(end) if end <= len => at = end,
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

    /// An MCAP file of `n` messages in chunks of about 1 kB, as bytes.
    fn small_mcap(n: u64) -> Vec<u8> {
        let mut buf = std::io::Cursor::new(Vec::new());
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .chunk_size(Some(1024))
            .create(&mut buf)
            .unwrap();
        let schema = w.add_schema("s", "jsonschema", b"{}").unwrap();
        let channel = w
            .add_channel(schema, "/x", "json", &Default::default())
            .unwrap();
        for i in 0..n {
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: i as u32,
                log_time: i * 1_000_000,
                publish_time: i * 1_000_000,
            };
            w.write_to_known_channel(&header, format!("{{\"i\": {i:08}}}").as_bytes())
                .unwrap();
        }
        w.finish().unwrap();
        drop(w);
        buf.into_inner()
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
        started.push(0x06);
        started.extend_from_slice(&[0xff; 8]);
        started.extend_from_slice(&[0u8; 40]);
        let input = dir.path().join("started.mcap.partial");
        std::fs::write(&input, &started).unwrap();
        let s = recover(&Files::new(), &input, &dir.path().join("e.mcap")).unwrap();
        assert!(s.damaged.is_none(), "{s:?}");
        assert_eq!((s.messages, s.dropped_bytes), (r.messages, 49));

        // a live log: refused, not called damaged
        let target = dir.path().join("live.mcap");
        let (live, _) = PartialFile::create(&Files::new(), &target).unwrap();
        std::io::Write::write_all(&mut live.file(), &whole[..mid]).unwrap();
        let e = recover(&Files::new(), live.path(), &dir.path().join("f.mcap")).unwrap_err();
        assert!(format!("{e:#}").contains("still being written"), "{e:#}");
        drop(live);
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
