//! `qcar run --csv FILE`: the sampled time series of a run as CSV, a row per output sample
//! (the samples the metrics and the MCAP log see), the units in the column names, written as
//! the run goes (bounded memory) into a temporary file renamed over the target when the run
//! ends, also when it was interrupted (the rows up to where it stopped).

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use qcar_core::formats::atomic::AtomicFile;
use qcar_core::formats::files::Files;
use vehicle::{RunEnd, RunInfo, Sample, SampleSink, SinkError};

/// The columns before the damper's states (named by the damper, e.g. `p_a_pa`).
pub const COLUMNS: [&str; 18] = [
    "t_s",
    "distance_m",
    "road_height_m",
    "body_z_m",
    "body_v_m_s",
    "body_a_m_s2",
    "wheel_z_m",
    "wheel_v_m_s",
    "wheel_a_m_s2",
    "suspension_travel_m",
    "damper_stroke_m",
    "damper_velocity_m_s",
    "damper_force_n",
    "spring_force_n",
    "stop_force_n",
    "tyre_force_n",
    "tyre_force_x_n",
    "contact",
];

/// Why the time series could not be written: the sink's error, which the run's error carries
/// ([`SinkError`], with this type).
#[derive(Debug, thiserror::Error)]
pub enum SeriesCsvError {
    /// The file could not be created (or is refused: an input of the command, or not a
    /// regular file), or a row, the header or the final rename could not be written.
    #[error("cannot write the time series {}: {cause}", path.display())]
    Write {
        /// The CSV file.
        path: PathBuf,
        /// The operating system's error.
        cause: std::io::Error,
    },
    /// A sample came after the file was committed (a sink used after its run's end).
    #[error("the time series {} is closed", path.display())]
    Closed {
        /// The CSV file.
        path: PathBuf,
    },
}

/// The atomic file as a writer.
struct Atomic(AtomicFile);

impl Write for Atomic {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.file_mut().write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.file_mut().flush()
    }
}

/// The CSV sink of one run ([`SampleSink`]).
pub struct SeriesCsv {
    out: Option<BufWriter<Atomic>>,
    target: PathBuf,
}

impl SeriesCsv {
    /// A sink writing to `path` (refused if it is an input of the command or exists as
    /// something other than a regular file; its folder must exist).
    pub fn create(files: &Files, path: &Path) -> Result<Self, SeriesCsvError> {
        let file = AtomicFile::create(files, path, ".series.", ".tmp.csv").map_err(|cause| {
            SeriesCsvError::Write {
                path: path.to_path_buf(),
                cause,
            }
        })?;
        Ok(Self {
            out: Some(BufWriter::new(Atomic(file))),
            target: path.to_path_buf(),
        })
    }

    fn error(&self, cause: std::io::Error) -> SinkError {
        SinkError::new(SeriesCsvError::Write {
            path: self.target.clone(),
            cause,
        })
    }

    fn writer(&mut self) -> Result<&mut BufWriter<Atomic>, SinkError> {
        let path = self.target.clone();
        self.out
            .as_mut()
            .ok_or_else(|| SinkError::new(SeriesCsvError::Closed { path }))
    }
}

impl SampleSink for SeriesCsv {
    fn begin(&mut self, info: &RunInfo<'_>) -> Result<(), SinkError> {
        let mut header: Vec<&str> = COLUMNS.to_vec();
        header.extend(info.damper.state_names());
        let line = header.join(",");
        let w = self.writer()?;
        writeln!(w, "{line}").map_err(|e| self.error(e))
    }

    fn push(&mut self, s: &Sample) -> Result<(), SinkError> {
        let w = self.writer()?;
        let r = (|| -> std::io::Result<()> {
            write!(
                w,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                s.t,
                s.distance_m,
                s.road_height_m,
                s.body_z_m,
                s.body_v_m_s,
                s.body_a_m_s2,
                s.wheel_z_m,
                s.wheel_v_m_s,
                s.wheel_a_m_s2,
                s.suspension_travel_m,
                s.damper_stroke_m,
                s.damper_velocity_m_s,
                s.damper_force_n,
                s.spring_force_n,
                s.stop_force_n,
                s.tyre_force_n,
                s.tyre_force_x_n,
                u8::from(s.contact)
            )?;
            for x in &s.damper_states {
                write!(w, ",{x}")?;
            }
            writeln!(w)
        })();
        r.map_err(|e| self.error(e))
    }

    fn finish(&mut self, _end: &RunEnd) -> Result<(), SinkError> {
        let Some(w) = self.out.take() else {
            return Ok(());
        };
        let file = w.into_inner().map_err(|e| self.error(e.into_error()))?;
        file.0.commit().map_err(|e| self.error(e))
    }
}
