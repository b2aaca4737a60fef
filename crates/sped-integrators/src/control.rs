//! Adaptive time-step control.

use sped_math::ParameterError;
use sped_math::bytes::{DecodeError, Decoder, Encoder};
use sped_math::error::{require_non_negative, require_positive};

/// Which limit set a time step.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Criterion {
    /// `C_cfl h / v_sig` (sound, shear and viscous signal speed).
    Courant,
    /// `C_f sqrt(h/|a|)`.
    Force,
    /// Relative change of density or stress per step.
    RelativeChange,
    /// The controller's maximum growth per step.
    Growth,
    /// The user's maximum step.
    Maximum,
    /// A fixed step.
    Fixed,
}

impl std::fmt::Display for Criterion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = match self {
            Criterion::Courant => "courant",
            Criterion::Force => "force",
            Criterion::RelativeChange => "relative_change",
            Criterion::Growth => "growth",
            Criterion::Maximum => "maximum",
            Criterion::Fixed => "fixed",
        };
        f.write_str(s)
    }
}

/// The smallest value of one criterion over the particles, and where.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct StepLimit {
    /// The raw limit (before the safety factor), in seconds.
    pub value: f64,
    /// The particle that set it.
    pub particle: usize,
}

impl Default for StepLimit {
    fn default() -> Self {
        Self { value: f64::INFINITY, particle: usize::MAX }
    }
}

impl StepLimit {
    /// The smaller of two limits; ties go to the lower particle index, so
    /// the result does not depend on the order of a parallel reduction.
    #[inline]
    pub fn min(self, o: Self) -> Self {
        if o.value < self.value || (o.value == self.value && o.particle < self.particle) { o } else { self }
    }
}

/// The raw limits a system reports: `h/v_sig`, `sqrt(h/|a|)` and
/// `|q|/|q̇|` (density, stress), each minimised over the particles.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct StepLimits {
    /// `min h / v_sig`.
    pub courant: StepLimit,
    /// `min sqrt(h / |a|)`.
    pub force: StepLimit,
    /// `min |q| / |q̇|`.
    pub relative_change: StepLimit,
}

impl StepLimits {
    /// Combine two partial reductions.
    pub fn min(self, o: Self) -> Self {
        Self {
            courant: self.courant.min(o.courant),
            force: self.force.min(o.force),
            relative_change: self.relative_change.min(o.relative_change),
        }
    }
}

/// The time step fell below its floor, or nothing limits it (every limit
/// infinite: no free particle moves, feels a force or carries a signal
/// speed, and `max_dt` is infinite).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", describe(self))]
#[non_exhaustive]
pub struct TimeStepError {
    /// The step that would have been taken.
    pub dt: f64,
    /// The floor.
    pub floor: f64,
    /// The criterion that set it.
    pub criterion: Criterion,
    /// The particle that set it (`usize::MAX` if none).
    pub particle: usize,
}

fn describe(e: &TimeStepError) -> String {
    if e.dt == f64::INFINITY {
        return "no criterion limits the time step (no free particle has a signal speed, a force or a changing \
                field): set a finite max_dt or a fixed_dt"
            .into();
    }
    let at = if e.particle == usize::MAX { String::new() } else { format!(" at particle {}", e.particle) };
    format!("time step {:e} s fell below the floor {:e} s, set by the {} criterion{at}", e.dt, e.floor, e.criterion)
}

/// Picks each step from the system's limits:
/// `dt = min(C_cfl · h/v_sig, C_f · sqrt(h/|a|), C_r · |q|/|q̇|, g · dt_prev, dt_max)`.
///
/// The Courant factor applies to the longitudinal signal speed of a solid
/// `c_L = sqrt(c² + 4μ/(3ρ))` plus the viscous term (Monaghan 1992), which
/// the system folds into `v_sig`; the EOS sound speed alone under-estimates
/// the signal speed of a solid.
///
/// ```
/// use sped_integrators::{Criterion, StepLimit, StepLimits, TimeStepControl};
/// let mut control = TimeStepControl::default();
/// control.courant = 0.3;
/// let limits = StepLimits {
///     courant: StepLimit { value: 1e-3, particle: 7 },
///     ..Default::default()
/// };
/// let (dt, criterion, particle) = control.next(&limits)?;
/// assert_eq!((criterion, particle), (Criterion::Courant, 7));
/// assert!((dt - 3e-4).abs() < 1e-18);
/// # Ok::<(), sped_integrators::TimeStepError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TimeStepControl {
    /// Courant factor `C_cfl` (default 0.3).
    pub courant: f64,
    /// Force factor `C_f` (default 0.25).
    pub force: f64,
    /// Largest relative change of density or stress per step (default 0.1).
    pub relative_change: f64,
    /// Largest growth of the step from one step to the next (default 1.2).
    pub growth: f64,
    /// Largest step (default ∞).
    pub max_dt: f64,
    /// Floor: a smaller step stops the run with [`TimeStepError`].
    pub min_dt: f64,
    /// If set, every step is this long (limits are still checked against the floor).
    pub fixed_dt: Option<f64>,
    previous: Option<f64>,
}

impl Default for TimeStepControl {
    fn default() -> Self {
        Self {
            courant: 0.3,
            force: 0.25,
            relative_change: 0.1,
            growth: 1.2,
            max_dt: f64::INFINITY,
            min_dt: 1e-30,
            fixed_dt: None,
            previous: None,
        }
    }
}

impl TimeStepControl {
    /// Check every factor before a run uses them: the Courant, force and
    /// relative-change factors finite and > 0, the growth finite and ≥ 1,
    /// the largest step > 0 (∞ allowed), the floor finite, ≥ 0 and below
    /// the largest step, a fixed step finite and > 0. (A NaN factor would
    /// otherwise show up steps later as a non-finite position, a negative
    /// one as a step below the floor.)
    ///
    /// ```
    /// use sped_integrators::TimeStepControl;
    /// let mut c = TimeStepControl::default();
    /// assert!(c.validate().is_ok());
    /// c.courant = -1.0;
    /// assert_eq!(c.validate().unwrap_err().name, "courant");
    /// ```
    pub fn validate(&self) -> Result<(), ParameterError> {
        const M: &str = "TimeStepControl";
        require_positive(M, "courant", self.courant)?;
        require_positive(M, "force", self.force)?;
        require_positive(M, "relative_change", self.relative_change)?;
        if !(self.growth.is_finite() && self.growth >= 1.0) {
            return Err(ParameterError::new(M, "growth", self.growth, "finite and >= 1"));
        }
        if !(self.max_dt > 0.0) {
            return Err(ParameterError::new(M, "max_dt", self.max_dt, "> 0 (infinity allowed)"));
        }
        require_non_negative(M, "min_dt", self.min_dt)?;
        if self.min_dt >= self.max_dt {
            return Err(ParameterError::new(M, "min_dt", self.min_dt, "below max_dt"));
        }
        if let Some(dt) = self.fixed_dt {
            require_positive(M, "fixed_dt", dt)?;
        }
        Ok(())
    }

    /// The next step and the criterion that set it.
    pub fn next(&mut self, l: &StepLimits) -> Result<(f64, Criterion, usize), TimeStepError> {
        if let Some(dt) = self.fixed_dt {
            self.previous = Some(dt);
            return Ok((dt, Criterion::Fixed, usize::MAX));
        }
        let mut best = (self.max_dt, Criterion::Maximum, usize::MAX);
        for (factor, lim, c) in [
            (self.courant, l.courant, Criterion::Courant),
            (self.force, l.force, Criterion::Force),
            (self.relative_change, l.relative_change, Criterion::RelativeChange),
        ] {
            let dt = factor * lim.value;
            // A NaN limit must not hide: it is treated as a zero step.
            let dt = if dt.is_nan() { 0.0 } else { dt };
            if dt < best.0 {
                best = (dt, c, lim.particle);
            }
        }
        if let Some(prev) = self.previous
            && self.growth * prev < best.0
        {
            best = (self.growth * prev, Criterion::Growth, usize::MAX);
        }
        if !(best.0 >= self.min_dt) || !best.0.is_finite() {
            return Err(TimeStepError { dt: best.0, floor: self.min_dt, criterion: best.1, particle: best.2 });
        }
        self.previous = Some(best.0);
        Ok(best)
    }

    /// The last step taken, if any.
    pub fn previous(&self) -> Option<f64> {
        self.previous
    }

    /// Restore the controller's memory (for checkpoints).
    pub fn set_previous(&mut self, dt: Option<f64>) {
        self.previous = dt;
    }

    /// Append every parameter and the memory, bit for bit.
    pub fn encode(&self, out: &mut Encoder) {
        for v in [self.courant, self.force, self.relative_change, self.growth, self.max_dt, self.min_dt] {
            out.f64(v);
        }
        out.option_f64(self.fixed_dt);
        out.option_f64(self.previous);
    }

    /// Read back what [`TimeStepControl::encode`] wrote.
    pub fn decode(input: &mut Decoder<'_>) -> Result<Self, DecodeError> {
        Ok(Self {
            courant: input.f64()?,
            force: input.f64()?,
            relative_change: input.f64()?,
            growth: input.f64()?,
            max_dt: input.f64()?,
            min_dt: input.f64()?,
            fixed_dt: input.option_f64()?,
            previous: input.option_f64()?,
        })
    }
}

impl Criterion {
    /// A stable code for checkpoints.
    pub fn code(self) -> u8 {
        match self {
            Criterion::Courant => 0,
            Criterion::Force => 1,
            Criterion::RelativeChange => 2,
            Criterion::Growth => 3,
            Criterion::Maximum => 4,
            Criterion::Fixed => 5,
        }
    }

    /// The criterion of [`Criterion::code`].
    pub fn from_code(c: u8) -> Option<Self> {
        Some(match c {
            0 => Criterion::Courant,
            1 => Criterion::Force,
            2 => Criterion::RelativeChange,
            3 => Criterion::Growth,
            4 => Criterion::Maximum,
            5 => Criterion::Fixed,
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scene where nothing limits the step (no free particle moving or
    /// loaded, `max_dt` infinite) is told so, not that an infinite step
    /// "fell below the floor" at particle `usize::MAX`.
    #[test]
    fn an_unlimited_step_is_named_as_such() {
        let mut c = TimeStepControl { max_dt: f64::INFINITY, ..Default::default() };
        let e = c.next(&StepLimits::default()).unwrap_err();
        assert!(e.to_string().contains("no criterion limits the time step"), "{e}");
        let e = TimeStepError { dt: 1e-40, floor: 1e-30, criterion: Criterion::Growth, particle: usize::MAX };
        assert!(!e.to_string().contains("particle"), "{e}");
    }

    fn limits(c: f64, f: f64, r: f64) -> StepLimits {
        StepLimits {
            courant: StepLimit { value: c, particle: 1 },
            force: StepLimit { value: f, particle: 2 },
            relative_change: StepLimit { value: r, particle: 3 },
        }
    }

    #[test]
    fn picks_smallest_and_limits_growth() {
        let mut c = TimeStepControl::default();
        let (dt, crit, p) = c.next(&limits(1.0, 10.0, 10.0)).unwrap();
        assert_eq!((dt, crit, p), (0.3, Criterion::Courant, 1));
        let (dt, crit, _) = c.next(&limits(10.0, 10.0, 10.0)).unwrap();
        assert!((dt - 0.36).abs() < 1e-15 && crit == Criterion::Growth);
        let (_, crit, p) = c.next(&limits(10.0, 0.01, 10.0)).unwrap();
        assert_eq!((crit, p), (Criterion::Force, 2));
    }

    #[test]
    fn collapse_names_particle_and_criterion() {
        let mut c = TimeStepControl { min_dt: 1e-6, ..Default::default() };
        let e = c.next(&limits(1.0, 1.0, 1e-9)).unwrap_err();
        assert_eq!(e.criterion, Criterion::RelativeChange);
        assert_eq!(e.particle, 3);
        let e = c.next(&limits(f64::NAN, 1.0, 1.0)).unwrap_err();
        assert_eq!(e.criterion, Criterion::Courant);
    }

    #[test]
    fn ties_resolve_to_lowest_index() {
        let a = StepLimit { value: 1.0, particle: 5 };
        let b = StepLimit { value: 1.0, particle: 2 };
        assert_eq!(a.min(b).particle, 2);
        assert_eq!(b.min(a).particle, 2);
    }
}
