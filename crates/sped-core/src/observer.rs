//! Observers: code called every N steps or every Δt of simulated time.

use crate::diagnostics::Conserved;
use crate::particles::Particles;
use sped_integrators::Criterion;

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
            Schedule::Steps(n) => n > 0 && step % n == 0,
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
    /// Batch lines: label, start and last line's wall time.
    batch: Option<(String, std::time::Instant, std::cell::Cell<std::time::Instant>)>,
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Progress").field("end", &self.end).finish()
    }
}

impl Progress {
    /// A bar for a run to simulated time `end`, labelled `label`. Hidden when
    /// `SPED_QUIET` is set; periodic lines when stderr is not a terminal.
    pub fn new(label: &str, end: f64) -> Self {
        use std::io::IsTerminal;
        let quiet = std::env::var_os("SPED_QUIET").is_some();
        let bar = if quiet { indicatif::ProgressBar::hidden() } else { indicatif::ProgressBar::new(1000) };
        let now = std::time::Instant::now();
        let batch =
            (!quiet && !std::io::stderr().is_terminal()).then(|| (label.to_string(), now, std::cell::Cell::new(now)));
        bar.set_style(
            indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {percent:>3}% {msg} eta {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(label.to_string());
        Self { bar, end, steps: None, batch }
    }

    /// Wall time between two lines of a batch log.
    pub const BATCH_INTERVAL: std::time::Duration = std::time::Duration::from_secs(30);

    /// A bar for a run of `steps` steps (counted from the first observed).
    pub fn steps(label: &str, steps: u64) -> Self {
        Self { steps: Some(steps), ..Self::new(label, 0.0) }
    }

    /// Shows time `time` and step `step` (for drivers other than
    /// [`crate::Simulation`], which calls it through [`Observer`]).
    pub fn update(&self, time: f64, step: u64, dt: f64, criterion: &str) {
        let frac = match self.steps {
            Some(n) if n > 0 => (step as f64 / n as f64).clamp(0.0, 1.0),
            _ if self.end > 0.0 => (time / self.end).clamp(0.0, 1.0),
            _ => 0.0,
        };
        self.bar.set_position((frac * 1000.0) as u64);
        self.bar.set_message(format!("t={time:.3e} step {step} dt={dt:.2e} ({criterion})"));
        if let Some((label, start, last)) = &self.batch {
            let now = std::time::Instant::now();
            if now.duration_since(last.get()) >= Self::BATCH_INTERVAL {
                last.set(now);
                let elapsed = now.duration_since(*start).as_secs_f64();
                let eta = if frac > 0.0 { format!("{:.0} s", elapsed * (1.0 - frac) / frac) } else { "?".into() };
                eprintln!(
                    "{label}: {:5.1} % t={time:.4e} step {step} dt={dt:.3e} ({criterion}) wall {elapsed:.0} s eta {eta}",
                    100.0 * frac
                );
            }
        }
    }

    /// Removes the bar.
    pub fn clear(&self) {
        self.bar.finish_and_clear();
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
