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
use std::io;
use std::path::{Path, PathBuf};

use qcar_core::formats::files::Files;

mod recover;
mod scan;

pub use recover::{Recovered, recover};
pub use scan::{MAX_RECORD_BYTES, MAX_TORN_TAIL_BYTES, Tail};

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

#[cfg(test)]
mod tests {
    use super::scan::*;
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
