//! Balsara's switch (Balsara 1995, J. Comput. Phys. 121, 357; in the form of
//! Monaghan 2005, Rep. Prog. Phys. 68, 1703, §4.1): a decorator that scales
//! another term's pair force, meant for a viscosity, by the mean of the two
//! particles' `f = |∇·v| / (|∇·v| + |∇×v| + η c/h)`, so that the viscosity
//! acts in compression (`f → 1`) and fades in shear flow (`f → 0`), where it
//! would otherwise dissipate a rotating or sheared body's motion.

use super::{Finish, Own, OwnX2, Pair, PairTerm, PairX2, Particle};
use sped_kernels::Kernel;
use sped_math::lanes::{SymTensorx2, Vec3x2, f64x2, pack};
use sped_math::{DVec3, Dimension, ParameterError, SymTensor};

/// `η` of the switch's denominator: keeps `f` defined where the flow is at
/// rest (Balsara's `0.0001 c/h`).
const ETA: f64 = 1e-4;

/// Balsara's switch around the term `V` (e.g.
/// `Balsara(ArtificialViscosity::default())`): `V`'s pair force times
/// `(f_i + f_j)/2`; `V`'s pair stress, sums and finish as they are (the
/// signal speed keeps the unswitched viscosity's, the safe side).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Balsara<V>(pub V);

impl<V> Balsara<V> {
    /// The switch's value for a velocity gradient `∂v^α/∂x^β`, sound speed
    /// `c` and smoothing length `h` (in `[0, 1]`).
    pub fn switch(gradient: &sped_math::Tensor3, sound_speed: f64, smoothing_length: f64) -> f64 {
        let g = &gradient.m;
        let divergence = (g[0][0] + g[1][1] + g[2][2]).abs();
        let curl = DVec3::new(g[2][1] - g[1][2], g[0][2] - g[2][0], g[1][0] - g[0][1]).length();
        let floor = ETA * sound_speed / smoothing_length;
        let den = divergence + curl + floor;
        if den > 0.0 { divergence / den } else { 1.0 }
    }
}

impl<V: PairTerm> PairTerm for Balsara<V> {
    /// The switch `f` and the inner term's record.
    type Record = (f64, V::Record);
    type Setup = V::Setup;
    type Sum = V::Sum;
    type State = V::State;

    fn validate(&self) -> Result<(), ParameterError> {
        self.0.validate()
    }

    fn setup<D: Dimension, K: Kernel>(&self) -> V::Setup {
        self.0.setup::<D, K>()
    }

    fn needs_kernel_values(&self) -> bool {
        self.0.needs_kernel_values()
    }

    fn adds_pair_stress(&self, setup: &V::Setup) -> bool {
        self.0.adds_pair_stress(setup)
    }

    fn corrects_drift(&self) -> bool {
        self.0.corrects_drift()
    }

    fn meters_heating(&self) -> bool {
        self.0.meters_heating()
    }

    fn initial_state(&self) -> V::State {
        self.0.initial_state()
    }

    #[inline(always)]
    fn record(&self, setup: &V::Setup, state: &V::State, p: &Particle) -> (f64, V::Record) {
        (Self::switch(&p.velocity_gradient, p.sound_speed, p.smoothing_length), self.0.record(setup, state, p))
    }

    #[inline(always)]
    fn state_rate(&self, setup: &V::Setup, state: &V::State, p: &Particle) -> V::State {
        self.0.state_rate(setup, state, p)
    }

    #[inline(always)]
    fn pair_stress<D: Dimension>(
        &self,
        setup: &V::Setup,
        i: &Self::Record,
        j: &Self::Record,
        pair: &Pair,
    ) -> Option<SymTensor> {
        self.0.pair_stress::<D>(setup, &i.1, &j.1, pair)
    }

    #[inline(always)]
    fn pair_stress_x2<D: Dimension>(
        &self,
        setup: &V::Setup,
        i: &Self::Record,
        j: [&Self::Record; 2],
        pair: &PairX2,
        t: &mut SymTensorx2,
    ) {
        self.0.pair_stress_x2::<D>(setup, &i.1, [&j[0].1, &j[1].1], pair, t);
    }

    #[inline(always)]
    fn pair<D: Dimension>(
        &self,
        setup: &V::Setup,
        i: &Self::Record,
        j: &Self::Record,
        own: &Own,
        pair: &Pair,
        force: &mut DVec3,
        sum: &mut V::Sum,
    ) {
        let mut inner = DVec3::ZERO;
        self.0.pair::<D>(setup, &i.1, &j.1, own, pair, &mut inner, sum);
        *force += inner * (0.5 * (i.0 + j.0));
    }

    #[inline(always)]
    fn pair_x2<D: Dimension>(
        &self,
        setup: &V::Setup,
        i: &Self::Record,
        j: [&Self::Record; 2],
        own: &OwnX2,
        pair: &PairX2,
        force: &mut Vec3x2,
        sum: &mut [V::Sum; 2],
    ) {
        let mut inner = Vec3x2::ZERO;
        self.0.pair_x2::<D>(setup, &i.1, [&j[0].1, &j[1].1], own, pair, &mut inner, sum);
        *force += inner * (f64x2::splat(0.5) * (f64x2::splat(i.0) + pack(j[0].0, j[1].0)));
    }

    #[inline(always)]
    fn finish(&self, setup: &V::Setup, own: &Own, sum: [V::Sum; 2], out: &mut Finish) {
        self.0.finish(setup, own, sum, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_switch_reads_divergence_against_curl() {
        let (c, h) = (100.0, 1.0);
        let compression = sped_math::Tensor3 { m: [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]] };
        let rotation = sped_math::Tensor3 { m: [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]] };
        let f = Balsara::<()>::switch(&compression, c, h);
        assert!((f - 3.0 / (3.0 + ETA * c / h)).abs() < 1e-15, "{f}");
        assert_eq!(Balsara::<()>::switch(&rotation, c, h), 0.0);
        // At rest the η term keeps it defined (0), and with c = 0 too.
        assert_eq!(Balsara::<()>::switch(&sped_math::Tensor3::ZERO, c, h), 0.0);
        assert_eq!(Balsara::<()>::switch(&sped_math::Tensor3::ZERO, 0.0, h), 1.0);
    }
}
