//! No fracture or [`CrackVolume`], chosen per material at run time.

use crate::fracture::FractureModel;
use crate::{CrackState, CrackVolume, StressInput};
use sped_math::SymTensor;

/// No fracture or [`CrackVolume`], chosen per material at run time (scene
/// files whose fracturing materials grow crack volumes): every particle
/// carries a [`CrackState`] (40 bytes), zero damage and no flaws where its
/// material does not fracture. [`crate::AnyFracture`] is the same for
/// Benz & Asphaug's model and its 24-byte state.
///
/// ```
/// use sped_rheology::{CrackVolume, CrackVolumeOrNone, FractureModel};
/// assert!(!CrackVolumeOrNone::None.active());
/// let f = CrackVolumeOrNone::CrackVolume(CrackVolume::new(26.7e9, 22.7e9, 2700.0, 9.0)?);
/// assert!(f.active() && f.name() == "crack_volume");
/// # Ok::<(), sped_rheology::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum CrackVolumeOrNone {
    /// No damage.
    None,
    /// [`CrackVolume`].
    CrackVolume(CrackVolume),
}

impl FractureModel for CrackVolumeOrNone {
    const NAME: &'static str = "crack_volume_or_none";
    type State = CrackState;
    const ACTIVE: bool = true;
    #[inline]
    fn damage(&self, state: &CrackState) -> f64 {
        match self {
            CrackVolumeOrNone::None => 0.0,
            CrackVolumeOrNone::CrackVolume(f) => f.damage(state),
        }
    }
    #[inline]
    fn grow(
        &self,
        input: &StressInput,
        pressure: f64,
        deviatoric: &SymTensor,
        damage: f64,
        state: &CrackState,
        rate: &mut CrackState,
    ) {
        match self {
            CrackVolumeOrNone::None => *rate = CrackState::default(),
            CrackVolumeOrNone::CrackVolume(f) => f.grow(input, pressure, deviatoric, damage, state, rate),
        }
    }
    fn name(&self) -> &'static str {
        match self {
            CrackVolumeOrNone::None => "none",
            CrackVolumeOrNone::CrackVolume(f) => f.name(),
        }
    }
    #[inline]
    fn active(&self) -> bool {
        matches!(self, CrackVolumeOrNone::CrackVolume(_))
    }
}
