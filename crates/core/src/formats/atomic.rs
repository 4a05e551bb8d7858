//! Writing result files so that a crash never leaves a half-written file that looks
//! complete: everything goes to a temporary file in the target's folder and is renamed over
//! the target only once it was written in full. [`AtomicFile`] is that temporary file (the
//! plots and the MCAP sink write through it); [`write_atomic`] and the `write_*` helpers
//! use it for CSV, JSON and text.
//!
//! Every output file gets the permissions of a file created the usual way (0666 less the
//! umask on Unix: 0644 under umask 022), so results on a shared volume are readable by the
//! group as any other file. No output may overwrite an input of the run: the readers of
//! input files record them in the command's [`Files`] and [`AtomicFile::create`] refuses a
//! target that is the same file as one of them ([`Files::refuse_input`]).

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use super::files::Files;
use crate::error::{Error, Result};

/// An error if `target` exists and is not a regular file: a symbolic link, a device
/// (`/dev/null`), a FIFO, a socket or a folder. Every output is written to a temporary
/// file that is renamed over its target, which would replace such a file (as root, a
/// device node) instead of writing into it, or through it; so it is refused, naming what
/// is there. A missing target (a new output) is fine.
pub fn refuse_non_regular(target: &Path) -> io::Result<()> {
    let Ok(meta) = std::fs::symlink_metadata(target) else {
        return Ok(());
    };
    let kind = meta.file_type();
    if kind.is_file() {
        return Ok(());
    }
    let what = if kind.is_symlink() {
        match std::fs::read_link(target) {
            Ok(to) => format!("a symbolic link (to {})", to.display()),
            Err(_) => "a symbolic link".to_string(),
        }
    } else if kind.is_dir() {
        "a folder".to_string()
    } else {
        "not a regular file (a device, FIFO or socket)".to_string()
    };
    Err(io::Error::new(
        io::ErrorKind::InvalidInput,
        format!(
            "the output {} is {what}: qcar writes every output to a new regular file that \
             replaces the old one, which would replace this one instead of writing to it; \
             remove it or give another output path",
            target.display()
        ),
    ))
}

/// The start of every temporary file's name ([`AtomicFile::create`]): hidden, and what the
/// stale-file warnings look for.
pub const TMP_PREFIX: &str = ".qcar-tmp.";

/// A temporary file in the folder of its target, renamed over the target by
/// [`AtomicFile::commit`]; dropped without a commit, it is removed and the target is left
/// as it was.
#[derive(Debug)]
pub struct AtomicFile {
    tmp: tempfile::NamedTempFile,
    target: PathBuf,
}

impl AtomicFile {
    /// Creates the temporary file `<prefix>XXXXXX<suffix>` in the folder of `target` (the
    /// current folder for a bare file name), which must exist. The file gets the
    /// permissions of a file created the usual way (0666 less the umask on Unix), and so
    /// does the target after the rename. Refuses a `target` that is an input recorded in
    /// `files` ([`Files::refuse_input`]).
    /// Refuses a `target` that exists and is not a regular file ([`refuse_non_regular`]).
    pub fn create(files: &Files, target: &Path, prefix: &str, suffix: &str) -> io::Result<Self> {
        files.refuse_input(target)?;
        refuse_non_regular(target)?;
        let mut builder = tempfile::Builder::new();
        // one name rule for every temporary file, so that the leftovers of a killed write are
        // found whoever wrote them (`.qcar-tmp.<caller's prefix><random><suffix>`)
        let prefix = format!("{TMP_PREFIX}{}", prefix.trim_start_matches('.'));
        builder.prefix(&prefix).suffix(suffix);
        // tempfile's default is 0600; the mode given here is reduced by the umask
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let tmp = builder.tempfile_in(Self::folder(target))?;
        Ok(Self {
            tmp,
            target: target.to_path_buf(),
        })
    }

    /// The folder of `target`: its parent, or `.` for a bare file name.
    pub fn folder(target: &Path) -> &Path {
        match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        }
    }

    /// The temporary file's path (for writers that open the file by name).
    pub fn path(&self) -> &Path {
        self.tmp.path()
    }

    /// The target, which [`AtomicFile::commit`] renames the file to.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The open temporary file.
    pub fn file(&self) -> &File {
        self.tmp.as_file()
    }

    /// The open temporary file, for writing.
    pub fn file_mut(&mut self) -> &mut File {
        self.tmp.as_file_mut()
    }

    /// Flushes the file to disk and renames it over the target.
    pub fn commit(self) -> io::Result<()> {
        self.tmp.as_file().sync_all()?;
        self.tmp.persist(&self.target).map_err(|e| e.error)?;
        Ok(())
    }
}

/// Writes `path` atomically with the bytes `write` produces (an I/O error of `write`, a CSV
/// or JSON writer's error turned into one by `?`, fails the write and leaves the target as
/// it was).
pub fn write_atomic(
    files: &Files,
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&mut std::fs::File>) -> io::Result<()>,
) -> Result<()> {
    let mut tmp =
        AtomicFile::create(files, path, ".qcar-", ".tmp").map_err(|cause| Error::CreateOutput {
            folder: AtomicFile::folder(path).into(),
            cause,
        })?;
    let write_error = |cause| Error::Write {
        path: path.into(),
        cause,
    };
    {
        let mut w = BufWriter::new(tmp.file_mut());
        write(&mut w).map_err(write_error)?;
        w.flush().map_err(write_error)?;
    }
    tmp.commit().map_err(write_error)?;
    Ok(())
}

/// Writes a CSV file atomically: a header row, then one row per record.
pub fn write_csv<'a>(
    files: &Files,
    path: &Path,
    header: &[&str],
    rows: impl IntoIterator<Item = &'a [f64]>,
) -> Result<()> {
    write_atomic(files, path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        csv.write_record(header)?;
        for row in rows {
            csv.write_record(row.iter().map(|v| format!("{v:e}")))?;
        }
        csv.flush()?;
        Ok(())
    })
}

/// Writes pretty JSON atomically, with a trailing newline.
pub fn write_json(files: &Files, path: &Path, value: &impl serde::Serialize) -> Result<()> {
    write_atomic(files, path, |w| {
        serde_json::to_writer_pretty(&mut *w, value)?;
        writeln!(w)?;
        Ok(())
    })
}

/// Writes text atomically.
pub fn write_text(files: &Files, path: &Path, text: &str) -> Result<()> {
    write_atomic(files, path, |w| w.write_all(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files() -> Files {
        Files::new()
    }

    #[test]
    fn a_failed_write_leaves_neither_target_nor_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("r.csv");
        let e = write_atomic(&files(), &target, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("simulated crash"))
        });
        assert_eq!(
            e.unwrap_err().to_string(),
            format!("cannot write {}: simulated crash", target.display())
        );
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        write_text(&files(), &target, "whole\n").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "whole\n");
    }

    #[cfg(unix)]
    #[test]
    fn every_output_gets_the_usual_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        let dir = tempfile::tempdir().unwrap();
        let plain = dir.path().join("plain");
        std::fs::write(&plain, "").unwrap();
        let csv = dir.path().join("r.csv");
        write_text(&files(), &csv, "x\n").unwrap();
        assert_eq!(mode(&csv), mode(&plain));
        let svg = dir.path().join("f.svg");
        AtomicFile::create(&files(), &svg, ".f.svg.", ".tmp.svg")
            .unwrap()
            .commit()
            .unwrap();
        assert_eq!(mode(&svg), mode(&plain));
        // the usual mode is group- and world-readable unless the umask says otherwise
        assert_ne!(mode(&plain), 0o600, "the test needs a umask other than 077");
    }

    #[test]
    fn an_input_is_never_overwritten_through_any_path() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("scenario.json");
        std::fs::write(&input, "{}").unwrap();
        let files = files();
        files.record_input(&input);
        let other = dir.path().join("sub/../scenario.json");
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        let e = write_text(&files, &other, "overwritten").unwrap_err();
        assert!(
            format!("{e:#}").contains("is an input of this run"),
            "{e:#}"
        );
        assert_eq!(std::fs::read_to_string(&input).unwrap(), "{}");
        write_text(&files, &dir.path().join("out.json"), "{}").unwrap();
    }
}
