//! Time integration for any system of first- and second-order ODEs.
//!
//! The integrators here know nothing of SPH: they step a [`System`] through
//! its operations (evaluate derivatives, drift positions, kick the other
//! fields, save and restore), as argmin's solvers step any problem. The SPH
//! core implements [`System`] for its particle store.
//!
//! - [`Leapfrog`]: kick–drift–kick, second order, symplectic for
//!   position-dependent forces, one derivative evaluation per step.
//! - [`MidpointRk2`]: the explicit midpoint rule (a predictor–corrector, as in
//!   Monaghan 2005 §8) with a trapezoidal position corrector that keeps
//!   angular momentum, second order, two evaluations per step.
//! - [`TimeStepControl`]: the adaptive step from the limits a system reports
//!   (Courant with the longitudinal signal speed, force, relative change).
#![warn(missing_docs)]

mod control;

pub use control::{Criterion, StepLimit, StepLimits, TimeStepControl, TimeStepError};

use sped_math::bytes::{DecodeError, Decoder, Encoder};
use std::fmt::Debug;

/// A system the integrators can advance.
///
/// The evolved state is split into positions `x` (advanced by [`System::drift`]
/// with the velocity the system chooses, e.g. an XSPH-corrected one) and all
/// other fields `y` (velocity, density, energy, stress, model state, advanced
/// by [`System::kick`] with their time derivatives `ẏ`).
pub trait System {
    /// The error a derivative evaluation can return.
    type Error;
    /// Evaluate every time derivative at the current state and `time`.
    fn derivatives(&mut self, time: f64) -> Result<(), Self::Error>;
    /// `x += v dt`.
    fn drift(&mut self, dt: f64);
    /// `y += ẏ dt`.
    fn kick(&mut self, dt: f64);
    /// `y += ẏ dt` for a state that is only evaluated next
    /// ([`System::derivatives`]) and never kept: the predictor of a step.
    /// A system may skip here what that evaluation repeats (the SPH core's
    /// plastic return, which the rheology's evaluation applies in place);
    /// the default is [`System::kick`].
    fn predict(&mut self, dt: f64) {
        self.kick(dt);
    }
    /// Copy `x` and `y` aside.
    fn save(&mut self);
    /// `x = x_saved + (v_saved + v) dt / 2`, with `v` the current velocity:
    /// the trapezoidal position update of [`MidpointRk2`]'s corrector.
    fn drift_from_saved_mean(&mut self, dt: f64);
    /// `y = y_saved + ẏ dt`, with `ẏ` the current derivatives.
    fn kick_from_saved(&mut self, dt: f64);
    /// The time-step limits of the state at which derivatives were last
    /// evaluated.
    fn step_limits(&self) -> StepLimits;
}

/// A time integrator. On entry to [`Integrator::step`] the derivatives of
/// the current state are valid; on return they are valid for the new state,
/// so the caller can read diagnostics and choose the next step.
pub trait Integrator: Clone + Debug + Send + Sync + 'static {
    /// Derivative evaluations per step (for cost accounting).
    fn evaluations_per_step(&self) -> usize;
    /// The stable name checkpoints record and reports show.
    fn name(&self) -> &'static str;
    /// Advance `system` from `time` by `dt`.
    fn step<S: System>(&mut self, system: &mut S, time: f64, dt: f64) -> Result<(), S::Error>;

    /// Append the integrator's own state, if it keeps any from step to
    /// step (a multistep history), to a checkpoint. The schemes here keep
    /// none.
    fn save_state(&self, _out: &mut Encoder) {}

    /// Restore what [`Integrator::save_state`] wrote.
    fn restore_state(&mut self, _input: &mut Decoder<'_>) -> Result<(), DecodeError> {
        Ok(())
    }
}

/// Kick–drift–kick leapfrog (velocity Verlet). First-order fields (density,
/// energy, stress) are kicked with the velocity; the force evaluation at the
/// new positions uses the predicted `y_{n+1} ≈ y_{n+½} + ẏ_n dt/2`, then the
/// second half-kick corrects it from the saved half-step value:
///
/// ```text
/// y_{n+½} = y_n + ẏ_n dt/2          (kick)
/// x_{n+1} = x_n + v_{n+½} dt        (drift)
/// ẏ_{n+1} = f(x_{n+1}, y_{n+½} + ẏ_n dt/2)
/// y_{n+1} = y_{n+½} + ẏ_{n+1} dt/2  (kick)
/// ```
/// For forces that depend on position only this is the symplectic,
/// time-reversible Verlet scheme.
///
/// ```
/// use sped_integrators::{Integrator, Leapfrog, MidpointRk2};
/// assert_eq!(Leapfrog.evaluations_per_step(), 1);
/// assert_eq!(MidpointRk2.evaluations_per_step(), 2);
/// ```
#[derive(Copy, Clone, Debug, Default)]
pub struct Leapfrog;

impl Integrator for Leapfrog {
    fn evaluations_per_step(&self) -> usize {
        1
    }
    fn name(&self) -> &'static str {
        "leapfrog"
    }

    fn step<S: System>(&mut self, s: &mut S, time: f64, dt: f64) -> Result<(), S::Error> {
        let half = 0.5 * dt;
        s.kick(half);
        s.save();
        s.drift(dt);
        s.predict(half);
        s.derivatives(time + dt)?;
        s.kick_from_saved(half);
        Ok(())
    }
}

/// Explicit midpoint rule (second-order Runge–Kutta, predictor–corrector)
/// for the fields, with a trapezoidal position corrector:
///
/// ```text
/// x_{½} = x_n + v_n dt/2,  y_{½} = y_n + ẏ_n dt/2        (predict)
/// ẏ_{½} = f(x_{½}, y_{½})
/// y_{n+1} = y_n + ẏ_{½} dt                                (correct)
/// x_{n+1} = x_n + (v_n + v_{n+1}) dt/2
/// ẏ_{n+1} = f(x_{n+1}, y_{n+1})
/// ```
///
/// The textbook corrector `x_{n+1} = x_n + v_{½} dt` loses angular momentum
/// at O(dt³) per step even for forces without torque, a loss that stiff
/// internal forces make large (docs/collisions.md measures it).
/// With the trapezoidal one, `L_{n+1} − L_n = dt Σ m x_n × a_{½} +
/// dt²/2 Σ m v_n × a_{½} = dt Σ m x_{½} × a_{½}`, which is zero for any
/// force without torque about the predicted positions `x_{½}`: the step
/// conserves angular momentum to round-off, as leapfrog does. Positions and
/// velocities then follow the drift–kick–drift Verlet step (`x_{n+1} =
/// x_{½} + v_{n+1} dt/2`); the order stays two.
#[derive(Copy, Clone, Debug, Default)]
pub struct MidpointRk2;

impl Integrator for MidpointRk2 {
    fn evaluations_per_step(&self) -> usize {
        2
    }
    fn name(&self) -> &'static str {
        "midpoint_rk2"
    }

    fn step<S: System>(&mut self, s: &mut S, time: f64, dt: f64) -> Result<(), S::Error> {
        let half = 0.5 * dt;
        s.save();
        s.drift(half);
        s.predict(half);
        s.derivatives(time + half)?;
        s.kick_from_saved(dt);
        s.drift_from_saved_mean(dt);
        s.derivatives(time + dt)
    }
}

/// [`Leapfrog`] or [`MidpointRk2`], chosen at run time: a scene file names
/// its integrator, and the command compiles one simulation for both (the
/// choice costs one branch per step; the per-particle loops inside each
/// scheme's operations are the system's, compiled once).
///
/// ```
/// use sped_integrators::{AnyIntegrator, Integrator, MidpointRk2};
/// let rk2 = AnyIntegrator::from(MidpointRk2);
/// assert_eq!((rk2.name(), rk2.evaluations_per_step()), ("midpoint_rk2", 2));
/// ```
#[derive(Copy, Clone, Debug)]
#[non_exhaustive]
pub enum AnyIntegrator {
    /// [`Leapfrog`].
    Leapfrog(Leapfrog),
    /// [`MidpointRk2`].
    MidpointRk2(MidpointRk2),
}

impl From<Leapfrog> for AnyIntegrator {
    fn from(i: Leapfrog) -> Self {
        AnyIntegrator::Leapfrog(i)
    }
}

impl From<MidpointRk2> for AnyIntegrator {
    fn from(i: MidpointRk2) -> Self {
        AnyIntegrator::MidpointRk2(i)
    }
}

impl Integrator for AnyIntegrator {
    fn evaluations_per_step(&self) -> usize {
        match self {
            AnyIntegrator::Leapfrog(i) => i.evaluations_per_step(),
            AnyIntegrator::MidpointRk2(i) => i.evaluations_per_step(),
        }
    }
    fn name(&self) -> &'static str {
        match self {
            AnyIntegrator::Leapfrog(i) => i.name(),
            AnyIntegrator::MidpointRk2(i) => i.name(),
        }
    }
    fn step<S: System>(&mut self, system: &mut S, time: f64, dt: f64) -> Result<(), S::Error> {
        match self {
            AnyIntegrator::Leapfrog(i) => i.step(system, time, dt),
            AnyIntegrator::MidpointRk2(i) => i.step(system, time, dt),
        }
    }
    fn save_state(&self, out: &mut Encoder) {
        match self {
            AnyIntegrator::Leapfrog(i) => i.save_state(out),
            AnyIntegrator::MidpointRk2(i) => i.save_state(out),
        }
    }
    fn restore_state(&mut self, input: &mut Decoder<'_>) -> Result<(), DecodeError> {
        match self {
            AnyIntegrator::Leapfrog(i) => i.restore_state(input),
            AnyIntegrator::MidpointRk2(i) => i.restore_state(input),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A harmonic oscillator ẍ = −x with one first-order passenger q̇ = v
    /// (so q tracks x): checks both schemes on an exact solution.
    #[derive(Default)]
    struct Oscillator {
        x: f64,
        v: f64,
        q: f64,
        a: f64,
        qdot: f64,
        saved: (f64, f64, f64),
        evaluations: usize,
    }

    impl System for Oscillator {
        type Error = ();
        fn derivatives(&mut self, _t: f64) -> Result<(), ()> {
            self.a = -self.x;
            self.qdot = self.v;
            self.evaluations += 1;
            Ok(())
        }
        fn drift(&mut self, dt: f64) {
            self.x += self.v * dt;
        }
        fn kick(&mut self, dt: f64) {
            self.v += self.a * dt;
            self.q += self.qdot * dt;
        }
        fn save(&mut self) {
            self.saved = (self.x, self.v, self.q);
        }
        fn drift_from_saved_mean(&mut self, dt: f64) {
            self.x = self.saved.0 + 0.5 * (self.saved.1 + self.v) * dt;
        }
        fn kick_from_saved(&mut self, dt: f64) {
            self.v = self.saved.1 + self.a * dt;
            self.q = self.saved.2 + self.qdot * dt;
        }
        fn step_limits(&self) -> StepLimits {
            StepLimits::default()
        }
    }

    fn run<I: Integrator>(mut integ: I, dt: f64) -> (f64, f64, usize) {
        let mut s = Oscillator { x: 1.0, q: 1.0, ..Default::default() };
        s.derivatives(0.0).unwrap();
        let n = (2.0 * std::f64::consts::PI / dt).round() as usize;
        let dt = 2.0 * std::f64::consts::PI / n as f64;
        for k in 0..n {
            integ.step(&mut s, k as f64 * dt, dt).unwrap();
        }
        let err = ((s.x - 1.0).powi(2) + s.v.powi(2)).sqrt();
        (err, (s.q - s.x).abs(), s.evaluations)
    }

    fn order<I: Integrator + Copy>(i: I) -> f64 {
        let (e1, _, _) = run(i, 0.02);
        let (e2, _, _) = run(i, 0.01);
        (e1 / e2).log2()
    }

    #[test]
    fn both_schemes_are_second_order() {
        // Halving dt must cut the one-period error by 4 (order 2 ± 0.1: the
        // next error term is O(dt⁴) relative, negligible at these steps).
        let o = order(Leapfrog);
        assert!((o - 2.0).abs() < 0.1, "leapfrog order {o}");
        let o = order(MidpointRk2);
        assert!((o - 2.0).abs() < 0.1, "rk2 order {o}");
    }

    #[test]
    fn leapfrog_energy_is_bounded() {
        // Symplectic: over 100 periods the energy error stays O(dt²), no drift.
        let mut s = Oscillator { x: 1.0, ..Default::default() };
        s.derivatives(0.0).unwrap();
        let dt = 0.05;
        let mut worst: f64 = 0.0;
        for k in 0..(100.0 * 2.0 * std::f64::consts::PI / dt) as usize {
            Leapfrog.step(&mut s, k as f64 * dt, dt).unwrap();
            worst = worst.max((0.5 * (s.x * s.x + s.v * s.v) - 0.5).abs());
        }
        // Shadow-Hamiltonian bound: |ΔE| ≲ dt²/8 · E·2 = 3e-4 here.
        assert!(worst < 1e-3, "{worst}");
    }

    /// Two bodies in the plane, joined by a stiff nonlinear spring along
    /// the line between them (a central force, so no torque) and orbiting
    /// each other: a system whose angular momentum is large and exactly
    /// conserved.
    struct Binary {
        x: [[f64; 2]; 2],
        v: [[f64; 2]; 2],
        a: [[f64; 2]; 2],
        saved: ([[f64; 2]; 2], [[f64; 2]; 2]),
    }

    impl Binary {
        fn new() -> Self {
            let mut b = Binary {
                x: [[-0.5, 0.0], [0.7, 0.1]],
                v: [[0.1, -0.8], [-0.1, 0.9]],
                a: [[0.0; 2]; 2],
                saved: ([[0.0; 2]; 2], [[0.0; 2]; 2]),
            };
            b.derivatives(0.0).unwrap();
            b
        }
        fn angular_momentum(&self) -> f64 {
            (0..2).map(|k| self.x[k][0] * self.v[k][1] - self.x[k][1] * self.v[k][0]).sum()
        }
    }

    impl System for Binary {
        type Error = ();
        fn derivatives(&mut self, _t: f64) -> Result<(), ()> {
            let d = [self.x[1][0] - self.x[0][0], self.x[1][1] - self.x[0][1]];
            let r = d[0].hypot(d[1]);
            // Spring of rest length 1, stiffness 400, cubic hardening.
            let f = -400.0 * (r - 1.0) * (1.0 + (r - 1.0).powi(2)) / r;
            for c in 0..2 {
                self.a[1][c] = f * d[c];
                self.a[0][c] = -f * d[c];
            }
            Ok(())
        }
        fn drift(&mut self, dt: f64) {
            for k in 0..2 {
                for c in 0..2 {
                    self.x[k][c] += self.v[k][c] * dt;
                }
            }
        }
        fn kick(&mut self, dt: f64) {
            for k in 0..2 {
                for c in 0..2 {
                    self.v[k][c] += self.a[k][c] * dt;
                }
            }
        }
        fn save(&mut self) {
            self.saved = (self.x, self.v);
        }
        fn drift_from_saved_mean(&mut self, dt: f64) {
            for k in 0..2 {
                for c in 0..2 {
                    self.x[k][c] = self.saved.0[k][c] + 0.5 * (self.saved.1[k][c] + self.v[k][c]) * dt;
                }
            }
        }
        fn kick_from_saved(&mut self, dt: f64) {
            for k in 0..2 {
                for c in 0..2 {
                    self.v[k][c] = self.saved.1[k][c] + self.a[k][c] * dt;
                }
            }
        }
        fn step_limits(&self) -> StepLimits {
            StepLimits::default()
        }
    }

    fn binary_angular_momentum_error<I: Integrator>(mut integ: I) -> f64 {
        let mut b = Binary::new();
        let l0 = b.angular_momentum();
        // ω_spring = √(2·400) ≈ 28: dt = 0.01 is ω dt ≈ 0.28, the stiff
        // regime of an SPH solid at its Courant limit, where the textbook
        // midpoint corrector's O(dt³) loss per step is largest.
        let mut worst: f64 = 0.0;
        for k in 0..5000 {
            integ.step(&mut b, k as f64 * 0.01, 0.01).unwrap();
            worst = worst.max((b.angular_momentum() - l0).abs() / l0.abs());
        }
        worst
    }

    #[test]
    fn both_schemes_conserve_angular_momentum_of_central_forces() {
        // Round-off only: 5 000 steps of sums of O(1) terms, 1e-12 is
        // ~5 000 ε with margin.
        let e = binary_angular_momentum_error(Leapfrog);
        assert!(e < 1e-12, "leapfrog |ΔL|/L = {e:e}");
        let e = binary_angular_momentum_error(MidpointRk2);
        assert!(e < 1e-12, "midpoint RK2 |ΔL|/L = {e:e}");
    }

    #[test]
    fn evaluation_counts() {
        let (_, _, n1) = run(Leapfrog, 0.1);
        let (_, _, n2) = run(MidpointRk2, 0.1);
        // (One evaluation before the first step.)
        assert_eq!(n1 - 1, Leapfrog.evaluations_per_step() * 63);
        assert_eq!(n2 - 1, MidpointRk2.evaluations_per_step() * (n1 - 1));
    }

    #[test]
    fn any_integrator_is_its_scheme_bit_for_bit() {
        // The enum only forwards: the same states, evaluations and names.
        for (any, (err, drift, n)) in [
            (AnyIntegrator::from(Leapfrog), run(Leapfrog, 0.05)),
            (AnyIntegrator::from(MidpointRk2), run(MidpointRk2, 0.05)),
        ] {
            let (e, d, m) = run(any, 0.05);
            assert_eq!((e.to_bits(), d.to_bits(), m), (err.to_bits(), drift.to_bits(), n), "{}", any.name());
        }
        assert_eq!(AnyIntegrator::from(Leapfrog).name(), Leapfrog.name());
        assert_eq!(AnyIntegrator::from(MidpointRk2).evaluations_per_step(), 2);
    }
}
