//! The histories a collision writes while it runs: the largest remnant's
//! time series ([`remnant_csv`](super::remnant_csv)) and the energy budget
//! ([`CollisionResult::energy_csv`](super::CollisionResult::energy_csv)),
//! one CSV line per sample, appended and flushed as each sample is taken,
//! so that a run killed at any moment leaves them up to its last sample.
//!
//! A resumed run starts them again from its checkpoint: the remnant's
//! series from the samples the checkpoint carries, the energy history from
//! the lines of the file before the checkpoint's time (the checkpoint does
//! not carry it). The lines the killed run wrote after its checkpoint are
//! dropped and written again by the resumed run, so the files end as a
//! straight run's, without a duplicate line.

use super::run::EnergySample;
use crate::prelude::SpedError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Where a collision writes its histories as it runs
/// ([`CollisionParams::history_files`](super::CollisionParams::history_files)).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HistoryFiles {
    /// The remnant's time series (CSV, [`remnant_csv`](super::remnant_csv)'s columns).
    pub remnant: PathBuf,
    /// The energy history (CSV, [`CollisionResult::energy_csv`](super::CollisionResult::energy_csv)'s columns).
    pub energy: PathBuf,
}

/// One CSV file, appended to line by line.
#[derive(Debug)]
pub(crate) struct CsvLog {
    path: PathBuf,
    /// `None` after a failed write: the rest of the run goes on without
    /// the file (the run's end writes the whole history again).
    file: Option<std::fs::File>,
    error: Option<String>,
}

impl CsvLog {
    /// Replace `path` with `text` (atomically: a temporary file renamed
    /// over it), then open it to append.
    pub(crate) fn create(path: &Path, text: &str) -> Result<Self, SpedError> {
        let io = |source| SpedError::Io { path: path.display().to_string(), source };
        crate::core::snapshot::write_atomic(path, |w| w.write_all(text.as_bytes())).map_err(io)?;
        let file = std::fs::OpenOptions::new().append(true).open(path).map_err(io)?;
        Ok(Self { path: path.to_path_buf(), file: Some(file), error: None })
    }

    /// Append `line` (one write: a kill leaves whole lines, or a last line
    /// cut short, which a reader of the file skips).
    pub(crate) fn append(&mut self, line: &str) {
        if let Some(f) = &mut self.file
            && let Err(e) = f.write_all(line.as_bytes()).and_then(|_| f.flush())
        {
            self.error =
                Some(format!("appending to {}: {e}; the rest of the run did not go into it", self.path.display()));
            self.file = None;
        }
    }

    /// The first failed write's message, if one failed.
    pub(crate) fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }
}

/// The samples of the energy history at `path` before `time` (s), for a
/// run resumed at `time` to go on with: empty when the file does not exist
/// or is not an energy history; a line that does not parse (cut short by a
/// kill) ends the samples.
pub(crate) fn energy_before(path: &Path, time: f64) -> Vec<EnergySample> {
    let Ok(text) = std::fs::read_to_string(path) else { return Vec::new() };
    let mut lines = text.lines();
    if lines.next().map(|h| format!("{h}\n")).as_deref() != Some(super::run::ENERGY_CSV_HEADER) {
        return Vec::new();
    }
    lines.map_while(EnergySample::from_csv_line).take_while(|s| s.time < time).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(time: f64) -> EnergySample {
        EnergySample { time, kinetic: 1.5e21, internal: -2.0e19, potential: -3.25e22, viscous: 1e-3, deviatoric: 7.0 }
    }

    /// An energy line reads back to the bits of its sample; a file's
    /// samples before a time are kept, a cut-short last line and a foreign
    /// file give what can be trusted.
    #[test]
    fn energy_lines_read_back_and_stop_at_the_resume_time() {
        let e0 = sample(0.0).total();
        for s in [sample(0.0), sample(123.456_789_012_345), sample(1e-300)] {
            let line = s.csv_line(e0);
            assert!(line.ends_with('\n'));
            assert_eq!(EnergySample::from_csv_line(line.trim_end()), Some(s));
        }
        let dir = std::env::temp_dir().join(format!("sped-history-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("energy.csv");
        let mut log = CsvLog::create(&path, super::super::run::ENERGY_CSV_HEADER).unwrap();
        for t in [0.0, 10.0, 20.0, 30.0] {
            log.append(&sample(t).csv_line(e0));
        }
        assert!(log.error().is_none());
        let times = |v: Vec<EnergySample>| v.iter().map(|s| s.time).collect::<Vec<_>>();
        assert_eq!(times(energy_before(&path, 20.0)), [0.0, 10.0]);
        assert_eq!(times(energy_before(&path, 1e9)), [0.0, 10.0, 20.0, 30.0]);
        // A kill in the middle of a line: the samples before it.
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, &text[..text.len() - 9]).unwrap();
        assert_eq!(times(energy_before(&path, 1e9)), [0.0, 10.0, 20.0]);
        std::fs::write(&path, "time_s,something_else\n0,1\n").unwrap();
        assert!(energy_before(&path, 1e9).is_empty());
        assert!(energy_before(&dir.join("missing.csv"), 1e9).is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
