//! A material: an equation of state and a rheology, applied to one
//! contiguous range of particles.

use sped_eos::EquationOfState;
use sped_rheology::Rheology;

/// One material of a scene. Particles carry its index; the core keeps each
/// material's particles contiguous and evaluates its models over that range
/// with static dispatch.
#[derive(Clone, Debug)]
pub struct Material<E, R> {
    /// Name for reports and snapshots.
    pub name: String,
    /// Equation of state.
    pub eos: E,
    /// Stress model.
    pub rheology: R,
}

impl<E: EquationOfState, R: Rheology> Material<E, R> {
    /// A material from its models.
    pub fn new(name: impl Into<String>, eos: E, rheology: R) -> Self {
        Self { name: name.into(), eos, rheology }
    }

    /// Longitudinal signal speed `c_L = sqrt(c² + 4μ/(3ρ))` for an EOS sound
    /// speed `c` at density `ρ`.
    #[inline(always)]
    pub fn longitudinal_speed(&self, sound_speed: f64, density: f64) -> f64 {
        (sound_speed * sound_speed + 4.0 * self.rheology.shear_modulus() / (3.0 * density)).sqrt()
    }

    /// The longitudinal signal speed of one particle's time step: as
    /// [`Material::longitudinal_speed`] with the shear modulus the rheology
    /// counts at the particle's EOS `pressure`, `energy` and `state`
    /// ([`Rheology::signal_shear_modulus`]: none where the yield stress is
    /// zero).
    #[inline(always)]
    pub fn signal_speed(&self, sound_speed: f64, density: f64, pressure: f64, energy: f64, state: &R::State) -> f64 {
        let mu = self.rheology.signal_shear_modulus(pressure, energy, state);
        (sound_speed * sound_speed + 4.0 * mu / (3.0 * density)).sqrt()
    }
}
