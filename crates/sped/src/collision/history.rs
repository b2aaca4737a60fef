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

use crate::prelude::*;
use crate::rheology::DamageState;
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
    if lines.next().map(|h| format!("{h}\n")).as_deref() != Some(ENERGY_CSV_HEADER) {
        return Vec::new();
    }
    lines.map_while(EnergySample::from_csv_line).take_while(|s| s.time < time).collect()
}

/// Energies of the whole system at one time (J).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct EnergySample {
    /// Time (s).
    pub time: f64,
    /// Σ ½ m v².
    pub kinetic: f64,
    /// Σ m u.
    pub internal: f64,
    /// Gravitational potential energy.
    pub potential: f64,
    /// The internal energy the artificial viscosity has made since the
    /// start (its pair forces' work, summed apart; part of `internal`).
    pub viscous: f64,
    /// The work the deviatoric stress has done on the internal energy since
    /// the start (the elastic energy held and what yielding dissipated;
    /// part of `internal`: the rest of its change, beside `viscous`, is
    /// the pressure's).
    pub deviatoric: f64,
}

impl EnergySample {
    /// Kinetic + internal + potential.
    pub fn total(&self) -> f64 {
        self.kinetic + self.internal + self.potential
    }

    /// This sample's line of [`CollisionResult::energy_csv`](super::CollisionResult::energy_csv) (with its
    /// newline), the total's change taken relative to `e0`.
    pub fn csv_line(&self, e0: f64) -> String {
        // (`{:e}`: the shortest form that reads back to the bits; `{}`
        // writes 1.3e22 J as a 23-digit integer, which numeric readers take
        // for an overflowing int64.)
        format!(
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}\n",
            self.time,
            self.kinetic,
            self.internal,
            self.potential,
            self.total(),
            (self.total() - e0) / e0.abs(),
            self.viscous,
            self.deviatoric
        )
    }

    /// The sample a line of [`CollisionResult::energy_csv`](super::CollisionResult::energy_csv) holds (without
    /// its newline); `None` unless it has the eight numbers.
    pub fn from_csv_line(line: &str) -> Option<Self> {
        let v: Vec<f64> = line.split(',').map(|x| x.parse::<f64>()).collect::<Result<_, _>>().ok()?;
        match v[..] {
            [time, kinetic, internal, potential, _total, _change, viscous, deviatoric] => {
                Some(Self { time, kinetic, internal, potential, viscous, deviatoric })
            }
            _ => None,
        }
    }
}

/// The header line of [`CollisionResult::energy_csv`](super::CollisionResult::energy_csv) (with its newline).
pub const ENERGY_CSV_HEADER: &str =
    "time_s,kinetic_J,internal_J,potential_J,total_J,total_rel_change,viscous_J,deviatoric_J\n";

/// Records the energies on schedule (and appends each to its file, if
/// one is given).
pub(crate) struct EnergyRecorder {
    pub(crate) history: std::sync::Arc<std::sync::Mutex<EnergyHistory>>,
    pub(crate) every: u64,
}

/// The energy samples so far and the file they go to.
#[derive(Debug)]
pub(crate) struct EnergyHistory {
    pub(crate) samples: Vec<EnergySample>,
    pub(crate) log: Option<CsvLog>,
}

impl EnergyRecorder {
    fn record(&mut self, obs: &Observation<'_, DamageState>) -> Result<(), String> {
        let c = obs.info.conserved;
        let sample = EnergySample {
            time: obs.info.time,
            kinetic: c.kinetic_energy,
            internal: c.internal_energy,
            potential: c.potential_energy,
            viscous: obs.info.dissipated,
            deviatoric: obs.info.deviatoric_work,
        };
        let mut h = self.history.lock().map_err(|e| e.to_string())?;
        let h = &mut *h;
        // The end of a run is observed once more at the same step.
        if h.samples.last().is_none_or(|l| l.time < sample.time) {
            h.samples.push(sample);
            if let Some(log) = &mut h.log {
                log.append(&sample.csv_line(h.samples[0].total()));
            }
        }
        Ok(())
    }
}

impl Observer<DamageState> for EnergyRecorder {
    fn name(&self) -> &str {
        "energy history"
    }
    fn observe(&mut self, obs: &Observation<'_, DamageState>) -> Result<(), String> {
        // On the schedule's steps only: the start of a run resumed between
        // them is no sample of the straight run.
        if obs.info.step.is_multiple_of(self.every) { self.record(obs) } else { Ok(()) }
    }
    fn finish(&mut self, obs: &Observation<'_, DamageState>) -> Result<(), String> {
        self.record(obs)
    }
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
        let mut log = CsvLog::create(&path, super::ENERGY_CSV_HEADER).unwrap();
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
