//! XSPH velocity smoothing (Monaghan 1989, J. Comput. Phys. 82, 1, eq. 2.6):
//! particles drift with `v_i + ε Σ_j (2 m_j/(ρ_i + ρ_j)) (v_j − v_i) W_ij`,
//! which keeps the momentum equation as it is and orders the motion of
//! neighbours (against interpenetration in impacts).

use super::{Finish, Own, OwnX2, Pair, PairTerm, PairX2};
use sped_kernels::Kernel;
use sped_math::lanes::{Vec3x2, f64x2};
use sped_math::{DVec3, Dimension, ParameterError, error::require_non_negative};

/// XSPH with factor ε (0.5 in Monaghan 1989).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Xsph {
    /// The factor ε.
    pub epsilon: f64,
}

impl PairTerm for Xsph {
    type Record = ();
    type Setup = ();
    /// `Σ_j` of the drift correction.
    type Sum = DVec3;
    type State = ();

    fn validate(&self) -> Result<(), ParameterError> {
        require_non_negative("Xsph", "epsilon", self.epsilon).map(|_| ())
    }

    fn setup<D: Dimension, K: Kernel>(&self) {}

    fn needs_kernel_values(&self) -> bool {
        true
    }

    fn corrects_drift(&self) -> bool {
        true
    }

    #[inline(always)]
    fn pair<D: Dimension>(&self, _: &(), _: &(), _: &(), own: &Own, pair: &Pair, _: &mut DVec3, sum: &mut DVec3) {
        *sum -= pair.velocity * (2.0 * self.epsilon * pair.mass * pair.kernel / (own.density + pair.density));
    }

    #[inline(always)]
    fn pair_x2<D: Dimension>(
        &self,
        _: &(),
        _: &(),
        _: [&(); 2],
        own: &OwnX2,
        pair: &PairX2,
        _: &mut Vec3x2,
        sum: &mut [DVec3; 2],
    ) {
        let mut s = Vec3x2::new(sum[0], sum[1]);
        s -=
            pair.velocity * (f64x2::splat(2.0 * self.epsilon) * pair.mass * pair.kernel / (own.density + pair.density));
        *sum = s.lanes();
    }

    #[inline(always)]
    fn finish(&self, _: &(), _: &Own, sum: [DVec3; 2], out: &mut Finish) {
        out.drift += Vec3x2::new(sum[0], sum[1]).sum();
    }
}
