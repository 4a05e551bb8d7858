//! Writing result files so that a crash never leaves a half-written file that looks
//! complete: everything goes to a temporary file in the target's folder and is renamed over
//! the target only once it was written in full. [`AtomicFile`] is that temporary file (the
//! plots and the MCAP sink write through it); [`write_atomic`] and the `write_*` helpers
//! use it for CSV, JSON and text.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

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
    /// current folder for a bare file name), which must exist. The file is readable by its
    /// owner only (0600, as temporary files are), and so is the target after the rename.
    pub fn create(target: &Path, prefix: &str, suffix: &str) -> io::Result<Self> {
        Self::open(target, prefix, suffix, false)
    }

    /// As [`AtomicFile::create`], but the file gets the permissions of a file created the
    /// usual way (0666 less the umask on Unix), as the plots have.
    pub fn create_readable(target: &Path, prefix: &str, suffix: &str) -> io::Result<Self> {
        Self::open(target, prefix, suffix, true)
    }

    fn open(target: &Path, prefix: &str, suffix: &str, readable: bool) -> io::Result<Self> {
        let mut builder = tempfile::Builder::new();
        builder.prefix(prefix).suffix(suffix);
        #[cfg(unix)]
        if readable {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        #[cfg(not(unix))]
        let _ = readable;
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

/// Writes `path` atomically with the bytes `write` produces.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&mut std::fs::File>) -> Result<()>,
) -> Result<()> {
    let mut tmp = AtomicFile::create(path, ".qcar-", ".tmp").with_context(|| {
        format!(
            "cannot create a file in {}",
            AtomicFile::folder(path).display()
        )
    })?;
    {
        let mut w = BufWriter::new(tmp.file_mut());
        write(&mut w).with_context(|| format!("cannot write {}", path.display()))?;
        w.flush()
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    tmp.commit()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// Writes a CSV file atomically: a header row, then one row per record.
pub fn write_csv<'a>(
    path: &Path,
    header: &[&str],
    rows: impl IntoIterator<Item = &'a [f64]>,
) -> Result<()> {
    write_atomic(path, |w| {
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
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value)?;
        writeln!(w)?;
        Ok(())
    })
}

/// Writes text atomically.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    write_atomic(path, |w| Ok(w.write_all(text.as_bytes())?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_neither_target_nor_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("r.csv");
        let e = write_atomic(&target, |w| {
            w.write_all(b"half")?;
            anyhow::bail!("simulated crash")
        });
        assert!(e.is_err());
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        write_text(&target, "whole\n").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "whole\n");
    }

    #[cfg(unix)]
    #[test]
    fn files_are_owner_only_and_readable_ones_get_the_usual_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("r.csv");
        write_text(&csv, "x\n").unwrap();
        assert_eq!(mode(&csv), 0o600);
        let svg = dir.path().join("f.svg");
        AtomicFile::create_readable(&svg, ".f.svg.", ".tmp.svg")
            .unwrap()
            .commit()
            .unwrap();
        let plain = dir.path().join("plain");
        std::fs::write(&plain, "").unwrap();
        assert_eq!(mode(&svg), mode(&plain));
    }
}
