//! The files of one command: the inputs it has read, so that none of its outputs overwrites
//! one of them.

use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The input files a command has read (scenario, batch, damper, stroke, study and shard
/// files), shared by its clones. The readers of [`super::input`] record each file they open;
/// every writer of [`super::atomic`] refuses a target that is one of them, through any path
/// or link ([`Files::refuse_input`]). A command creates one and hands it down in its
/// [`crate::Env`]; no library code keeps a process-wide list.
#[derive(Clone, Debug, Default)]
pub struct Files {
    inputs: Arc<Mutex<Vec<PathBuf>>>,
}

impl Files {
    /// A record with no inputs yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records `path` as an input: no output of this record's command may overwrite it.
    pub fn record_input(&self, path: &Path) {
        let mut inputs = self.inputs.lock().unwrap_or_else(|e| e.into_inner());
        if !inputs.iter().any(|p| p == path) {
            inputs.push(path.to_path_buf());
        }
    }

    /// The inputs recorded so far, in the order they were first read.
    pub fn inputs(&self) -> Vec<PathBuf> {
        self.inputs
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// An error if `target` is the same file (by device and inode, so through any path,
    /// link or `..`) as a recorded input.
    pub fn refuse_input(&self, target: &Path) -> io::Result<()> {
        let inputs = self.inputs.lock().unwrap_or_else(|e| e.into_inner());
        for input in inputs.iter() {
            if same_file(input, target) {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    format!(
                        "{} is an input of this run ({}): refusing to overwrite it; give another \
                         output path",
                        target.display(),
                        input.display()
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Whether `a` and `b` name the same existing file: the same device and inode on Unix (so
/// through any path, symbolic or hard link), the same canonical path elsewhere. Only
/// metadata is read (the same-file crate opens both files, which blocks on a FIFO).
fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(a), std::fs::metadata(b)) {
            (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
            // one of them does not exist (a new output): not the same file
            _ => false,
        }
    }
    #[cfg(not(unix))]
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two commands' records are separate; clones of one share it; an input is refused
    /// through another path to it (a hard link), a new file is not.
    #[test]
    fn a_record_refuses_its_own_inputs_through_any_path() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("scenario.json");
        std::fs::write(&input, "{}").unwrap();
        let link = dir.path().join("link.json");
        std::fs::hard_link(&input, &link).unwrap();
        let files = Files::new();
        let clone = files.clone();
        clone.record_input(&input);
        clone.record_input(&input);
        assert_eq!(files.inputs(), std::slice::from_ref(&input));
        let e = files.refuse_input(&link).unwrap_err().to_string();
        assert!(e.contains("is an input of this run"), "{e}");
        files
            .refuse_input(&dir.path().join("metrics.json"))
            .unwrap();
        Files::new().refuse_input(&link).unwrap();
    }
}
