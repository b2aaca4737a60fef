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

    /// [`Material::longitudinal_speed`] and [`Material::signal_speed`]
    /// together, the same values bit for bit, with the square root and
    /// the division done once where the rheology counts its full shear
    /// modulus (every particle with strength).
    #[inline(always)]
    pub fn speeds(&self, sound_speed: f64, density: f64, pressure: f64, energy: f64, state: &R::State) -> (f64, f64) {
        let longitudinal = self.longitudinal_speed(sound_speed, density);
        let mu = self.rheology.signal_shear_modulus(pressure, energy, state);
        let signal = if mu == self.rheology.shear_modulus() {
            longitudinal
        } else {
            (sound_speed * sound_speed + 4.0 * mu / (3.0 * density)).sqrt()
        };
        (longitudinal, signal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped_eos::{Tillotson, TillotsonParameters};
    use sped_rheology::{BenzAsphaug, Collins, DamageState, HookeElastic, Solid, Weibull};

    #[test]
    fn speeds_equal_the_two_speeds_bit_for_bit() {
        let rock = Solid::new(
            HookeElastic::new(22.7e9).expect("valid"),
            Collins::sugiura_basalt(),
            BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, Weibull::BASALT.m).expect("valid"),
        );
        let mat = Material::new("basalt", Tillotson::new(TillotsonParameters::BASALT).expect("valid"), rock);
        // Intact rock (full shear modulus: one root) and fully damaged rock
        // at zero pressure (no strength: c alone), in and out of tension.
        for state in [DamageState::default(), DamageState::fully_damaged()] {
            for (rho, u) in [(2700.0, 0.0), (2900.0, 1e5), (2500.0, 1e6)] {
                let eos = mat.eos.evaluate(rho, u);
                let (cl, cs) = mat.speeds(eos.sound_speed, rho, eos.pressure, u, &state);
                assert_eq!(cl.to_bits(), mat.longitudinal_speed(eos.sound_speed, rho).to_bits());
                assert_eq!(cs.to_bits(), mat.signal_speed(eos.sound_speed, rho, eos.pressure, u, &state).to_bits());
            }
        }
        let (p, c) = (0.0, 3000.0);
        let (cl, cs) = mat.speeds(c, 2700.0, p, 0.0, &DamageState::fully_damaged());
        assert!(cl > c);
        assert_eq!(cs, c, "no strength at zero pressure when fully damaged: no shear wave");
    }
}
