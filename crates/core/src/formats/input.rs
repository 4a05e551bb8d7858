//! Reading input files with bounded memory: every file qcar reads (scenario, batch, damper
//! and shard-results JSON, stroke CSV) goes through here. Only regular files are read (a
//! device such as `/dev/zero` or a FIFO would never end, or block), and never more than a
//! documented number of bytes (`docs/reliability.md`, "Input limits").

use std::fs::File;
use std::io::{BufReader, Read, Take};
use std::path::Path;

use crate::error::{Error, Result};

use super::files::Files;

/// Largest JSON input file (scenario, batch, damper, shard results) [bytes]: 64 MiB, some
/// 2 million inline measured-road points; parsed into memory whole (about 10× its size).
pub const MAX_JSON_BYTES: u64 = 64 << 20;

/// Largest CSV input file (a measured stroke) [bytes]: 1 GiB, read as a stream of rows.
pub const MAX_CSV_BYTES: u64 = 1 << 30;

/// Opens `path` for reading after checking that it is a regular file (symbolic links
/// followed) of at most `max_bytes`; the reader stops at `max_bytes` + 1 even if the file
/// grows meanwhile, so a caller that reads to the end can tell. `what` names the file in
/// errors (`"scenario file"`). The file is recorded as an input in `files`
/// ([`Files::record_input`]), which no output may overwrite.
pub fn open(
    files: &Files,
    path: &Path,
    what: &str,
    max_bytes: u64,
) -> Result<BufReader<Take<File>>> {
    // no output of this command may overwrite what it reads
    files.record_input(path);
    open_unregistered(path, what, max_bytes)
}

/// As [`open`], without recording the file as an input: for a file the command itself wrote
/// and replaces as it goes (the checkpoint of `qcar tune`).
fn open_unregistered(path: &Path, what: &str, max_bytes: u64) -> Result<BufReader<Take<File>>> {
    let read_error = |cause| Error::Read {
        what: what.into(),
        path: path.into(),
        cause,
    };
    let meta = std::fs::metadata(path).map_err(read_error)?;
    if !meta.is_file() {
        return Err(Error::NotRegularFile {
            what: what.into(),
            path: path.into(),
        });
    }
    if meta.len() > max_bytes {
        return Err(Error::TooLarge {
            what: what.into(),
            path: path.into(),
            bytes: meta.len(),
            max_bytes,
        });
    }
    let file = File::open(path).map_err(read_error)?;
    Ok(BufReader::new(file.take(max_bytes + 1)))
}

/// Reads a whole text file of at most `max_bytes` (see [`open`]), recorded as an input.
pub fn read_to_string(files: &Files, path: &Path, what: &str, max_bytes: u64) -> Result<String> {
    files.record_input(path);
    read_own_output(path, what, max_bytes)
}

/// Reads a file this command wrote and will replace (a checkpoint), of at most `max_bytes`,
/// with the checks of [`open`] but not recorded as an input.
pub fn read_own_output(path: &Path, what: &str, max_bytes: u64) -> Result<String> {
    let mut text = String::new();
    open_unregistered(path, what, max_bytes)?
        .read_to_string(&mut text)
        .map_err(|cause| Error::ReadText {
            what: what.into(),
            path: path.into(),
            cause,
        })?;
    if text.len() as u64 > max_bytes {
        return Err(Error::GrewWhileRead {
            what: what.into(),
            path: path.into(),
            max_bytes,
        });
    }
    Ok(text)
}

/// Reads a JSON input file (at most [`MAX_JSON_BYTES`]).
pub fn read_json_text(files: &Files, path: &Path, what: &str) -> Result<String> {
    read_to_string(files, path, what, MAX_JSON_BYTES)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_folders_and_large_files_are_refused() {
        let e = read_json_text(&Files::new(), Path::new("/dev/zero"), "damper file").unwrap_err();
        assert!(format!("{e:#}").contains("not a regular file"), "{e:#}");
        let dir = std::env::temp_dir();
        let e = read_json_text(&Files::new(), &dir, "scenario file").unwrap_err();
        assert!(format!("{e:#}").contains("not a regular file"), "{e:#}");
        let path = dir.join(format!("qcar-input-test-{}.json", std::process::id()));
        std::fs::write(&path, "0123456789").unwrap();
        let e = read_to_string(&Files::new(), &path, "scenario file", 4).unwrap_err();
        assert!(
            format!("{e:#}").contains("10 bytes, allowed are at most 4"),
            "{e:#}"
        );
        assert_eq!(
            read_to_string(&Files::new(), &path, "x", 10).unwrap(),
            "0123456789"
        );
        let _ = std::fs::remove_file(&path);
    }
}
