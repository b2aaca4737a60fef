//! Observers: code called every N steps or every Δt of simulated time, and
//! the observers that write snapshot series ([`Snapshots`], and with the
//! feature `hdf5` `Hdf5Snapshots`) with the files of [`sped_io`]; and the
//! checkpoint policy of [`crate::Simulation::checkpoint_every`].

use sped_integrators::Criterion;
use sped_io::snapshot::{FieldSet, Format, SnapshotOptions, write_pvd, write_snapshot, xml_attr};
use sped_rheology::RheologyState;
use sped_sph::diagnostics::Conserved;
use sped_sph::particles::Particles;
use std::path::PathBuf;

/// What an observer is told about the step just finished.
#[derive(Copy, Clone, Debug)]
pub struct StepInfo {
    /// Simulated time after the step.
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Length of the last step.
    pub dt: f64,
    /// What limited it.
    pub criterion: Criterion,
    /// Conserved totals at this time (filled for observers; zero in the
    /// per-step stop condition of [`crate::Simulation::run`]).
    pub conserved: Conserved,
    /// Conserved totals at the start of the run.
    pub initial: Conserved,
    /// End time of the run, when it has one.
    pub end_time: Option<f64>,
    /// The internal energy metered terms (the artificial viscosity as
    /// `Metered`) have made since the start (J; zero without one, and in
    /// the per-step stop condition).
    pub dissipated: f64,
    /// The work the deviatoric stress has done on the internal energy since
    /// the start (J; zero without deviatoric stress, and in the per-step
    /// stop condition).
    pub deviatoric_work: f64,
}

/// The state an observer sees.
#[derive(Copy, Clone, Debug)]
pub struct Observation<'a, S> {
    /// Step information.
    pub info: StepInfo,
    /// All particles (derived pressure and sound speed are current).
    pub particles: &'a Particles<S>,
    /// Material names, by index.
    pub materials: &'a [String],
}

/// Something run at the edges of the step loop (progress, snapshots,
/// checks). Trait objects are fine here: observers run rarely.
pub trait Observer<S>: Send {
    /// Name for error messages.
    fn name(&self) -> &str;
    /// Called on schedule. An error stops the run.
    fn observe(&mut self, obs: &Observation<'_, S>) -> Result<(), String>;
    /// Called once when the run ends.
    fn finish(&mut self, _obs: &Observation<'_, S>) -> Result<(), String> {
        Ok(())
    }
}

/// When an observer runs.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Schedule {
    /// Every `n` steps (and at the start and end of the run).
    Steps(u64),
    /// Every `dt` of simulated time (the first step that crosses each
    /// multiple; and at the start and end).
    Time(f64),
}

impl Schedule {
    pub(crate) fn due(&self, step: u64, t_before: f64, t_after: f64) -> bool {
        match *self {
            Schedule::Steps(n) => n > 0 && step.is_multiple_of(n),
            Schedule::Time(dt) => dt > 0.0 && (t_after / dt).floor() > (t_before / dt).floor(),
        }
    }
}

/// A progress bar over simulated time (indicatif), with an ETA; where
/// stderr is not a terminal (a batch job's log), one line per
/// [`Progress::BATCH_INTERVAL`] of wall time instead.
pub struct Progress {
    bar: indicatif::ProgressBar,
    end: f64,
    steps: Option<u64>,
    /// A run that may go on past `end`: up to this time, and what it waits
    /// for there ([`Progress::past_end`]).
    beyond: Option<(f64, String)>,
    /// Lines for a batch log (stderr not a terminal).
    batch: Option<BatchLog>,
}

/// The lines of a batch log: one at the first observation, then one every
/// `interval` of wall time, and one at the end.
#[derive(Debug)]
struct BatchLog {
    label: String,
    start: std::time::Instant,
    interval: std::time::Duration,
    /// The last line's wall time (`None` before the first).
    last: std::cell::Cell<Option<std::time::Instant>>,
    /// The last observation: time, step, fraction done.
    seen: std::cell::Cell<(f64, u64, f64)>,
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Progress").field("end", &self.end).finish()
    }
}

impl Progress {
    /// A bar for a run to simulated time `end`, labelled `label`. Hidden when
    /// `SPED_QUIET` is set. When stderr is not a terminal (a batch job's
    /// log), lines instead: at the first observation, then every
    /// [`Progress::BATCH_INTERVAL`] of wall time (`SPED_PROGRESS_SECONDS`
    /// sets another; [`Progress::batch_interval`] too), and at the end.
    pub fn new(label: &str, end: f64) -> Self {
        use std::io::IsTerminal;
        let quiet = std::env::var_os("SPED_QUIET").is_some();
        let bar = if quiet { indicatif::ProgressBar::hidden() } else { indicatif::ProgressBar::new(1000) };
        let interval = std::env::var("SPED_PROGRESS_SECONDS")
            .ok()
            .and_then(|s| s.trim().parse::<f64>().ok())
            .and_then(|s| std::time::Duration::try_from_secs_f64(s).ok())
            .unwrap_or(Self::BATCH_INTERVAL);
        let batch = (!quiet && !std::io::stderr().is_terminal()).then(|| BatchLog {
            label: label.to_string(),
            start: std::time::Instant::now(),
            interval,
            last: std::cell::Cell::new(None),
            seen: std::cell::Cell::new((0.0, 0, 0.0)),
        });
        bar.set_style(
            indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {percent:>3}% {msg} eta {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(label.to_string());
        Self { bar, end, steps: None, beyond: None, batch }
    }

    /// A run that may go on past its end time, up to `limit`, while it
    /// waits for `reason` (e.g. "a satellite to land"): past the end time
    /// the bar runs to `limit` and its message says what the run waits for,
    /// instead of standing at 100 %.
    pub fn past_end(mut self, limit: f64, reason: &str) -> Self {
        if limit > self.end {
            self.beyond = Some((limit, reason.to_string()));
        }
        self
    }

    /// Wall time between two lines of a batch log (unless
    /// `SPED_PROGRESS_SECONDS` says otherwise).
    pub const BATCH_INTERVAL: std::time::Duration = std::time::Duration::from_secs(30);

    /// Another interval between the lines of a batch log.
    pub fn batch_interval(mut self, interval: std::time::Duration) -> Self {
        if let Some(b) = &mut self.batch {
            b.interval = interval;
        }
        self
    }

    /// A bar for a run of `steps` steps (counted from the first observed).
    pub fn steps(label: &str, steps: u64) -> Self {
        Self { steps: Some(steps), ..Self::new(label, 0.0) }
    }

    /// Shows time `time` and step `step` (for drivers other than
    /// [`crate::Simulation`], which calls it through [`Observer`]).
    pub fn update(&self, time: f64, step: u64, dt: f64, criterion: &str) {
        let (frac, waiting) = (self.fraction(time, step), self.waiting(time));
        self.bar.set_position((frac * 1000.0) as u64);
        self.bar.set_message(format!("t={time:.3e} step {step} dt={dt:.2e} ({criterion}){waiting}"));
        if let Some(b) = &self.batch {
            b.seen.set((time, step, frac));
            let now = std::time::Instant::now();
            if b.last.get().is_none_or(|last| now.duration_since(last) >= b.interval) {
                b.last.set(Some(now));
                let elapsed = now.duration_since(b.start).as_secs_f64();
                let eta = if frac > 0.0 { format!("{:.0} s", elapsed * (1.0 - frac) / frac) } else { "?".into() };
                eprintln!(
                    "{}: {:5.1} % t={time:.4e} s step {step} dt={dt:.3e} s ({criterion}) wall {elapsed:.0} s eta {eta}{waiting}",
                    b.label,
                    100.0 * frac
                );
            }
        }
    }

    /// The fraction done at `time`, step `step`: of the steps, else of the
    /// end time, past it (a run that may go on) of the limit.
    fn fraction(&self, time: f64, step: u64) -> f64 {
        match (self.steps, self.past(time)) {
            (Some(n), _) if n > 0 => (step as f64 / n as f64).clamp(0.0, 1.0),
            (_, Some((limit, _))) => (time / limit).clamp(0.0, 1.0),
            _ if self.end > 0.0 => (time / self.end).clamp(0.0, 1.0),
            _ => 0.0,
        }
    }

    /// The limit and reason of a run past its end time that may go on.
    fn past(&self, time: f64) -> Option<&(f64, String)> {
        self.beyond.as_ref().filter(|_| self.steps.is_none() && time > self.end)
    }

    /// What the message adds past the end time (empty before it).
    fn waiting(&self, time: f64) -> String {
        self.past(time).map_or(String::new(), |(limit, reason)| {
            format!(" past the end time {:.4e} s, waiting for {reason} (up to {limit:.4e} s)", self.end)
        })
    }

    /// Removes the bar; in a batch log, the closing line.
    pub fn clear(&self) {
        self.bar.finish_and_clear();
        if let Some(b) = &self.batch
            && b.last.get().is_some()
        {
            let (time, step, frac) = b.seen.get();
            let elapsed = b.start.elapsed().as_secs_f64();
            eprintln!("{}: done, {:5.1} % t={time:.4e} s step {step} wall {elapsed:.0} s", b.label, 100.0 * frac);
            b.last.set(None);
        }
    }
}

impl<S> Observer<S> for Progress {
    fn name(&self) -> &str {
        "progress"
    }
    fn observe(&mut self, obs: &Observation<'_, S>) -> Result<(), String> {
        self.update(obs.info.time, obs.info.step, obs.info.dt, &obs.info.criterion.to_string());
        Ok(())
    }
    fn finish(&mut self, _obs: &Observation<'_, S>) -> Result<(), String> {
        self.clear();
        Ok(())
    }
}

/// Output formats of [`Snapshots`].
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Formats {
    /// Write CSV.
    pub csv: bool,
    /// Write VTU.
    pub vtu: bool,
}

/// An observer that writes numbered snapshots `PREFIX_NNNNN.{csv,vtu}`.
///
/// ```
/// use sped_core::snapshot::{Format, SnapshotOptions, write_snapshot};
/// use sped_core::{FieldSet, Formats, Observer, Particles, ParticleInit, Snapshots, SnapshotTable};
/// use sped_math::DVec3;
/// let dir = std::env::temp_dir().join(format!("sped-doc-snapshots-{}", std::process::id()));
/// let mut particles: Particles<()> = Particles::new();
/// particles.push(ParticleInit::new(DVec3::new(1.0, 2.0, 3.0), 1.0, 1000.0, 0.1, 0));
/// let density = FieldSet::only::<()>(&["density"])?;
/// let options = SnapshotOptions { fields: Some(&density), ..Default::default() };
/// write_snapshot(&dir.join("a.csv"), Format::Csv, &particles, 0.5, &options)?;
/// let table = SnapshotTable::read_csv(&dir.join("a.csv"))?;
/// assert_eq!((table.time, table.column("density").unwrap()), (Some(0.5), &[1000.0][..]));
/// // As an observer: `sim.observe(Schedule::Time(dt), Snapshots::new(&dir, "run", Formats { csv: false, vtu: true }))`.
/// let snapshots = Snapshots::new(&dir, "run", Formats { csv: false, vtu: true });
/// assert_eq!(<Snapshots as Observer<()>>::name(&snapshots), "snapshots");
/// std::fs::remove_dir_all(&dir)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct Snapshots {
    dir: PathBuf,
    prefix: String,
    formats: Formats,
    count: usize,
    written: Vec<PathBuf>,
    series: Vec<(f64, String)>,
    fields: FieldSet,
    gate: FrameGate,
}

impl Snapshots {
    /// Snapshots into `dir` with file prefix `prefix`. With VTU on, a
    /// `<prefix>.pvd` time-series index beside them is rewritten (atomically)
    /// after every snapshot, so ParaView opens the run as one animation.
    pub fn new(dir: impl Into<PathBuf>, prefix: impl Into<String>, formats: Formats) -> Self {
        Self {
            dir: dir.into(),
            prefix: prefix.into(),
            formats,
            count: 0,
            written: Vec::new(),
            series: Vec::new(),
            fields: FieldSet::all(),
            gate: FrameGate::default(),
        }
    }

    /// Write only these fields (see [`FieldSet::only`]).
    pub fn with_fields(mut self, fields: FieldSet) -> Self {
        self.fields = fields;
        self
    }

    /// Continue the series of an earlier run that is being resumed at
    /// simulated time `time`: the entries of the existing `.pvd` index
    /// before `time` are kept (those at or after it came after the
    /// checkpoint and will be written again), and numbering goes on after
    /// them; the resumed run's first observation, at `time` itself, is not
    /// written (the uninterrupted run had no frame there). Without an index
    /// the series starts afresh.
    pub fn continue_series(mut self, time: f64) -> Self {
        self.gate.skip_time = Some(time);
        let Ok(text) = std::fs::read_to_string(self.pvd_path()) else { return self };
        for line in text.lines() {
            if let (Some(t), Some(file)) = (xml_attr(line, "timestep"), xml_attr(line, "file"))
                && let Ok(t) = t.parse::<f64>()
                && t < time
            {
                self.series.push((t, file));
            }
        }
        self.count = self.series.len();
        self
    }

    /// Path of the `.pvd` index.
    pub fn pvd_path(&self) -> PathBuf {
        self.dir.join(format!("{}.pvd", self.prefix))
    }

    /// Paths written so far.
    pub fn written(&self) -> &[PathBuf] {
        &self.written
    }
}

impl<S: RheologyState> Observer<S> for Snapshots {
    fn name(&self) -> &str {
        "snapshots"
    }
    fn observe(&mut self, obs: &Observation<'_, S>) -> Result<(), String> {
        if !self.gate.admit(obs.info.step, obs.info.time) {
            return Ok(());
        }
        let base = self.dir.join(format!("{}_{:05}", self.prefix, self.count));
        self.count += 1;
        let t = obs.info.time;
        if self.formats.csv {
            let p = base.with_extension("csv");
            let options = SnapshotOptions { fields: Some(&self.fields), extra: &[] };
            write_snapshot(&p, Format::Csv, obs.particles, t, &options).map_err(|e| format!("{}: {e}", p.display()))?;
            self.written.push(sped_io::snapshot::metadata_path(&p));
            self.written.push(p);
        }
        if self.formats.vtu {
            let p = base.with_extension("vtu");
            let options = SnapshotOptions { fields: Some(&self.fields), extra: &[] };
            write_snapshot(&p, Format::Vtu, obs.particles, t, &options).map_err(|e| format!("{}: {e}", p.display()))?;
            let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            self.written.push(p);
            self.series.push((t, name));
            let pvd = self.pvd_path();
            write_pvd(&pvd, &self.series).map_err(|e| format!("{}: {e}", pvd.display()))?;
        }
        Ok(())
    }
}

/// Which observations a snapshot series writes: one frame per step (the
/// schedule and the end of a run can both ask for the last step), and not
/// the first observation of a resumed run, at its resume time (the
/// uninterrupted run had no frame there).
#[derive(Clone, Debug, Default)]
pub(crate) struct FrameGate {
    last_step: Option<u64>,
    pub(crate) skip_time: Option<f64>,
}

impl FrameGate {
    /// True when the frame of `step` at `time` is to be written.
    pub(crate) fn admit(&mut self, step: u64, time: f64) -> bool {
        if self.last_step == Some(step) {
            return false;
        }
        self.last_step = Some(step);
        self.skip_time.take() != Some(time)
    }
}

/// An observer writing HDF5 frames and their XDMF index (see
/// [`sped_io::hdf5_output`]).
#[cfg(feature = "hdf5")]
#[derive(Debug)]
pub struct Hdf5Snapshots {
    dir: PathBuf,
    prefix: String,
    fields: FieldSet,
    frames: Vec<sped_io::xdmf::XdmfFrame>,
    gate: FrameGate,
}

#[cfg(feature = "hdf5")]
impl Hdf5Snapshots {
    /// Frames into `dir` named `PREFIX_NNNNN.h5`, indexed by `PREFIX.xmf`.
    pub fn new(dir: impl Into<PathBuf>, prefix: impl Into<String>) -> Self {
        Self {
            dir: dir.into(),
            prefix: prefix.into(),
            fields: FieldSet::all(),
            frames: Vec::new(),
            gate: FrameGate::default(),
        }
    }

    /// Write only these fields.
    pub fn with_fields(mut self, fields: FieldSet) -> Self {
        self.fields = fields;
        self
    }

    /// Continue the series of a run resumed at simulated time `time`, as
    /// [`crate::Snapshots::continue_series`] does: the frames of the
    /// existing index before `time` are kept, numbering goes on after them,
    /// and the first observation (at `time`) is not written again.
    pub fn continue_series(mut self, time: f64) -> Self {
        self.gate.skip_time = Some(time);
        let Ok(text) = std::fs::read_to_string(self.xdmf_path()) else { return self };
        self.frames = sped_io::xdmf::parse_xdmf(&text).into_iter().filter(|f| f.time < time).collect();
        self
    }

    /// Path of the XDMF index.
    pub fn xdmf_path(&self) -> PathBuf {
        self.dir.join(format!("{}.xmf", self.prefix))
    }
}

#[cfg(feature = "hdf5")]
impl<S: RheologyState> Observer<S> for Hdf5Snapshots {
    fn name(&self) -> &str {
        "hdf5_snapshots"
    }
    fn observe(&mut self, obs: &Observation<'_, S>) -> Result<(), String> {
        if !self.gate.admit(obs.info.step, obs.info.time) {
            return Ok(());
        }
        let name = format!("{}_{:05}.h5", self.prefix, self.frames.len());
        let layout =
            sped_io::hdf5_output::write_hdf5_fields(&self.dir.join(&name), obs.particles, obs.info.time, &self.fields)?;
        self.frames.push(sped_io::xdmf::XdmfFrame {
            time: obs.info.time,
            file: name,
            particles: obs.particles.len(),
            layout,
        });
        let xmf = self.xdmf_path();
        sped_io::xdmf::write_xdmf(&xmf, &self.frames).map_err(|e| format!("{}: {e}", xmf.display()))
    }
}

/// When [`crate::Simulation::checkpoint_every`] writes a checkpoint (and
/// always at the end of each run).
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum CheckpointEvery {
    /// Every `n` steps.
    Steps(u64),
    /// Every `dt` of simulated time (the first step that crosses each multiple).
    SimulatedTime(f64),
    /// After at least this many wall-clock seconds since the last one (for
    /// queue limits on shared machines).
    WallSeconds(f64),
    /// Only at the end of each run, an interrupted one included
    /// ([`crate::Simulation::interrupt_on`]).
    AtEnd,
}

/// The bytes a simulation's scheduled checkpoints store beside its state
/// ([`crate::Simulation::checkpoint_every`]), shared with the caller
/// ([`crate::Simulation::checkpoint_user_data`]): set them while the
/// simulation runs, from the stop condition of [`crate::Simulation::run`]
/// (called before that step's checkpoint is written), and every checkpoint
/// from then on stores the new bytes (a collision's remnant time series,
/// say, so that a resumed run goes on with it).
#[derive(Clone, Debug, Default)]
pub struct CheckpointUserData(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);

impl CheckpointUserData {
    /// A handle holding `bytes`.
    pub fn new(bytes: Vec<u8>) -> Self {
        Self(std::sync::Arc::new(std::sync::Mutex::new(bytes)))
    }

    /// Replace the bytes.
    pub fn set(&self, bytes: Vec<u8>) {
        // (The bytes are replaced whole: a panic elsewhere leaves them valid.)
        *self.0.lock().unwrap_or_else(|e| e.into_inner()) = bytes;
    }

    /// A copy of the bytes.
    pub fn get(&self) -> Vec<u8> {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
}

/// The checkpoint policy a simulation carries.
#[derive(Clone, Debug)]
pub(crate) struct Checkpointing {
    pub path: std::path::PathBuf,
    pub every: CheckpointEvery,
    pub user_data: CheckpointUserData,
    pub last_wall: std::time::Instant,
}

impl Checkpointing {
    pub(crate) fn due(&self, step: u64, t0: f64, t1: f64) -> bool {
        match self.every {
            CheckpointEvery::Steps(n) => n > 0 && step.is_multiple_of(n),
            CheckpointEvery::SimulatedTime(dt) => dt > 0.0 && (t1 / dt).floor() > (t0 / dt).floor(),
            CheckpointEvery::WallSeconds(s) => self.last_wall.elapsed().as_secs_f64() >= s,
            CheckpointEvery::AtEnd => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bar_that_may_run_past_its_end_time_runs_to_its_limit_there() {
        let plain = Progress::new("run", 10.0);
        assert_eq!((plain.fraction(5.0, 7), plain.fraction(15.0, 9)), (0.5, 1.0));
        assert!(plain.waiting(15.0).is_empty());
        // Up to the end time as before; past it, against the limit, and
        // the message says what the run waits for.
        let p = Progress::new("run", 10.0).past_end(20.0, "a satellite to land");
        assert_eq!((p.fraction(5.0, 7), p.fraction(10.0, 8)), (0.5, 1.0));
        assert_eq!((p.fraction(15.0, 9), p.fraction(25.0, 9)), (0.75, 1.0));
        assert!(p.waiting(10.0).is_empty());
        assert!(p.waiting(15.0).contains("waiting for a satellite to land"), "{}", p.waiting(15.0));
        // A limit not past the end time changes nothing.
        let same = Progress::new("run", 10.0).past_end(10.0, "x");
        assert!(same.waiting(15.0).is_empty());
        assert_eq!(same.fraction(15.0, 1), 1.0);
    }

    #[test]
    fn a_resumed_series_keeps_the_frames_before_the_resume_time() {
        let dir = std::env::temp_dir().join(format!("sped-snap-resume-{}", std::process::id()));
        // A resumed series keeps the frames before the resume time only.
        write_pvd(
            &dir.join("run.pvd"),
            &[(0.0, "run_00000.vtu".into()), (1.0, "run_00001.vtu".into()), (2.0, "run_00002.vtu".into())],
        )
        .unwrap();
        let s = Snapshots::new(&dir, "run", Formats { csv: false, vtu: true }).continue_series(1.5);
        assert_eq!(s.series.len(), 2);
        assert_eq!(s.count, 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(feature = "hdf5")]
    #[test]
    fn a_resumed_hdf5_series_keeps_the_frames_before_the_resume_time() {
        use sped_io::hdf5_output::{XdmfFrame, write_hdf5_fields, write_xdmf};
        use sped_math::DVec3;
        use sped_sph::particles::ParticleInit;
        let mut p: Particles<()> = Particles::new();
        for k in 0..4 {
            p.push(ParticleInit::new(DVec3::new(k as f64, 2.0 * k as f64, 0.5), 1.0, 2.0 + k as f64, 0.5, 0));
        }
        let dir = std::env::temp_dir().join(format!("sped-h5-resume-{}", std::process::id()));
        // A resumed series keeps the frames before the resume time, with
        // their layouts, and numbers on after them.
        let layout = write_hdf5_fields(&dir.join("f_00000.h5"), &p, 1.25, &FieldSet::all()).unwrap();
        let layout2 = write_hdf5_fields(&dir.join("f_00001.h5"), &p, 2.5, &FieldSet::all()).unwrap();
        let frame = |time, file: &str, layout| XdmfFrame { time, file: file.into(), particles: 4, layout };
        let frames = vec![frame(1.25, "f_00000.h5", layout), frame(2.5, "f_00001.h5", layout2)];
        write_xdmf(&dir.join("f.xmf"), &frames).unwrap();
        let resumed = Hdf5Snapshots::new(&dir, "f").continue_series(2.0);
        assert_eq!(resumed.frames, frames[..1]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
