//! The log's file, which remembers its first I/O error.

use super::*;

/// A buffered file that remembers its first I/O error: the `foxglove` channels log without
/// returning errors, so [`McapSink`] checks this latch after every sample and at the end.
pub(super) struct LatchedFile {
    pub(super) inner: BufWriter<File>,
    pub(super) error: Arc<OnceLock<String>>,
}

impl LatchedFile {
    fn latch<T>(&self, r: io::Result<T>) -> io::Result<T> {
        if let Err(e) = &r {
            let _ = self.error.set(e.to_string());
        }
        r
    }
}

impl Write for LatchedFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let r = self.inner.write(buf);
        self.latch(r)
    }
    fn flush(&mut self) -> io::Result<()> {
        let r = self.inner.flush();
        self.latch(r)
    }
}

impl Seek for LatchedFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        let r = self.inner.seek(pos);
        self.latch(r)
    }
}
