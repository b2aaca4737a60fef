//! A term's heating, metered: the work its pair forces do on the internal
//! energy, summed apart from the rest so that an energy budget can say how
//! much of a collision's kinetic energy the artificial viscosity took.

use super::{Finish, Own, OwnX2, Pair, PairTerm, PairX2, Particle};
use sped_kernels::Kernel;
use sped_math::lanes::{SymTensorx2, Vec3x2, f64x2};
use sped_math::{DVec3, Dimension, ParameterError, SymTensor};

/// The term `T`, unchanged, with the heating of its pair force reported as
/// [`Finish::dissipation`]: `Σ_j −½ m_j v_ij · f_ij`, `f_ij` the force per
/// unit mass of `j` the term adds to the pair (its share of `du_i/dt`,
/// which the energy rate already holds; the pair stress a term adds is
/// not metered). The system integrates `Σ_i m_i q_i` over the run as the
/// kicks do the energy (`SphSystem::dissipated_energy`).
///
/// ```
/// use sped_sph::terms::{ArtificialViscosity, Metered, PairTerm};
/// let visc = Metered(ArtificialViscosity::default());
/// assert!(visc.meters_heating() && !ArtificialViscosity::default().meters_heating());
/// ```
#[derive(Copy, Clone, Debug, PartialEq, Default)]
pub struct Metered<T>(pub T);

impl<T: PairTerm> PairTerm for Metered<T> {
    type Record = T::Record;
    type Setup = T::Setup;
    /// The term's own sums, and the heating.
    type Sum = (T::Sum, f64);
    type State = T::State;

    fn validate(&self) -> Result<(), ParameterError> {
        self.0.validate()
    }

    fn setup<D: Dimension, K: Kernel>(&self) -> T::Setup {
        self.0.setup::<D, K>()
    }

    fn needs_kernel_values(&self) -> bool {
        self.0.needs_kernel_values()
    }

    fn adds_pair_stress(&self, setup: &T::Setup) -> bool {
        self.0.adds_pair_stress(setup)
    }

    fn corrects_drift(&self) -> bool {
        self.0.corrects_drift()
    }

    fn meters_heating(&self) -> bool {
        true
    }

    fn initial_state(&self) -> T::State {
        self.0.initial_state()
    }

    #[inline(always)]
    fn record(&self, setup: &T::Setup, state: &T::State, particle: &Particle) -> T::Record {
        self.0.record(setup, state, particle)
    }

    #[inline(always)]
    fn state_rate(&self, setup: &T::Setup, state: &T::State, particle: &Particle) -> T::State {
        self.0.state_rate(setup, state, particle)
    }

    #[inline(always)]
    fn pair_stress<D: Dimension>(
        &self,
        setup: &T::Setup,
        i: &T::Record,
        j: &T::Record,
        pair: &Pair,
    ) -> Option<SymTensor> {
        self.0.pair_stress::<D>(setup, i, j, pair)
    }

    #[inline(always)]
    fn pair_stress_x2<D: Dimension>(
        &self,
        setup: &T::Setup,
        i: &T::Record,
        j: [&T::Record; 2],
        pair: &PairX2,
        t: &mut SymTensorx2,
    ) {
        self.0.pair_stress_x2::<D>(setup, i, j, pair, t);
    }

    #[inline(always)]
    fn pair<D: Dimension>(
        &self,
        setup: &T::Setup,
        i: &T::Record,
        j: &T::Record,
        own: &Own,
        pair: &Pair,
        force: &mut DVec3,
        sum: &mut Self::Sum,
    ) {
        let before = *force;
        self.0.pair::<D>(setup, i, j, own, pair, force, &mut sum.0);
        let added = *force - before;
        sum.1 -= 0.5 * pair.mass * pair.velocity.dot(added);
    }

    #[inline(always)]
    fn pair_x2<D: Dimension>(
        &self,
        setup: &T::Setup,
        i: &T::Record,
        j: [&T::Record; 2],
        own: &OwnX2,
        pair: &PairX2,
        force: &mut Vec3x2,
        sum: &mut [Self::Sum; 2],
    ) {
        let before = *force;
        let mut inner = [sum[0].0, sum[1].0];
        self.0.pair_x2::<D>(setup, i, j, own, pair, force, &mut inner);
        let added = *force - before;
        let heat = (f64x2::splat(0.5) * pair.mass * pair.velocity.dot(added)).to_array();
        sum[0] = (inner[0], sum[0].1 - heat[0]);
        sum[1] = (inner[1], sum[1].1 - heat[1]);
    }

    #[inline(always)]
    fn finish(&self, setup: &T::Setup, own: &Own, sum: [Self::Sum; 2], out: &mut Finish) {
        self.0.finish(setup, own, [sum[0].0, sum[1].0], out);
        out.dissipation += sum[0].1 + sum[1].1;
    }
}
