//! Terms of the right-hand side beside the stress divergence: artificial
//! viscosity, artificial stress, XSPH, and whatever a user adds.
//!
//! A term is a model ([`PairTerm`]): what it keeps of each particle for
//! its neighbours to read (its [`PairTerm::Record`], written at the end of
//! pass 1), what it carries of each particle from step to step and evolves
//! in time (its [`PairTerm::State`]: [`MorrisMonaghan`]'s `α`), what it adds
//! per pair in pass 2 (to the pair's stress before the
//! product with the kernel gradient, to the pair's force, or to sums of its
//! own), and how it finishes each particle (the signal speed of the Courant
//! limit, the drift velocity). Terms are composed at compile time: `()` is
//! no term, a tuple adds its members in order, `Option<T>` switches a term
//! at run time (the scene files' choice), and a decorator such as
//! [`Balsara`] wraps another term. A scene without a term carries nothing
//! of it: its record is `()` and its pair code is compiled away.
//!
//! The pair methods come in two forms: a scalar one (`pair`,
//! `pair_stress`), the term as the paper writes it, and a two-lane one
//! (`pair_x2`, `pair_stress_x2`) for two neighbours at once
//! ([`sped_math::lanes`]). The two-lane form defaults to the scalar one lane
//! by lane; a term overrides it where lane arithmetic pays (every term here
//! does), and its two lanes must each equal the scalar form bit for bit.
//!
//! What pass 2 does with a pair, in order (the scheme in
//! `system/passes.rs`): the stress divergence's pair stress `t`
//! (`σ_i/ρ_i² + σ_j/ρ_j²`, zero in the consistent form), plus every term's
//! pair stress; the force `f = t · ∇_i W_ij`, plus every term's pair force;
//! then `dv_i/dt += m_j f` and `du_i/dt −= ½ m_j v_ij · f`, so each force a
//! term adds does its work on the internal energy as the stress does.

mod artificial_stress;
mod balsara;
mod metered;
mod morris_monaghan;
mod viscosity;
mod xsph;

pub use artificial_stress::{ArtificialStress, artificial_stress};
pub use balsara::Balsara;
pub use metered::Metered;
pub use morris_monaghan::{MorrisMonaghan, ViscosityAlpha};
pub use viscosity::ArtificialViscosity;
pub use xsph::Xsph;

use sped_kernels::Kernel;
use sped_math::lanes::{SymTensorx2, Vec3x2, f64x2};
use sped_math::{DVec3, Dimension, ModelState, ParameterError, SymTensor, Tensor3};
use std::fmt::Debug;

/// The standard terms, switched by [`crate::SphConfig`]'s `viscosity`,
/// `artificial_stress` and `xsph` (what `sped_core::SimulationBuilder` uses
/// unless given terms of its own).
pub type StandardTerms = (Option<ArtificialViscosity>, Option<ArtificialStress>, Option<Xsph>);

/// The standard terms as a configuration switches them.
pub fn standard_terms(config: &crate::SphConfig) -> StandardTerms {
    (config.viscosity, config.artificial_stress, config.xsph.map(|epsilon| Xsph { epsilon }))
}

/// A particle at the end of pass 1, after its EOS and rheology: what a term
/// may keep of it in its record.
#[derive(Copy, Clone, Debug)]
pub struct Particle {
    /// Density `ρ`.
    pub density: f64,
    /// Pressure of the rheology's response (`P`).
    pub pressure: f64,
    /// EOS sound speed `c`.
    pub sound_speed: f64,
    /// Smoothing length `h`.
    pub smoothing_length: f64,
    /// Total stress `σ = −P δ + S`.
    pub stress: SymTensor,
    /// Velocity gradient `∂v^α/∂x^β` (corrected as the configuration says).
    pub velocity_gradient: Tensor3,
}

/// Particle `i` of a pair, as pass 2 reads it.
#[derive(Copy, Clone, Debug)]
pub struct Own {
    /// `ρ_i`.
    pub density: f64,
    /// `c_i`.
    pub sound_speed: f64,
    /// `h_i`.
    pub smoothing_length: f64,
}

/// [`Own`] in both lanes.
#[derive(Copy, Clone, Debug)]
pub struct OwnX2 {
    /// `ρ_i`.
    pub density: f64x2,
    /// `c_i`.
    pub sound_speed: f64x2,
    /// `h_i`.
    pub smoothing_length: f64x2,
}

impl OwnX2 {
    /// Both lanes from one particle.
    #[inline(always)]
    pub fn splat(own: &Own) -> Self {
        Self {
            density: f64x2::splat(own.density),
            sound_speed: f64x2::splat(own.sound_speed),
            smoothing_length: f64x2::splat(own.smoothing_length),
        }
    }

    /// Lane `k` (both lanes hold the same particle).
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Own {
        Own {
            density: self.density.to_array()[k],
            sound_speed: self.sound_speed.to_array()[k],
            smoothing_length: self.smoothing_length.to_array()[k],
        }
    }
}

/// One interacting pair `i, j` as pass 2 sees it.
#[derive(Copy, Clone, Debug)]
pub struct Pair {
    /// `x_ij = x_i − x_j` (minimum image in periodic boxes).
    pub separation: DVec3,
    /// `|x_ij|²`.
    pub distance_squared: f64,
    /// `∇_i W_ij` at `h̄_ij`, as the momentum equation uses it (corrected
    /// with [`crate::KernelCorrection::Full`]).
    pub gradient: DVec3,
    /// `W(|x_ij|, h̄_ij)` (meaningful when some term asks for kernel values:
    /// [`PairTerm::needs_kernel_values`]).
    pub kernel: f64,
    /// `h̄_ij = (h_i + h_j)/2`.
    pub smoothing_length: f64,
    /// `v_ij = v_i − v_j`.
    pub velocity: DVec3,
    /// `m_j`.
    pub mass: f64,
    /// `ρ_j`.
    pub density: f64,
    /// `c_j`.
    pub sound_speed: f64,
}

/// Two pairs of one particle, one per lane.
#[derive(Copy, Clone, Debug)]
pub struct PairX2 {
    /// `x_ij`.
    pub separation: Vec3x2,
    /// `|x_ij|²`.
    pub distance_squared: f64x2,
    /// `∇_i W_ij`.
    pub gradient: Vec3x2,
    /// `W_ij`.
    pub kernel: f64x2,
    /// `h̄_ij`.
    pub smoothing_length: f64x2,
    /// `v_ij`.
    pub velocity: Vec3x2,
    /// `m_j`.
    pub mass: f64x2,
    /// `ρ_j`.
    pub density: f64x2,
    /// `c_j`.
    pub sound_speed: f64x2,
}

impl PairX2 {
    /// Lane `k`.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Pair {
        let s = |x: f64x2| x.to_array()[k];
        Pair {
            separation: self.separation.lanes()[k],
            distance_squared: s(self.distance_squared),
            gradient: self.gradient.lanes()[k],
            kernel: s(self.kernel),
            smoothing_length: s(self.smoothing_length),
            velocity: self.velocity.lanes()[k],
            mass: s(self.mass),
            density: s(self.density),
            sound_speed: s(self.sound_speed),
        }
    }
}

/// What the terms give a particle at the end of pass 2, beside its
/// acceleration and energy rate.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Finish {
    /// The signal speed of the Courant limit `dt ≤ C h / v_sig` (starts at
    /// the material's longitudinal speed; viscosity adds its own).
    pub signal_speed: f64,
    /// A correction to the drift velocity `dx/dt = v + δv` (XSPH).
    pub drift: DVec3,
    /// `du/dt` (starts at the stress's and the pair forces' work; a term
    /// that heats outside its force, such as conduction, adds to it).
    pub energy_rate: f64,
    /// The share of `energy_rate` that metered terms' forces do ([`Metered`]:
    /// the artificial viscosity's heating in an energy budget); reported,
    /// never added to the energy again.
    pub dissipation: f64,
}

/// A term of the right-hand side (see the module documentation).
///
/// Every method but [`PairTerm::setup`] has a default that adds nothing,
/// so a term implements only what it contributes.
pub trait PairTerm: Clone + Debug + Send + Sync + 'static {
    /// What the term keeps of each particle for its neighbours (`()` for
    /// nothing).
    type Record: Copy + Debug + Default + Send + Sync;
    /// Constants of the term for one scene's dimension and kernel, computed
    /// once per evaluation.
    type Setup: Copy + Debug + Send + Sync;
    /// What the term sums over one particle's pairs (per lane).
    type Sum: Copy + Debug + Default;
    /// What the term carries of each particle from step to step and evolves
    /// in time (`()` for nothing; a time-dependent viscosity's `α`): the
    /// system stores it beside the particles, integrates it with
    /// [`PairTerm::state_rate`] as it does the rheology's state, and keeps
    /// it in checkpoints.
    type State: ModelState;

    /// Check the parameters (the builder calls this before the first step).
    fn validate(&self) -> Result<(), ParameterError> {
        Ok(())
    }

    /// The constants for dimension `D` and kernel `K`.
    fn setup<D: Dimension, K: Kernel>(&self) -> Self::Setup;

    /// True when the pairs must carry kernel values ([`Pair::kernel`]).
    fn needs_kernel_values(&self) -> bool {
        false
    }

    /// True when the term adds pair stress (so the consistent form, whose
    /// stress divergence adds none, still forms `t · ∇W`).
    fn adds_pair_stress(&self, _setup: &Self::Setup) -> bool {
        false
    }

    /// True when the term corrects the drift velocity ([`Finish::drift`]).
    fn corrects_drift(&self) -> bool {
        false
    }

    /// True when the term reports its heating ([`Finish::dissipation`],
    /// [`Metered`]), so that the system sums it.
    fn meters_heating(&self) -> bool {
        false
    }

    /// The state every particle starts with.
    fn initial_state(&self) -> Self::State {
        Self::State::default()
    }

    /// The record of one particle (end of pass 1), from its state and what
    /// pass 1 found.
    #[inline(always)]
    fn record(&self, _setup: &Self::Setup, _state: &Self::State, _particle: &Particle) -> Self::Record {
        Self::Record::default()
    }

    /// The time derivative of the particle's state (end of pass 1).
    #[inline(always)]
    fn state_rate(&self, _setup: &Self::Setup, _state: &Self::State, _particle: &Particle) -> Self::State {
        Self::State::default()
    }

    /// The pair stress the term adds to `σ_i/ρ_i² + σ_j/ρ_j²` (`None`: none).
    #[inline(always)]
    fn pair_stress<D: Dimension>(
        &self,
        _setup: &Self::Setup,
        _i: &Self::Record,
        _j: &Self::Record,
        _pair: &Pair,
    ) -> Option<SymTensor> {
        None
    }

    /// [`PairTerm::pair_stress`] on two lanes, added to `t`.
    #[inline(always)]
    fn pair_stress_x2<D: Dimension>(
        &self,
        setup: &Self::Setup,
        i: &Self::Record,
        j: [&Self::Record; 2],
        pair: &PairX2,
        t: &mut SymTensorx2,
    ) {
        let (p0, p1) = (pair.lane(0), pair.lane(1));
        if let (Some(a), Some(b)) =
            (self.pair_stress::<D>(setup, i, j[0], &p0), self.pair_stress::<D>(setup, i, j[1], &p1))
        {
            *t += SymTensorx2::new(&a, &b);
        }
    }

    /// The term's share of a pair: a force per unit mass of `j` added to
    /// `force` (it then does its work on `du_i/dt`), and its own sums.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn pair<D: Dimension>(
        &self,
        _setup: &Self::Setup,
        _i: &Self::Record,
        _j: &Self::Record,
        _own: &Own,
        _pair: &Pair,
        _force: &mut DVec3,
        _sum: &mut Self::Sum,
    ) {
    }

    /// [`PairTerm::pair`] on two lanes.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn pair_x2<D: Dimension>(
        &self,
        setup: &Self::Setup,
        i: &Self::Record,
        j: [&Self::Record; 2],
        own: &OwnX2,
        pair: &PairX2,
        force: &mut Vec3x2,
        sum: &mut [Self::Sum; 2],
    ) {
        let mut f = force.lanes();
        let [s0, s1] = sum;
        self.pair::<D>(setup, i, j[0], &own.lane(0), &pair.lane(0), &mut f[0], s0);
        self.pair::<D>(setup, i, j[1], &own.lane(1), &pair.lane(1), &mut f[1], s1);
        *force = Vec3x2::new(f[0], f[1]);
    }

    /// The particle's outputs from its sums over its pairs (both lanes).
    #[inline(always)]
    fn finish(&self, _setup: &Self::Setup, _own: &Own, _sum: [Self::Sum; 2], _out: &mut Finish) {}
}

/// No term.
impl PairTerm for () {
    type Record = ();
    type Setup = ();
    type Sum = ();
    type State = ();

    #[inline(always)]
    fn setup<D: Dimension, K: Kernel>(&self) {}

    #[inline(always)]
    fn pair_stress_x2<D: Dimension>(&self, _: &(), _: &(), _: [&(); 2], _: &PairX2, _: &mut SymTensorx2) {}

    #[inline(always)]
    fn pair_x2<D: Dimension>(
        &self,
        _: &(),
        _: &(),
        _: [&(); 2],
        _: &OwnX2,
        _: &PairX2,
        _: &mut Vec3x2,
        _: &mut [(); 2],
    ) {
    }
}

/// A term switched at run time: `None` adds nothing (its record is still
/// stored, as `T::Record::default()`).
impl<T: PairTerm> PairTerm for Option<T> {
    type Record = T::Record;
    type Setup = Option<T::Setup>;
    type Sum = T::Sum;
    type State = T::State;

    fn validate(&self) -> Result<(), ParameterError> {
        self.as_ref().map_or(Ok(()), T::validate)
    }

    fn setup<D: Dimension, K: Kernel>(&self) -> Self::Setup {
        self.as_ref().map(T::setup::<D, K>)
    }

    fn needs_kernel_values(&self) -> bool {
        self.as_ref().is_some_and(T::needs_kernel_values)
    }

    fn adds_pair_stress(&self, setup: &Self::Setup) -> bool {
        matches!((self, setup), (Some(t), Some(s)) if t.adds_pair_stress(s))
    }

    fn corrects_drift(&self) -> bool {
        self.as_ref().is_some_and(T::corrects_drift)
    }

    fn meters_heating(&self) -> bool {
        self.as_ref().is_some_and(T::meters_heating)
    }

    fn initial_state(&self) -> T::State {
        self.as_ref().map(T::initial_state).unwrap_or_default()
    }

    #[inline(always)]
    fn record(&self, setup: &Self::Setup, state: &T::State, particle: &Particle) -> T::Record {
        match (self, setup) {
            (Some(t), Some(s)) => t.record(s, state, particle),
            _ => T::Record::default(),
        }
    }

    #[inline(always)]
    fn state_rate(&self, setup: &Self::Setup, state: &T::State, particle: &Particle) -> T::State {
        match (self, setup) {
            (Some(t), Some(s)) => t.state_rate(s, state, particle),
            _ => T::State::default(),
        }
    }

    #[inline(always)]
    fn pair_stress<D: Dimension>(
        &self,
        setup: &Self::Setup,
        i: &T::Record,
        j: &T::Record,
        pair: &Pair,
    ) -> Option<SymTensor> {
        match (self, setup) {
            (Some(t), Some(s)) => t.pair_stress::<D>(s, i, j, pair),
            _ => None,
        }
    }

    #[inline(always)]
    fn pair_stress_x2<D: Dimension>(
        &self,
        setup: &Self::Setup,
        i: &T::Record,
        j: [&T::Record; 2],
        pair: &PairX2,
        t: &mut SymTensorx2,
    ) {
        if let (Some(term), Some(s)) = (self, setup) {
            term.pair_stress_x2::<D>(s, i, j, pair, t);
        }
    }

    #[inline(always)]
    fn pair<D: Dimension>(
        &self,
        setup: &Self::Setup,
        i: &T::Record,
        j: &T::Record,
        own: &Own,
        pair: &Pair,
        force: &mut DVec3,
        sum: &mut T::Sum,
    ) {
        if let (Some(t), Some(s)) = (self, setup) {
            t.pair::<D>(s, i, j, own, pair, force, sum);
        }
    }

    #[inline(always)]
    fn pair_x2<D: Dimension>(
        &self,
        setup: &Self::Setup,
        i: &T::Record,
        j: [&T::Record; 2],
        own: &OwnX2,
        pair: &PairX2,
        force: &mut Vec3x2,
        sum: &mut [T::Sum; 2],
    ) {
        if let (Some(t), Some(s)) = (self, setup) {
            t.pair_x2::<D>(s, i, j, own, pair, force, sum);
        }
    }

    #[inline(always)]
    fn finish(&self, setup: &Self::Setup, own: &Own, sum: [T::Sum; 2], out: &mut Finish) {
        if let (Some(t), Some(s)) = (self, setup) {
            t.finish(s, own, sum, out);
        }
    }
}

/// Tuples of terms: each member in order.
macro_rules! tuple_terms {
    ($($t:ident $k:tt),+) => {
        impl<$($t: PairTerm),+> PairTerm for ($($t,)+) {
            type Record = ($($t::Record,)+);
            type Setup = ($($t::Setup,)+);
            type Sum = ($($t::Sum,)+);
            type State = ($($t::State,)+);

            fn validate(&self) -> Result<(), ParameterError> {
                $(self.$k.validate()?;)+
                Ok(())
            }

            fn setup<D: Dimension, K: Kernel>(&self) -> Self::Setup {
                ($(self.$k.setup::<D, K>(),)+)
            }

            fn needs_kernel_values(&self) -> bool {
                false $(|| self.$k.needs_kernel_values())+
            }

            fn adds_pair_stress(&self, setup: &Self::Setup) -> bool {
                false $(|| self.$k.adds_pair_stress(&setup.$k))+
            }

            fn corrects_drift(&self) -> bool {
                false $(|| self.$k.corrects_drift())+
            }

            fn meters_heating(&self) -> bool {
                false $(|| self.$k.meters_heating())+
            }

            fn initial_state(&self) -> Self::State {
                ($(self.$k.initial_state(),)+)
            }

            #[inline(always)]
            fn record(&self, setup: &Self::Setup, state: &Self::State, particle: &Particle) -> Self::Record {
                ($(self.$k.record(&setup.$k, &state.$k, particle),)+)
            }

            #[inline(always)]
            fn state_rate(&self, setup: &Self::Setup, state: &Self::State, particle: &Particle) -> Self::State {
                ($(self.$k.state_rate(&setup.$k, &state.$k, particle),)+)
            }

            #[inline(always)]
            fn pair_stress<D: Dimension>(&self, setup: &Self::Setup, i: &Self::Record, j: &Self::Record, pair: &Pair) -> Option<SymTensor> {
                let mut total: Option<SymTensor> = None;
                $(
                    if let Some(s) = self.$k.pair_stress::<D>(&setup.$k, &i.$k, &j.$k, pair) {
                        total = Some(match total { Some(t) => t + s, None => s });
                    }
                )+
                total
            }

            #[inline(always)]
            fn pair_stress_x2<D: Dimension>(
                &self,
                setup: &Self::Setup,
                i: &Self::Record,
                j: [&Self::Record; 2],
                pair: &PairX2,
                t: &mut SymTensorx2,
            ) {
                $(self.$k.pair_stress_x2::<D>(&setup.$k, &i.$k, [&j[0].$k, &j[1].$k], pair, t);)+
            }

            #[inline(always)]
            fn pair<D: Dimension>(
                &self,
                setup: &Self::Setup,
                i: &Self::Record,
                j: &Self::Record,
                own: &Own,
                pair: &Pair,
                force: &mut DVec3,
                sum: &mut Self::Sum,
            ) {
                $(self.$k.pair::<D>(&setup.$k, &i.$k, &j.$k, own, pair, force, &mut sum.$k);)+
            }

            #[inline(always)]
            fn pair_x2<D: Dimension>(
                &self,
                setup: &Self::Setup,
                i: &Self::Record,
                j: [&Self::Record; 2],
                own: &OwnX2,
                pair: &PairX2,
                force: &mut Vec3x2,
                sum: &mut [Self::Sum; 2],
            ) {
                $(
                    let mut lanes = [sum[0].$k, sum[1].$k];
                    self.$k.pair_x2::<D>(&setup.$k, &i.$k, [&j[0].$k, &j[1].$k], own, pair, force, &mut lanes);
                    (sum[0].$k, sum[1].$k) = (lanes[0], lanes[1]);
                )+
            }

            #[inline(always)]
            fn finish(&self, setup: &Self::Setup, own: &Own, sum: [Self::Sum; 2], out: &mut Finish) {
                $(self.$k.finish(&setup.$k, own, [sum[0].$k, sum[1].$k], out);)+
            }
        }
    };
}

tuple_terms!(A 0);
tuple_terms!(A 0, B 1);
tuple_terms!(A 0, B 1, C 2);
tuple_terms!(A 0, B 1, C 2, E 3);
tuple_terms!(A 0, B 1, C 2, E 3, F 4);

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use sped_kernels::CubicSpline;
    use sped_math::D3;
    use sped_math::lanes::pack;

    fn vec3() -> impl Strategy<Value = DVec3> {
        (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    fn tensor() -> impl Strategy<Value = SymTensor> {
        prop::array::uniform6(-1e3..1e3f64).prop_map(|[xx, yy, zz, xy, xz, yz]| SymTensor { xx, yy, zz, xy, xz, yz })
    }

    prop_compose! {
        fn pair()(separation in vec3(), gradient in vec3(), velocity in vec3(), kernel in 0.0..2.0f64,
                  smoothing_length in 0.1..2.0f64, mass in 0.1..10.0f64, density in 500.0..5000.0f64,
                  sound_speed in 1.0..5000.0f64) -> Pair {
            Pair { separation, distance_squared: separation.length_squared(), gradient, kernel,
                   smoothing_length, velocity, mass, density, sound_speed }
        }
    }

    fn x2(a: &Pair, b: &Pair) -> PairX2 {
        PairX2 {
            separation: Vec3x2::new(a.separation, b.separation),
            distance_squared: pack(a.distance_squared, b.distance_squared),
            gradient: Vec3x2::new(a.gradient, b.gradient),
            kernel: pack(a.kernel, b.kernel),
            smoothing_length: pack(a.smoothing_length, b.smoothing_length),
            velocity: Vec3x2::new(a.velocity, b.velocity),
            mass: pack(a.mass, b.mass),
            density: pack(a.density, b.density),
            sound_speed: pack(a.sound_speed, b.sound_speed),
        }
    }

    fn bits(v: DVec3) -> [u64; 3] {
        [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
    }

    /// Each lane of the two-lane form is the scalar form bit for bit: the
    /// pair stress, the force, and what finishes the particle.
    fn lanes_equal_scalar<T: PairTerm>(term: &T, records: [T::Record; 3], pairs: [Pair; 2], own: Own, force: [DVec3; 2])
    where
        T::Sum: PartialEq,
    {
        let setup = term.setup::<D3, CubicSpline>();
        let [ri, r0, r1] = records;
        let two = x2(&pairs[0], &pairs[1]);
        let mut t = SymTensorx2::ZERO;
        term.pair_stress_x2::<D3>(&setup, &ri, [&r0, &r1], &two, &mut t);
        let mut f2 = Vec3x2::new(force[0], force[1]);
        let mut sums = [T::Sum::default(); 2];
        term.pair_x2::<D3>(&setup, &ri, [&r0, &r1], &OwnX2::splat(&own), &two, &mut f2, &mut sums);
        for (k, rj) in [r0, r1].iter().enumerate() {
            // (Added to zero as the two-lane form adds it to `t`.)
            let scalar =
                SymTensor::ZERO + term.pair_stress::<D3>(&setup, &ri, rj, &pairs[k]).unwrap_or(SymTensor::ZERO);
            let lane = |x: f64x2| x.to_array()[k];
            let got = SymTensor {
                xx: lane(t.xx),
                yy: lane(t.yy),
                zz: lane(t.zz),
                xy: lane(t.xy),
                xz: lane(t.xz),
                yz: lane(t.yz),
            };
            assert_eq!(format!("{scalar:?}"), format!("{got:?}"), "pair stress, lane {k}");
            let mut f = force[k];
            let mut sum = T::Sum::default();
            term.pair::<D3>(&setup, &ri, rj, &own, &pairs[k], &mut f, &mut sum);
            assert_eq!(bits(f), bits(f2.lanes()[k]), "force, lane {k}");
            assert!(sum == sums[k], "sum, lane {k}: {sum:?} against {:?}", sums[k]);
        }
    }

    proptest! {
        #[test]
        fn every_term_has_lanes_equal_to_its_scalar_form(
            a in pair(), b in pair(), own_rho in 500.0..5000.0f64, own_c in 1.0..5000.0f64,
            r in [tensor(), tensor(), tensor()], f in [vec3(), vec3()], s in [0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64],
        ) {
            let own = Own { density: own_rho, sound_speed: own_c, smoothing_length: a.smoothing_length };
            let pairs = [a, b];
            lanes_equal_scalar(&ArtificialViscosity::default(), [(); 3], pairs, own, f);
            lanes_equal_scalar(&Xsph { epsilon: 0.5 }, [(); 3], pairs, own, f);
            lanes_equal_scalar(&ArtificialStress::gray(1.0 / 1.3), r, pairs, own, f);
            lanes_equal_scalar(
                &Balsara(ArtificialViscosity::default()),
                [(s[0], ()), (s[1], ()), (s[2], ())],
                pairs, own, f,
            );
            lanes_equal_scalar(&Some(ArtificialViscosity::default()), [(); 3], pairs, own, f);
            lanes_equal_scalar(&Metered(ArtificialViscosity::default()), [(); 3], pairs, own, f);
            lanes_equal_scalar(&Metered(Balsara(ArtificialViscosity::default())), [(s[0], ()), (s[1], ()), (s[2], ())], pairs, own, f);
            lanes_equal_scalar(&None::<ArtificialViscosity>, [(); 3], pairs, own, f);
            lanes_equal_scalar(
                &Metered(MorrisMonaghan::new(ArtificialViscosity::default())),
                [(s[0], ()), (s[1], ()), (s[2], ())],
                pairs, own, f,
            );
            let standard: StandardTerms =
                (Some(ArtificialViscosity::default()), Some(ArtificialStress::gray(0.77)), Some(Xsph { epsilon: 0.3 }));
            lanes_equal_scalar(&standard, r.map(|t| ((), t, ())), pairs, own, f);
        }
    }

    #[test]
    fn composition_adds_each_member_in_order() {
        // Two viscosities in a tuple: twice the force of one; the finish adds
        // both signal speeds.
        let visc = ArtificialViscosity::default();
        let pair = Pair {
            separation: DVec3::new(1.0, 0.0, 0.0),
            distance_squared: 1.0,
            gradient: DVec3::new(-0.3, 0.0, 0.0),
            kernel: 0.1,
            smoothing_length: 1.2,
            velocity: DVec3::new(-2.0, 0.0, 0.0),
            mass: 1.0,
            density: 1000.0,
            sound_speed: 100.0,
        };
        let own = Own { density: 1000.0, sound_speed: 100.0, smoothing_length: 1.2 };
        let (mut one, mut two) = (DVec3::ZERO, DVec3::ZERO);
        let (mut s1, mut s2) = (0.0, (0.0, 0.0));
        visc.pair::<D3>(&(), &(), &(), &own, &pair, &mut one, &mut s1);
        (visc, visc).pair::<D3>(&((), ()), &((), ()), &((), ()), &own, &pair, &mut two, &mut s2);
        // (i is to the right of j and moves towards it: pushed back, +x.)
        assert!(one.x > 0.0, "an approaching pair is pushed apart: {one}");
        assert_eq!(two, one * 2.0);
        let (mut a, mut b) = (Finish::default(), Finish::default());
        visc.finish(&(), &own, [s1, 0.0], &mut a);
        (visc, visc).finish(&((), ()), &own, [s2, (0.0, 0.0)], &mut b);
        assert_eq!(b.signal_speed, 2.0 * a.signal_speed);
        // `()` and `None` add nothing and need nothing.
        assert!(
            !().needs_kernel_values() && !None::<Xsph>.corrects_drift() && Some(Xsph { epsilon: 0.5 }).corrects_drift()
        );
        assert!(
            !ArtificialStress::gray(10.0).adds_pair_stress(&ArtificialStress::gray(10.0).setup::<D3, CubicSpline>())
        );
    }

    #[test]
    fn terms_check_their_parameters() {
        let e = ArtificialViscosity { alpha: -1.0, ..Default::default() }.validate().unwrap_err();
        assert_eq!((e.model, e.name), ("ArtificialViscosity", "alpha"));
        let e = (None::<Xsph>, Some(ArtificialStress { exponent: 0, ..ArtificialStress::gray(0.77) })).validate();
        assert_eq!(e.unwrap_err().name, "exponent");
        assert_eq!(Xsph { epsilon: f64::NAN }.validate().unwrap_err().name, "epsilon");
        assert!(Balsara(ArtificialViscosity { epsilon: 0.0, ..Default::default() }).validate().is_err());
    }
}
