//! A solid: Hooke's law, a yield criterion and a fracture model composed.

use crate::fracture::{FractureModel, NoFracture};
use crate::strength::{Unlimited, YieldCriterion};
use crate::{HookeElastic, Rheology, StressInput, StressResponse};
use sped_math::SymTensor;

/// Hooke's law ([`HookeElastic`]) with a yield criterion `Y` and a fracture
/// model `F`, each optional and zero-cost when absent
/// ([`Unlimited`], [`NoFracture`]):
///
/// 1. damage `D` from the state;
/// 2. the stored deviatoric stress is returned to the yield surface,
///    `S → min(Y(P, u, D)/sqrt(J2), 1) S`;
/// 3. the stress transmitted is `(1 − D) P` for `P < 0` (a damaged particle
///    cannot hold tension) and `(1 − D) S` — unless `Y` carries the damage
///    itself (Collins + friction, friction), where `S` is transmitted as
///    limited so that damaged rock keeps its friction (Jutzi 2015);
/// 4. flaws activate and damage grows under that stress;
/// 5. `dS/dt` from Hooke's law with the Jaumann terms.
///
/// The seed's rock is `Solid<Collins, BenzAsphaug>`; a granular pile is
/// `Solid<Friction, NoFracture>`.
///
/// ```
/// use sped_rheology::{BenzAsphaug, Collins, HookeElastic, NoFracture, Rheology, Solid, VonMises};
/// // The seed's rock and a plastic metal; the names say what runs.
/// let rock = Solid::new(HookeElastic::new(22.7e9)?, Collins::sugiura_basalt(), BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, 9.0)?);
/// assert_eq!(rock.name(), "hooke+yield+fracture");
/// let metal = Solid::new(HookeElastic::new(26e9)?, VonMises::new(3e8)?, NoFracture);
/// assert_eq!(metal.name(), "hooke+yield");
/// // Without fracture the per-particle state is `()`: no memory.
/// assert_eq!(std::mem::size_of::<<Solid<VonMises, NoFracture> as Rheology>::State>(), 0);
/// # Ok::<(), sped_rheology::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Solid<Y = Unlimited, F = NoFracture> {
    /// Elasticity.
    pub hooke: HookeElastic,
    /// Yield criterion.
    pub yield_criterion: Y,
    /// Fracture model.
    pub fracture: F,
}

impl<Y: YieldCriterion, F: FractureModel> Solid<Y, F> {
    /// Compose the three models.
    pub fn new(hooke: HookeElastic, yield_criterion: Y, fracture: F) -> Self {
        Self { hooke, yield_criterion, fracture }
    }

    /// The radial return (Wilkins 1964): `S → min(Y/sqrt(J2), 1) S`, with
    /// `Y = Y(P, u, D)` clamped at zero. The result satisfies
    /// `sqrt(J2) ≤ Y` to a few rounding errors.
    #[inline(always)]
    fn return_stress_with_damage(&self, pressure: f64, energy: f64, damage: f64, stress: &mut SymTensor) {
        if Y::LIMITS && self.yield_criterion.limits() {
            let y = self.yield_criterion.yield_stress(pressure, energy, damage).max(0.0);
            let j2 = stress.j2();
            if j2 > y * y {
                *stress = *stress * (y / j2.sqrt());
            }
        }
    }
}

impl<Y: YieldCriterion, F: FractureModel> Rheology for Solid<Y, F> {
    fn stable_name() -> String {
        format!("solid({}, {})", Y::NAME, F::stable_name())
    }
    type State = F::State;

    fn shear_modulus(&self) -> f64 {
        self.hooke.shear_modulus()
    }

    #[inline(always)]
    fn evaluate(
        &self,
        input: &StressInput,
        stress: &mut SymTensor,
        state: &mut F::State,
        rate: &mut F::State,
    ) -> StressResponse {
        let fracture = F::ACTIVE && self.fracture.active();
        let damage = if fracture { self.fracture.damage(state) } else { 0.0 };
        self.return_stress_with_damage(input.pressure, input.energy, damage, stress);
        let mut pressure = input.pressure;
        let mut deviatoric = *stress;
        if fracture {
            if pressure < 0.0 {
                pressure *= 1.0 - damage;
            }
            if !self.yield_criterion.damage_in_strength() {
                deviatoric = deviatoric * (1.0 - damage);
            }
            self.fracture.grow(input, pressure, &deviatoric, damage, state, rate);
        }
        StressResponse { pressure, deviatoric_stress: deviatoric, stress_rate: self.hooke.stress_rate(input, stress) }
    }

    #[inline(always)]
    fn signal_shear_modulus(&self, pressure: f64, energy: f64, state: &F::State) -> f64 {
        if Y::LIMITS && self.yield_criterion.limits() {
            let damage = if F::ACTIVE && self.fracture.active() { self.fracture.damage(state) } else { 0.0 };
            if self.yield_criterion.yield_stress(pressure, energy, damage) <= 0.0 {
                return 0.0;
            }
        }
        self.hooke.shear_modulus()
    }

    const RETURNS_STRESS: bool = Y::LIMITS;

    #[inline(always)]
    fn return_stress(&self, pressure: f64, energy: f64, state: &F::State, stress: &mut SymTensor) {
        let damage = if F::ACTIVE && self.fracture.active() { self.fracture.damage(state) } else { 0.0 };
        self.return_stress_with_damage(pressure, energy, damage, stress);
    }

    fn name(&self) -> &'static str {
        match (F::ACTIVE && self.fracture.active(), Y::LIMITS && self.yield_criterion.limits()) {
            (false, false) => "hooke",
            (false, true) => "hooke+yield",
            (true, false) => "hooke+fracture",
            (true, true) => "hooke+yield+fracture",
        }
    }
}
