//! When a collision's outcome has settled: the largest remnant's mass, its
//! axes, its spin, its class and the outcome regime have stopped changing.
//!
//! The rule reads the remnant's time series ([`RemnantSample`]s, one every
//! [`CollisionParams::remnant_every`](super::CollisionParams::remnant_every)
//! steps): the run may stop at a sample when, over the trailing window
//! before it, every sample's outcome is that sample's within the
//! tolerances, the trend over the window carried on for as long again as
//! the run has been since contact stays within them too (a run twice as
//! long would read the same), and no bound satellite large enough to
//! reshape the body was still to land at any of them. What a user reads (M_lr, the axis ratios, the spin
//! period, the class and regime) is what the rule watches, so a stop means
//! the answer no longer moves, whatever the internal motion still does.
//!
//! A run the rule has not stopped ends at its end time after contact (the
//! cap), unless a satellite is still to land then or landed within the
//! rule's `earliest` before it: such a run goes on until that satellite has
//! landed and the body has had `earliest` to take it (or the rule holds),
//! up to a landing limit ([`SettleRule::stop`], [`Stop`]).

use super::{RemnantEnergy, RemnantSample};
use crate::analysis::{Axes, Outcome, ShapeClass};
use sped_math::bytes::{DecodeError, Decoder, Encoder};

/// The settle rule (see the module documentation).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SettleRule {
    /// Trailing window (s) over which the outcome must hold.
    pub window: f64,
    /// Samples the window must hold at least (its last one included).
    pub min_samples: usize,
    /// No stop earlier than this after contact (s): the bodies are still
    /// in contact or their debris still falling.
    pub earliest: f64,
    /// Largest change of `M_lr / M_target` over the window (absolute: a
    /// fraction of the target's mass), and largest change its trend over
    /// the window (the least-squares slope) makes over as long again as
    /// the run has been since contact; the same for `axes` and `spin`.
    pub mass: f64,
    /// Largest relative change of each inertia-ellipsoid axis. (The
    /// caliper axes are not watched: they jump by a particle spacing, 6 %
    /// at 1000 particles per body, as single debris particles touch the
    /// surface and leave it, while the inertia axes move smoothly.)
    pub axes: f64,
    /// Largest change of the spin rate `2π/P`, relative to the rate at the
    /// stop (rates below [`SettleRule::rest_rate`] count as at rest).
    pub spin: f64,
    /// The spin rate below which a remnant counts as not spinning (rad/s).
    pub rest_rate: f64,
    /// Largest satellite still to land (a clump bound to the remnant but
    /// not on it) over the target mass: a larger one will change the
    /// body's shape and spin when it lands, however still they are now.
    pub satellite: f64,
}

impl SettleRule {
    /// The rule with the free-fall time `t_ff = 1/sqrt(G ρ)` of the bodies
    /// as its clock: a window of one `t_ff`, no stop before two after
    /// contact; M_lr to 1 % of the target's mass, the inertia axes and the
    /// spin rate to 3 % (over the window and by their trend), at rest
    /// below one turn in 1000 hours, and no
    /// satellite of more than 2 % of the target's mass still to land.
    pub fn with_free_fall_time(t_ff: f64) -> Self {
        Self {
            window: t_ff,
            min_samples: 4,
            earliest: 2.0 * t_ff,
            mass: 0.01,
            axes: 0.03,
            spin: 0.03,
            rest_rate: 2.0 * std::f64::consts::PI / (1000.0 * 3600.0),
            satellite: 0.02,
        }
    }

    /// The index of the first sample at which the run may stop, for a
    /// contact at `contact` (s); `None` while the outcome still moves.
    pub fn settled_at(&self, samples: &[RemnantSample], contact: f64) -> Option<usize> {
        (0..samples.len()).find(|&k| self.holds(&samples[..=k], contact))
    }

    /// Whether a run stops at the last sample of `samples`, for a contact
    /// at `contact`, an end time `end` and a landing limit `limit` (all
    /// times in s, `limit` ≥ `end`), and why; `None` runs on.
    ///
    /// - The rule holds: [`Stop::Settled`].
    /// - Before `end`: `None`.
    /// - From `end` on, once no satellite above [`SettleRule::satellite`]
    ///   has been still to land for `earliest` (the time the rule gives
    ///   debris to fall back after contact: a landing is a small contact;
    ///   at 200 m/s, 15° a body reshapes over 2 free-fall times after a
    ///   satellite of 0.4 of it lands, docs/collisions.md):
    ///   [`Stop::EndTime`] where that held at the first sample at or past
    ///   `end` already, [`Stop::Landed`] where the run had to wait longer.
    /// - At `limit` with a landing still that recent: [`Stop::LandingLimit`].
    pub fn stop(&self, samples: &[RemnantSample], contact: f64, end: f64, limit: f64) -> Option<Stop> {
        let last = samples.last()?;
        if self.holds(samples, contact) {
            return Some(Stop::Settled);
        }
        if last.time < end {
            return None;
        }
        let pending = samples.iter().rev().find(|s| s.satellite_fraction > self.satellite).map(|s| s.time);
        // (The first sample at or past the end time: where a run with
        // nothing to wait for stops.)
        let at_end = samples.iter().find(|s| s.time >= end).map_or(last.time, |s| s.time);
        match pending {
            Some(t) if last.time - t < self.earliest => (last.time >= limit).then_some(Stop::LandingLimit),
            _ if last.time > at_end => Some(Stop::Landed),
            _ => Some(Stop::EndTime),
        }
    }

    /// True when the last sample of `samples` is a place to stop.
    pub fn holds(&self, samples: &[RemnantSample], contact: f64) -> bool {
        let Some(last) = samples.last() else { return false };
        if last.time - contact < self.earliest {
            return false;
        }
        // The window: the samples from `window` before the last one on,
        // which must reach back the whole window (a sample at or before
        // its start) and hold enough samples.
        let start = last.time - self.window;
        let Some(first) = samples.iter().rposition(|s| s.time <= start) else { return false };
        let window = &samples[first..];
        if window.len() < self.min_samples {
            return false;
        }
        let rate = |s: &RemnantSample| {
            let w = 2.0 * std::f64::consts::PI / s.spin_period;
            if w.is_finite() && w >= self.rest_rate { w } else { 0.0 }
        };
        let axes = |s: &RemnantSample| [s.inertia.a, s.inertia.b, s.inertia.c];
        let (w_last, axes_last) = (rate(last), axes(last));
        // The trend: the least-squares slope over the window, carried on
        // for as long again as the run has been since contact, must stay
        // within the same tolerances, so that a run twice as long reads
        // the same (a slow drift passes any window: lasting satellites
        // leave M_lr at 0.004 of the target's mass per free-fall time at
        // 400 m/s, 5°, 2 × 1000, 0.04 by twice the time, docs/collisions.md).
        let since = last.time - contact;
        let drift = |f: &dyn Fn(&RemnantSample) -> f64| slope(window, f).abs() * since;
        let trend_holds = drift(&|s| s.mass_fraction) <= self.mass
            && (0..3).all(|i| drift(&|s| axes(s)[i]) <= self.axes * axes_last[i])
            && drift(&rate) <= self.spin * w_last.max(self.rest_rate);
        trend_holds
            && window.iter().all(|s| {
                s.satellite_fraction <= self.satellite
                    && s.class == last.class
                    && s.outcome == last.outcome
                    && (s.mass_fraction - last.mass_fraction).abs() <= self.mass
                    && axes(s).iter().zip(&axes_last).all(|(x, y)| (x - y).abs() <= self.axes * y)
                    && (rate(s) - w_last).abs() <= self.spin * w_last.max(self.rest_rate)
            })
    }
}

/// The least-squares slope of `f` over `samples` in time (per s; 0 where
/// the samples share one time).
fn slope(samples: &[RemnantSample], f: &dyn Fn(&RemnantSample) -> f64) -> f64 {
    let n = samples.len() as f64;
    let t_mean = samples.iter().map(|s| s.time).sum::<f64>() / n;
    let f_mean = samples.iter().map(f).sum::<f64>() / n;
    let (mut tf, mut tt) = (0.0, 0.0);
    for s in samples {
        let dt = s.time - t_mean;
        tf += dt * (f(s) - f_mean);
        tt += dt * dt;
    }
    if tt > 0.0 { tf / tt } else { 0.0 }
}

/// Why a collision run stopped ([`SettleRule::stop`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Stop {
    /// The settle rule held: the outcome no longer moves.
    Settled,
    /// The end time after contact, with nothing still to land (or no
    /// settle rule; with a satellite still to land there where the landing
    /// limit is the end time, [`Stop::LandingLimit`]).
    EndTime,
    /// Past the end time, once the last satellite still to land there had
    /// landed and the body had had the rule's `earliest` to take it.
    Landed,
    /// The landing limit, with a satellite still to land or just landed:
    /// the shape is provisional.
    LandingLimit,
}

impl Stop {
    /// Every stop.
    pub const ALL: [Stop; 4] = [Stop::Settled, Stop::EndTime, Stop::Landed, Stop::LandingLimit];

    /// The name in the JSON line and the sweep's CSV.
    pub fn name(self) -> &'static str {
        match self {
            Stop::Settled => "settled",
            Stop::EndTime => "end_time",
            Stop::Landed => "landed",
            Stop::LandingLimit => "landing_limit",
        }
    }
}

/// The start of a collision checkpoint's user data that carries the
/// remnant's time series (see [`checkpoint_data`]); each sample ends with
/// its short-axis offset. `SPEDREM1` is the series of an earlier sped,
/// without it: read (the offsets NaN) so that resuming such a checkpoint
/// gets as far as the check that names why it does not resume.
const MAGIC: &[u8; 8] = b"SPEDREM2";
const MAGIC_WITHOUT_OFFSET: &[u8; 8] = b"SPEDREM1";

/// The user data a collision's checkpoints store: the caller's bytes
/// (`user`, e.g. the command's scene) and the remnant's time series so far,
/// which the settle rule's window reads back on resume, so that a resumed
/// run stops where the straight run stops and its history has every sample.
pub fn checkpoint_data(user: &[u8], history: &[RemnantSample]) -> Vec<u8> {
    encode(user, history, true)
}

/// [`checkpoint_data`]; without the offsets, as an earlier sped wrote it.
fn encode(user: &[u8], history: &[RemnantSample], offset: bool) -> Vec<u8> {
    let mut e = Encoder::new();
    for &b in if offset { MAGIC } else { MAGIC_WITHOUT_OFFSET } {
        e.u8(b);
    }
    e.blob(user);
    e.u64(history.len() as u64);
    for s in history {
        e.f64(s.time);
        e.f64(s.mass_fraction);
        e.f64(s.body_fraction);
        e.f64(s.second_fraction);
        e.f64(s.satellite_fraction);
        e.str(s.outcome.name());
        e.u64(s.clumps as u64);
        for axes in [&s.calipers, &s.inertia] {
            for x in [axes.a, axes.b, axes.c] {
                e.f64(x);
            }
            for d in axes.directions {
                e.vec3(d);
            }
        }
        e.f64(s.spin_period);
        e.vec3(s.spin_axis);
        e.str(s.class.name());
        e.f64(s.energy.internal_kinetic);
        e.f64(s.energy.binding);
        if offset {
            e.f64(s.short_axis_offset);
        }
    }
    e.into_bytes()
}

/// The caller's bytes and the remnant's time series of a collision
/// checkpoint's user data ([`checkpoint_data`]); user data without the
/// series (a checkpoint of an earlier sped) is all the caller's, with no
/// samples.
pub fn split_checkpoint_data(bytes: &[u8]) -> Result<(&[u8], Vec<RemnantSample>), DecodeError> {
    let with_offset = bytes.starts_with(MAGIC);
    if !with_offset && !bytes.starts_with(MAGIC_WITHOUT_OFFSET) {
        return Ok((bytes, Vec::new()));
    }
    let mut d = Decoder::new(&bytes[MAGIC.len()..]);
    let user = d.blob()?;
    // (A sample takes 306 bytes or more: no count beyond what is there.)
    let n = d.len(d.remaining() / 200 + 1)?;
    let mut history = Vec::with_capacity(n);
    for _ in 0..n {
        let (time, mass_fraction, body_fraction) = (d.f64()?, d.f64()?, d.f64()?);
        let (second_fraction, satellite_fraction) = (d.f64()?, d.f64()?);
        let name = d.str()?;
        let outcome = Outcome::ALL
            .into_iter()
            .find(|o| o.name() == name)
            .ok_or_else(|| d.error(format!("`{name}` is not an outcome")))?;
        let clumps = d.u64()? as usize;
        let mut axes = || -> Result<Axes, DecodeError> {
            let (a, b, c) = (d.f64()?, d.f64()?, d.f64()?);
            Ok(Axes { a, b, c, directions: [d.vec3()?, d.vec3()?, d.vec3()?] })
        };
        let (calipers, inertia) = (axes()?, axes()?);
        let (spin_period, spin_axis) = (d.f64()?, d.vec3()?);
        let name = d.str()?;
        let class = ShapeClass::ALL
            .into_iter()
            .find(|c| c.name() == name)
            .ok_or_else(|| d.error(format!("`{name}` is not a shape class")))?;
        let energy = RemnantEnergy { internal_kinetic: d.f64()?, binding: d.f64()? };
        let short_axis_offset = if with_offset { d.f64()? } else { f64::NAN };
        history.push(RemnantSample {
            time,
            mass_fraction,
            body_fraction,
            second_fraction,
            satellite_fraction,
            outcome,
            clumps,
            calipers,
            inertia,
            spin_period,
            spin_axis,
            class,
            short_axis_offset,
            energy,
        });
    }
    if d.remaining() != 0 {
        return Err(d.error("bytes after the remnant's time series"));
    }
    Ok((user, history))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{Axes, Outcome, ShapeClass};
    use crate::collision::RemnantEnergy;
    use sped_math::DVec3;

    /// A sample at `t` whose mass, long axis and spin period are given.
    fn sample(t: f64, mass: f64, a: f64, period_h: f64, class: ShapeClass) -> RemnantSample {
        RemnantSample {
            time: t,
            mass_fraction: mass,
            body_fraction: mass,
            second_fraction: 0.0,
            satellite_fraction: 0.0,
            outcome: Outcome::Accretion,
            clumps: 1,
            calipers: Axes { a, b: 0.8 * a, c: 0.6 * a, directions: [DVec3::X, DVec3::Y, DVec3::Z] },
            inertia: Axes { a, b: 0.8 * a, c: 0.6 * a, directions: [DVec3::X, DVec3::Y, DVec3::Z] },
            spin_period: period_h * 3600.0,
            spin_axis: DVec3::Z,
            class,
            short_axis_offset: 0.01,
            energy: RemnantEnergy { internal_kinetic: 0.0, binding: 1.0 },
        }
    }

    /// A remnant relaxing as `exp(-t/τ)` settles where the change left in a
    /// window, and its trend carried on over the time since contact, have
    /// fallen below the tolerances, and not before.
    #[test]
    fn an_exponential_relaxation_settles_when_its_window_is_within_tolerance() {
        let rule = SettleRule::with_free_fall_time(1000.0);
        let tau = 1500.0;
        let series: Vec<RemnantSample> = (0..=200)
            .map(|k| {
                let t = 100.0 * k as f64;
                let e = (-t / tau).exp();
                sample(t, 1.9 - 0.1 * e, 200e3 * (1.0 + 0.4 * e), 6.0 * (1.0 + 0.3 * e), ShapeClass::Elongated)
            })
            .collect();
        let k = rule.settled_at(&series, 0.0).expect("settles");
        let t = series[k].time;
        // The fastest-moving quantity is the axis (0.4 e^{-t/τ} relative to
        // ≈ 1 against 3 %; the spin rate's 0.3 and the mass's 0.1 against
        // 0.01 are slower). Its largest change over a window W ending at t
        // is 0.4 e^{-t/τ}(e^{W/τ} − 1); its trend, the least-squares slope
        // over the window, is the slope at the window's middle times
        // 3(x cosh x − sinh x)/x³ with x = W/2τ (1.0098 here, for a
        // continuous window; the 11 samples of this one differ by less
        // than 1 %), carried on over t: 0.4 (t/τ) e^{-(t − W/2)/τ} times
        // that factor. The trend binds here (at t ≈ 4.4 τ, the window at
        // 2.5 τ); the first sample past it stops the run. The 2 % margin
        // on the trend is the discrete window's difference.
        let w = rule.window;
        let e = |t: f64| 0.4 * (-t / tau).exp();
        let change = |t: f64| e(t) * ((w / tau).exp() - 1.0) / (1.0 + e(t));
        let x = w / (2.0 * tau);
        let factor = 3.0 * (x * x.cosh() - x.sinh()) / x.powi(3);
        let trend = |t: f64| e(t - w / 2.0) * factor * (t / tau) / (1.0 + e(t));
        assert!(change(t) <= rule.axes && trend(t) <= rule.axes * 1.02, "t = {t}");
        assert!(trend(t - 100.0) > rule.axes * 0.98, "t = {t}: it could have stopped earlier");
        // It holds from there on (the change only shrinks).
        assert!((k..series.len()).all(|j| rule.holds(&series[..=j], 0.0)));
    }

    /// No stop before `earliest`, nor on a window that does not reach back
    /// its whole length, however still the series.
    #[test]
    fn a_still_series_waits_for_its_earliest_time_and_a_full_window() {
        let rule = SettleRule::with_free_fall_time(1000.0);
        let still: Vec<RemnantSample> =
            (0..=80).map(|k| sample(250.0 * k as f64, 1.0, 1e5, 5.0, ShapeClass::Spherical)).collect();
        let k = rule.settled_at(&still, 0.0).unwrap();
        assert_eq!(still[k].time, rule.earliest);
        // Contact later: the stop moves with it.
        let k = rule.settled_at(&still, 3000.0).unwrap();
        assert_eq!(still[k].time, 3000.0 + rule.earliest);
        // Samples too sparse for the window: 3 in it, 4 needed.
        let sparse: Vec<RemnantSample> =
            (0..=20).map(|k| sample(501.0 * k as f64, 1.0, 1e5, 5.0, ShapeClass::Spherical)).collect();
        assert!(rule.settled_at(&sparse, 0.0).is_none());
        assert!(rule.settled_at(&[], 0.0).is_none());
    }

    /// Each quantity alone keeps a run going: a late jump of the mass (a
    /// clump falling back), a swinging axis, a spin-up, a class that flips,
    /// a satellite still in orbit.
    #[test]
    fn any_quantity_that_still_moves_keeps_the_run_going() {
        let rule = SettleRule::with_free_fall_time(1000.0);
        let base = |t: f64| sample(t, 1.5, 1e5, 8.0, ShapeClass::Flat);
        let times: Vec<f64> = (0..=30).map(|k| 250.0 * k as f64).collect();
        let with = |f: &dyn Fn(f64, RemnantSample) -> RemnantSample| -> Vec<RemnantSample> {
            times.iter().map(|&t| f(t, base(t))).collect()
        };
        assert!(rule.settled_at(&with(&|_, s| s), 0.0).is_some());
        let jump = with(&|t, mut s| {
            if t >= 5000.0 {
                s.mass_fraction += 0.02;
            }
            s
        });
        // (Still before it: the run would have stopped at 2000 s; here the
        // windows that hold the jump.)
        let at = |t: f64| jump.iter().position(|s| s.time == t).unwrap();
        for t in [5250.0, 5500.0, 5750.0] {
            assert!(!rule.holds(&jump[..=at(t)], 0.0), "stops at {t} across the jump at 5000 s");
        }
        assert!(rule.holds(&jump[..=at(6000.0)], 0.0));
        let swing = with(&|t, mut s| {
            s.inertia.a *= 1.0 + 0.05 * (t / 300.0).sin();
            s
        });
        assert!(rule.settled_at(&swing, 0.0).is_none());
        let spin_up = with(&|t, mut s| {
            s.spin_period /= 1.0 + t / 5000.0;
            s
        });
        assert!(rule.settled_at(&spin_up, 0.0).is_none());
        // A slow drift that every window passes (0.004 of the target's mass
        // per 1000 s, against 0.01 per window) but that a run twice as
        // long would see: it holds at 2000 s, its earliest stop (the drift
        // carried on over the time since contact is 0.008 there), and not
        // once that exceeds 0.01, past 2500 s.
        let drift = with(&|t, mut s| {
            s.mass_fraction -= 4e-6 * t;
            s
        });
        assert_eq!(rule.settled_at(&drift, 0.0), Some(8));
        assert!((11..drift.len()).all(|k| !rule.holds(&drift[..=k], 0.0)));
        let flip = with(&|t, mut s| {
            if ((t / 250.0) as usize).is_multiple_of(5) {
                s.class = ShapeClass::Spherical;
            }
            s
        });
        assert!(rule.settled_at(&flip, 0.0).is_none());
        // A satellite still to land, however still everything else.
        let moon = with(&|_, mut s| {
            s.satellite_fraction = 0.4;
            s
        });
        assert!(rule.settled_at(&moon, 0.0).is_none());
        // A remnant at rest (infinite period) or spinning slower than one
        // turn in 1000 h is still: its period's noise is not a change.
        let rest = with(&|t, mut s| {
            s.spin_period = if ((t / 250.0) as usize).is_multiple_of(2) { f64::INFINITY } else { 5000.0 * 3600.0 };
            s
        });
        assert!(rule.settled_at(&rest, 0.0).is_some());
    }

    /// Past the end time a run waits for a satellite still to land, and
    /// for the body to take it, up to the landing limit; one with nothing
    /// to land stops at the end time.
    #[test]
    fn past_the_end_time_a_run_waits_for_its_satellite_to_land() {
        let rule = SettleRule::with_free_fall_time(1000.0);
        let (end, limit) = (8000.0, 16000.0);
        // A class that flips every fifth sample: the rule never holds.
        let series = |landing: f64| -> Vec<RemnantSample> {
            (0..=80)
                .map(|k| {
                    let t = 250.0 * k as f64;
                    let class = if k % 5 == 0 { ShapeClass::Flat } else { ShapeClass::Elongated };
                    let mut s = sample(t, 1.5, 1e5, 8.0, class);
                    if t < landing {
                        s.satellite_fraction = 0.3;
                    }
                    s
                })
                .collect()
        };
        // The first sample at which the run stops, and why.
        let stop = |h: &[RemnantSample]| {
            (0..h.len()).find_map(|k| rule.stop(&h[..=k], 0.0, end, limit).map(|s| (h[k].time, s)))
        };
        assert_eq!(stop(&series(0.0)), Some((end, Stop::EndTime)));
        // Landed `earliest` (2000 s) before the end time or earlier: the end time.
        assert_eq!(stop(&series(6000.0)), Some((end, Stop::EndTime)));
        // Landed later: `earliest` after the last sample still to land
        // (1500 s before `landing` + 250).
        assert_eq!(stop(&series(7000.0)), Some((6750.0 + rule.earliest, Stop::Landed)));
        assert_eq!(stop(&series(11000.0)), Some((10750.0 + rule.earliest, Stop::Landed)));
        // Taken between the end time and the first sample past it: the
        // end time (the run would have stopped at that sample anyway).
        assert_eq!(
            (0..=80).find_map(|k| rule.stop(&series(6400.0)[..=k], 0.0, 8100.0, limit).map(|s| (k, s))),
            Some((33, Stop::EndTime))
        );
        // Never landed, or too late to have been taken: the limit.
        assert_eq!(stop(&series(f64::INFINITY)), Some((limit, Stop::LandingLimit)));
        assert_eq!(stop(&series(15000.0)), Some((limit, Stop::LandingLimit)));
        // No room past the end time: the end time, as the landing limit.
        assert_eq!((0..=80).find_map(|k| rule.stop(&series(11000.0)[..=k], 0.0, end, end)), Some(Stop::LandingLimit));
        // A still outcome settles, but not while a satellite is still to
        // land, nor over a window that held one.
        let mut still: Vec<RemnantSample> =
            (0..=80).map(|k| sample(250.0 * k as f64, 1.5, 1e5, 8.0, ShapeClass::Flat)).collect();
        assert_eq!(stop(&still), Some((rule.earliest, Stop::Settled)));
        for s in &mut still[..40] {
            s.satellite_fraction = 0.3;
        }
        assert_eq!(stop(&still), Some((10000.0 + rule.window, Stop::Settled)));
        assert_eq!(Stop::ALL.map(Stop::name), ["settled", "end_time", "landed", "landing_limit"]);
    }

    /// The checkpoint's user data gives back the caller's bytes and every
    /// sample bit for bit; an earlier sped's (no series) is all the caller's.
    #[test]
    fn the_series_survives_a_checkpoint() {
        let mut history: Vec<RemnantSample> =
            (0..5).map(|k| sample(0.1 + k as f64 / 3.0, 1.0 / 7.0, 1e5 / 3.0, 5.5, ShapeClass::ALL[k])).collect();
        history[2].spin_period = f64::INFINITY;
        history[3].spin_axis = DVec3::new(0.6, -0.8, 0.0);
        let user = br#"{"command":"collide"}"#;
        let bytes = checkpoint_data(user, &history);
        let (u, h) = split_checkpoint_data(&bytes).unwrap();
        assert_eq!(u, user);
        assert_eq!(h.len(), history.len());
        for (a, b) in h.iter().zip(&history) {
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
        }
        assert_eq!(split_checkpoint_data(user).unwrap(), (&user[..], Vec::new()));
        assert!(split_checkpoint_data(&bytes[..bytes.len() - 3]).is_err());
        let empty = checkpoint_data(b"", &[]);
        let (u, h) = split_checkpoint_data(&empty).unwrap();
        assert!(u.is_empty() && h.is_empty());
        // An earlier sped's series, without the short-axis offsets: the
        // same samples, their offsets NaN.
        let old = encode(user, &history, false);
        assert_eq!(old.len() + 8 * history.len(), bytes.len());
        let (u, h) = split_checkpoint_data(&old).unwrap();
        assert_eq!(u, user);
        for (a, b) in h.iter().zip(&history) {
            assert!(a.short_axis_offset.is_nan());
            let a = RemnantSample { short_axis_offset: b.short_axis_offset, ..a.clone() };
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
        }
    }
}
