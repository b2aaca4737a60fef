//! Yield criteria: the largest `sqrt(J2)` the deviatoric stress may have.
//!
//! # Which invariant `Y` limits
//! Every criterion here bounds `sqrt(J2)`, the shear-stress invariant (the
//! convention of Benz & Asphaug 1994, Collins et al. 2004 and the seed),
//! not the von Mises equivalent stress `sqrt(3 J2)`. A handbook's uniaxial
//! (tensile-test) yield stress `Y0` therefore corresponds to
//! `Y = Y0/sqrt(3)`: enter it through [`VonMises::from_uniaxial`], never
//! through [`VonMises::new`]. In uniaxial strain the Hugoniot elastic limit
//! is then `σ_HEL = Y0 (K + 4μ/3)/(2μ)`.
//!
//! The limiter (Wilkins 1964, as in Benz & Asphaug 1994 and the seed) scales
//! the stress back onto the yield surface: `S → f S`,
//! `f = min(Y / sqrt(J2), 1)`, `J2 = ½ S:S` (with `S_zz` in plane strain).
//!
//! # Negative pressure
//! Codes differ for `P < 0` (tension). Here every pressure-dependent
//! criterion uses `max(P, 0)`: intact rock keeps its cohesion `Y0` in
//! tension (its tensile failure is the fracture model's business, through
//! damage), and damaged rock — a granular medium — has no strength at all
//! under tension, `Y_d = 0`, so it cannot hold shear when pulled apart.
//! Extrapolating the Collins curve to `P < 0` instead lets `Y_i` reach zero
//! at `P ≈ −Y0/μ_i` and negative values beyond, which is unphysical without
//! a tensile cap; clamping is what miluphcuda and Jutzi (2015) do.

use sped_math::{ParameterError, error::require_non_negative, error::require_positive};
use std::fmt::Debug;

/// A yield criterion `Y(P, u, D)`.
pub trait YieldCriterion: Copy + Clone + Debug + Send + Sync + 'static {
    /// A stable name (see [`crate::Rheology::stable_name`]).
    const NAME: &'static str;
    /// False for [`Unlimited`]: no limiter code runs.
    const LIMITS: bool = true;
    /// True when damage acts through the strength (the blend of intact
    /// strength and friction): the deviatoric stress is then not also
    /// scaled by `1 − D`, which would switch off the friction of damaged
    /// rock (Jutzi 2015). False for strength laws without damage, where the
    /// fracture model scales `S → (1 − D) S` (Benz & Asphaug 1995).
    const DAMAGE_IN_STRENGTH: bool = false;
    /// Yield stress at pressure `pressure`, specific energy `energy` and
    /// damage `damage ∈ [0, 1]`.
    fn yield_stress(&self, pressure: f64, energy: f64, damage: f64) -> f64;
    /// Short name.
    fn name(&self) -> &'static str;
    /// [`YieldCriterion::LIMITS`] of this value: a criterion chosen at run
    /// time ([`AnyYield`]) answers per value; for the fixed types it is the
    /// constant, folded away by the compiler.
    #[inline(always)]
    fn limits(&self) -> bool {
        Self::LIMITS
    }
    /// [`YieldCriterion::DAMAGE_IN_STRENGTH`] of this value (see
    /// [`YieldCriterion::limits`]).
    #[inline(always)]
    fn damage_in_strength(&self) -> bool {
        Self::DAMAGE_IN_STRENGTH
    }
}

/// No yield limit: elastic at any stress.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Unlimited;

impl YieldCriterion for Unlimited {
    const NAME: &'static str = "unlimited";
    const LIMITS: bool = false;
    #[inline(always)]
    fn yield_stress(&self, _: f64, _: f64, _: f64) -> f64 {
        f64::INFINITY
    }
    fn name(&self) -> &'static str {
        "unlimited"
    }
}

/// Von Mises plasticity: a constant yield stress `Y`, optionally softened
/// towards melt as `Y (1 − u/u_melt)` (Benz & Asphaug 1994).
///
/// ```
/// use sped_rheology::{VonMises, YieldCriterion};
/// let y = VonMises::new(1e8)?.with_melt_energy(1e6)?;
/// assert_eq!(y.yield_stress(5e9, 0.0, 0.0), 1e8);
/// assert_eq!(y.yield_stress(5e9, 5e5, 0.0), 5e7); // half way to melt
/// # Ok::<(), sped_rheology::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "crate::VonMisesParams"))]
pub struct VonMises {
    yield_stress: f64,
    melt_energy: f64,
}

impl VonMises {
    /// The limit `Y > 0` of `sqrt(J2)` (a shear-stress invariant), no melt
    /// softening. For a material data sheet's uniaxial yield stress use
    /// [`VonMises::from_uniaxial`].
    pub fn new(yield_stress: f64) -> Result<Self, ParameterError> {
        Ok(Self {
            yield_stress: require_positive("VonMises", "yield_stress", yield_stress)?,
            melt_energy: f64::INFINITY,
        })
    }

    /// From the uniaxial (tensile-test) yield stress `Y0 > 0`: the von Mises
    /// equivalent stress `sqrt(3 J2)` yields at `Y0`, so `Y = Y0/sqrt(3)`.
    ///
    /// ```
    /// use sped_rheology::{VonMises, YieldCriterion};
    /// let al = VonMises::from_uniaxial(0.29e9)?; // aluminium 6061-T6
    /// assert!((al.yield_stress(0.0, 0.0, 0.0) * 3f64.sqrt() - 0.29e9).abs() < 1e-3);
    /// assert!((al.uniaxial_yield_stress() / 0.29e9 - 1.0).abs() < 1e-15);
    /// # Ok::<(), sped_rheology::ParameterError>(())
    /// ```
    pub fn from_uniaxial(uniaxial_yield_stress: f64) -> Result<Self, ParameterError> {
        let y0 = require_positive("VonMises", "uniaxial_yield_stress", uniaxial_yield_stress)?;
        Ok(Self { yield_stress: y0 / 3f64.sqrt(), melt_energy: f64::INFINITY })
    }

    /// The limit `Y` of `sqrt(J2)` before melt softening.
    pub fn shear_yield_stress(&self) -> f64 {
        self.yield_stress
    }

    /// The uniaxial yield stress `Y0 = sqrt(3) Y`.
    pub fn uniaxial_yield_stress(&self) -> f64 {
        self.yield_stress * 3f64.sqrt()
    }
    /// Soften as `1 − u/u_melt` (zero strength at and above `u_melt`).
    pub fn with_melt_energy(mut self, melt_energy: f64) -> Result<Self, ParameterError> {
        self.melt_energy = require_positive("VonMises", "melt_energy", melt_energy)?;
        Ok(self)
    }
}

#[inline(always)]
fn melt_factor(energy: f64, melt_energy: f64) -> f64 {
    (1.0 - energy.max(0.0) / melt_energy).clamp(0.0, 1.0)
}

impl YieldCriterion for VonMises {
    const NAME: &'static str = "von_mises";
    #[inline(always)]
    fn yield_stress(&self, _: f64, energy: f64, _: f64) -> f64 {
        self.yield_stress * melt_factor(energy, self.melt_energy)
    }
    fn name(&self) -> &'static str {
        "von_mises"
    }
}

/// Pressure-dependent strength of intact rock (Collins, Melosh & Ivanov
/// 2004, MAPS 39, 217, eq. 4) blended with the friction of damaged rock
/// (Jutzi 2015, PSS 107, 3):
/// `Y_i = Y0 + μ_i P / (1 + μ_i P / (Y_M − Y0))`, `Y_d = μ_d P`,
/// `Y = (1 − D) Y_i + D Y_d`, capped at `Y_i` (damage never strengthens),
/// all times `1 − u/u_melt` when a melt energy is set; `P` is clamped at 0
/// (see the module documentation).
///
/// ```
/// use sped_rheology::{Collins, YieldCriterion};
/// let c = Collins::sugiura_basalt();
/// // Intact: Y0 at zero pressure, rising towards Y_M; fully damaged: μ_d P.
/// assert_eq!(c.yield_stress(0.0, 0.0, 0.0), 1e7);
/// assert!(c.yield_stress(1e8, 0.0, 0.0) > 1e8);
/// assert!((c.yield_stress(1e8, 0.0, 1.0) - 40f64.to_radians().tan() * 1e8).abs() < 1e-3);
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(try_from = "crate::CollinsParams", into = "crate::CollinsParams"))]
pub struct Collins {
    /// Cohesion `Y0` (Pa).
    pub cohesion: f64,
    /// Internal friction of intact rock `μ_i`.
    pub intact_friction: f64,
    /// Limiting strength `Y_M` at high pressure (Pa).
    pub limit: f64,
    /// Friction of damaged rock `μ_d`.
    pub damaged_friction: f64,
    /// Melt energy `u_melt` (J/kg), `∞` for none.
    pub melt_energy: f64,
}

impl Collins {
    /// Validated parameters: `Y0 ≥ 0`, `μ_i > 0`, `Y_M > Y0`, `μ_d ≥ 0`.
    pub fn new(cohesion: f64, intact_friction: f64, limit: f64, damaged_friction: f64) -> Result<Self, ParameterError> {
        require_non_negative("Collins", "cohesion", cohesion)?;
        require_positive("Collins", "intact_friction", intact_friction)?;
        require_non_negative("Collins", "damaged_friction", damaged_friction)?;
        if !(limit > cohesion) || !limit.is_finite() {
            return Err(ParameterError::new("Collins", "limit", limit, "finite and above the cohesion"));
        }
        Ok(Self { cohesion, intact_friction, limit, damaged_friction, melt_energy: f64::INFINITY })
    }

    /// Sugiura et al. (2018)'s basalt: `Y0` = 10 MPa, `μ_i` = 1,
    /// `Y_M` = 3.5 GPa, `μ_d` = tan 40° = 0.839.
    pub fn sugiura_basalt() -> Self {
        Self {
            cohesion: 1e7,
            intact_friction: 1.0,
            limit: 3.5e9,
            damaged_friction: 40f64.to_radians().tan(),
            melt_energy: f64::INFINITY,
        }
    }

    /// Soften as `1 − u/u_melt`.
    pub fn with_melt_energy(mut self, melt_energy: f64) -> Result<Self, ParameterError> {
        self.melt_energy = require_positive("Collins", "melt_energy", melt_energy)?;
        Ok(self)
    }

    /// Intact strength `Y_i(P)`.
    #[inline(always)]
    pub fn intact(&self, pressure: f64) -> f64 {
        let p = pressure.max(0.0);
        let mp = self.intact_friction * p;
        self.cohesion + mp / (1.0 + mp / (self.limit - self.cohesion))
    }
}

impl YieldCriterion for Collins {
    const NAME: &'static str = "collins";
    const DAMAGE_IN_STRENGTH: bool = true;
    #[inline(always)]
    fn yield_stress(&self, pressure: f64, energy: f64, damage: f64) -> f64 {
        let yi = self.intact(pressure);
        let yd = self.damaged_friction * pressure.max(0.0);
        let d = damage.clamp(0.0, 1.0);
        ((1.0 - d) * yi + d * yd).min(yi) * melt_factor(energy, self.melt_energy)
    }
    fn name(&self) -> &'static str {
        "collins"
    }
}

/// Dry friction of fully damaged (granular) material: `Y = μ_d max(P, 0)`
/// whatever the damage (Jutzi 2015). With `sqrt(J2) ≤ μ_d P` in plane
/// strain the implied Mohr–Coulomb friction angle is `sin φ = μ_d` when
/// `S_zz` vanishes at yield (see the angle-of-repose test).
///
/// ```
/// use sped_rheology::{Friction, YieldCriterion};
/// let f = Friction::new(0.382)?;
/// assert_eq!(f.yield_stress(1e5, 0.0, 0.0), 0.382 * 1e5);
/// assert_eq!(f.yield_stress(-1e5, 0.0, 0.0), 0.0); // no strength in tension
/// # Ok::<(), sped_rheology::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(try_from = "crate::FrictionParams", into = "crate::FrictionParams"))]
pub struct Friction {
    /// Friction coefficient `μ_d`.
    pub coefficient: f64,
}

impl Friction {
    /// A coefficient `μ_d ≥ 0`.
    pub fn new(coefficient: f64) -> Result<Self, ParameterError> {
        Ok(Self { coefficient: require_non_negative("Friction", "coefficient", coefficient)? })
    }
}

impl YieldCriterion for Friction {
    const NAME: &'static str = "friction";
    const DAMAGE_IN_STRENGTH: bool = true;
    #[inline(always)]
    fn yield_stress(&self, pressure: f64, _: f64, _: f64) -> f64 {
        self.coefficient * pressure.max(0.0)
    }
    fn name(&self) -> &'static str {
        "friction"
    }
}

/// Any yield criterion of this module, chosen at run time (scene files).
/// A branch per particle evaluation, no other cost; a scene composed in
/// Rust names its criterion's type instead and pays nothing.
///
/// ```
/// use sped_rheology::{AnyYield, Friction, YieldCriterion};
/// let y = AnyYield::Friction(Friction::new(0.5)?);
/// assert!(y.limits() && y.damage_in_strength());
/// assert!(!AnyYield::Unlimited.limits());
/// # Ok::<(), sped_rheology::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "crate::AnyYieldParams"))]
#[non_exhaustive]
pub enum AnyYield {
    /// [`Unlimited`].
    Unlimited,
    /// [`VonMises`].
    VonMises(VonMises),
    /// [`Collins`].
    Collins(Collins),
    /// [`Friction`].
    Friction(Friction),
}

impl YieldCriterion for AnyYield {
    const NAME: &'static str = "any_yield";
    const LIMITS: bool = true;
    #[inline]
    fn yield_stress(&self, pressure: f64, energy: f64, damage: f64) -> f64 {
        match self {
            AnyYield::Unlimited => f64::INFINITY,
            AnyYield::VonMises(y) => y.yield_stress(pressure, energy, damage),
            AnyYield::Collins(y) => y.yield_stress(pressure, energy, damage),
            AnyYield::Friction(y) => y.yield_stress(pressure, energy, damage),
        }
    }
    fn name(&self) -> &'static str {
        match self {
            AnyYield::Unlimited => Unlimited.name(),
            AnyYield::VonMises(y) => y.name(),
            AnyYield::Collins(y) => y.name(),
            AnyYield::Friction(y) => y.name(),
        }
    }
    #[inline]
    fn limits(&self) -> bool {
        !matches!(self, AnyYield::Unlimited)
    }
    #[inline]
    fn damage_in_strength(&self) -> bool {
        matches!(self, AnyYield::Collins(_) | AnyYield::Friction(_))
    }
}
