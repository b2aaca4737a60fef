//! Brittle fracture: the Benz & Asphaug (1994, 1995) damage model with
//! Weibull (1939) flaws.
//!
//! A body of volume `V` holds flaws whose activation strains follow the
//! Weibull distribution `n(ε) = k ε^m` per unit volume: its j-th weakest
//! flaw activates at `ε_j = (j / (k V))^{1/m}`. [`deal_flaws`] hands flaws
//! j = 1, 2, … to particles drawn uniformly at random until every particle
//! holds at least one (≈ N ln N flaws in all; Benz & Asphaug 1995, §3.3).
//! A particle keeps only its weakest and strongest threshold and its flaw
//! count, `(ε_min, ε_max, n)`, and counts its flaws below a strain `ε` by
//! interpolating linearly in `ε^m` — linearly in the flaw index `j`, whose
//! values a particle receives uniformly:
//! `n(ε) = 1 + ⌊(n − 1)(ε^m − ε_min^m)/(ε_max^m − ε_min^m)⌋` for
//! `ε_min ≤ ε < ε_max`, 0 below and `n` above. The count is exact at both
//! ends and is the expected count in between.
//!
//! The local tensile strain is `ε = σ_1 / ((1 − D) E)`, `σ_1` the largest
//! principal value of the effective stress and `E` Young's modulus
//! (Benz & Asphaug 1995, eq. 7). Once activated a flaw stays active, and
//! the cube root of the damage grows as `d(D^{1/3})/dt = n_act c_g / R_s`
//! with the crack speed `c_g = 0.4 c_L`, `c_L = sqrt((K + 4μ/3)/ρ0)`, and
//! `R_s = h` (the particle's smoothing length: the size of the region its
//! crack must cross). `D^{1/3}` is capped at `(n_act/n)^{1/3}` (a particle
//! with few active flaws of many cannot fail completely).

use crate::{RheologyState, StressInput};
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use sped_math::bytes::{DecodeError, Decoder, Encoder};
use sped_math::{ParameterError, SymTensor, error::require_positive};
use std::fmt::Debug;

/// A damage model: what a fracture model keeps per particle and how it
/// evolves it.
pub trait FractureModel: Copy + Clone + Debug + Send + Sync + 'static {
    /// A stable name (see [`crate::Rheology::stable_name`]): the name of
    /// the type, which checkpoints record (a model chosen at run time, such
    /// as `Option<F>`, composes its members' names).
    fn stable_name() -> String;
    /// Per-particle state (`()` for none).
    type State: RheologyState;
    /// False for [`NoFracture`]: no damage code runs.
    const ACTIVE: bool;
    /// Damage `D ∈ [0, 1]`.
    fn damage(&self, state: &Self::State) -> f64;
    /// Activate flaws under the effective stress `pressure`, `deviatoric`
    /// and write the state's rate into `rate`.
    fn grow(
        &self,
        input: &StressInput,
        pressure: f64,
        deviatoric: &SymTensor,
        damage: f64,
        state: &Self::State,
        rate: &mut Self::State,
    );
    /// Short name.
    fn name(&self) -> &'static str;
    /// [`FractureModel::ACTIVE`] of this value: a model chosen at run time
    /// (`Option<F>`) answers per value; for the fixed types it is the
    /// constant.
    #[inline(always)]
    fn active(&self) -> bool {
        Self::ACTIVE
    }
}

/// No fracture: no state, no cost.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct NoFracture;

impl FractureModel for NoFracture {
    fn stable_name() -> String {
        "none".into()
    }
    type State = ();
    const ACTIVE: bool = false;
    #[inline(always)]
    fn damage(&self, _: &()) -> f64 {
        0.0
    }
    #[inline(always)]
    fn grow(&self, _: &StressInput, _: f64, _: &SymTensor, _: f64, _: &(), _: &mut ()) {}
    fn name(&self) -> &'static str {
        "none"
    }
}

/// Per-particle damage state of [`BenzAsphaug`]: 24 bytes.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct DamageState {
    /// `D^{1/3}` (the integrated variable).
    pub damage_cbrt: f64,
    /// Weakest flaw's activation strain.
    pub min_strain: f32,
    /// Strongest flaw's activation strain.
    pub max_strain: f32,
    /// Number of flaws.
    pub flaws: u32,
    /// Number of activated flaws (never decreases).
    pub active: u32,
}

impl DamageState {
    /// Damage `D`.
    #[inline(always)]
    pub fn damage(&self) -> f64 {
        let c = self.damage_cbrt;
        c * c * c
    }

    /// A fully damaged particle (granular material from the start).
    pub fn fully_damaged() -> Self {
        Self { damage_cbrt: 1.0, min_strain: 0.0, max_strain: 0.0, flaws: 1, active: 1 }
    }

    /// Flaws with activation strain at or below `strain` (the interpolation
    /// of the module documentation), for Weibull exponent `m`.
    #[inline]
    pub fn flaws_below(&self, strain: f64, m: f64) -> u32 {
        let (lo, hi) = (self.min_strain as f64, self.max_strain as f64);
        if self.flaws == 0 || strain < lo {
            return 0;
        }
        if strain >= hi || self.flaws == 1 {
            return self.flaws;
        }
        let x = (strain / hi).powf(m);
        let x0 = (lo / hi).powf(m);
        let n = 1 + ((self.flaws - 1) as f64 * (x - x0) / (1.0 - x0)).floor() as u32;
        n.min(self.flaws)
    }

    /// Activation strain of the `j`-th flaw (1-based) under the same
    /// interpolation.
    #[inline]
    pub fn threshold(&self, j: u32, m: f64) -> f64 {
        let (lo, hi) = (self.min_strain as f64, self.max_strain as f64);
        if j <= 1 || self.flaws <= 1 {
            return lo;
        }
        let x0 = (lo / hi).powf(m);
        let x = x0 + (j - 1) as f64 / (self.flaws - 1) as f64 * (1.0 - x0);
        hi * x.powf(1.0 / m)
    }
}

/// The cap `(n_act/n)^{1/3}` on `D^{1/3}`, exact and without a cube root
/// for the common cases of no active flaw (intact rock) and all flaws
/// active (a cube root costs ~40 ns, several per particle-step).
#[inline(always)]
fn damage_cap(active: u32, flaws: u32) -> f64 {
    if active == 0 || flaws == 0 {
        0.0
    } else if active >= flaws {
        1.0
    } else {
        (active as f64 / flaws as f64).cbrt()
    }
}

impl RheologyState for DamageState {
    const FIELD_COUNT: usize = 3;
    fn field_name(k: usize) -> &'static str {
        ["damage", "active_flaws", "flaws"][k]
    }
    fn field_is_integer(k: usize) -> bool {
        k > 0
    }
    /// `D^{1/3} += rate·dt`, capped at `(n_act/n)^{1/3}`; the activated
    /// count is the larger of the two (`rate.active` carries the count the
    /// last evaluation found).
    #[inline]
    fn advance(&mut self, rate: &Self, dt: f64) {
        self.active = self.active.max(rate.active).min(self.flaws);
        let cap = damage_cap(self.active, self.flaws);
        self.damage_cbrt = (self.damage_cbrt + rate.damage_cbrt * dt).min(cap).max(self.damage_cbrt.min(cap));
    }
    fn field(&self, k: usize) -> f64 {
        match k {
            0 => self.damage(),
            1 => self.active as f64,
            _ => self.flaws as f64,
        }
    }
    fn is_finite(&self) -> bool {
        self.damage_cbrt.is_finite()
    }
    fn encode(&self, out: &mut Encoder) {
        out.f64(self.damage_cbrt);
        out.f32(self.min_strain);
        out.f32(self.max_strain);
        out.u32(self.flaws);
        out.u32(self.active);
    }
    fn decode(input: &mut Decoder<'_>) -> Result<Self, DecodeError> {
        Ok(Self {
            damage_cbrt: input.f64()?,
            min_strain: input.f32()?,
            max_strain: input.f32()?,
            flaws: input.u32()?,
            active: input.u32()?,
        })
    }
}

/// Weibull flaw distribution `n(ε) = k ε^m` per unit volume.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(try_from = "crate::WeibullParams", into = "crate::WeibullParams"))]
pub struct Weibull {
    /// `k` (m⁻³).
    pub k: f64,
    /// `m`.
    pub m: f64,
}

impl Weibull {
    /// Basalt (Benz & Asphaug 1999, Table 2): `k = 4e35 m⁻³`, `m = 9`.
    pub const BASALT: Self = Self { k: 4e35, m: 9.0 };

    /// Validated parameters.
    pub fn new(k: f64, m: f64) -> Result<Self, ParameterError> {
        Ok(Self { k: require_positive("Weibull", "k", k)?, m: require_positive("Weibull", "m", m)? })
    }
}

/// Deal Weibull flaws to the `particles` particles of one body of volume
/// `volume` (m³): flaw j = 1, 2, … goes to a particle drawn uniformly
/// (xoshiro256++ seeded with `seed`; index by the multiply-high method, bias
/// below 1e-13) until every particle has one. Reproducible from the seed.
///
/// ```
/// use sped_rheology::{Weibull, deal_flaws};
/// // 1000 particles of a 1 m³ basalt block: every particle gets at least one
/// // flaw, about N ln N in all, reproducibly from the seed.
/// let flaws = deal_flaws(Weibull::BASALT, 1.0, 1000, 42)?;
/// assert!(flaws.iter().all(|f| f.flaws >= 1 && f.min_strain <= f.max_strain));
/// let total: u32 = flaws.iter().map(|f| f.flaws).sum();
/// assert!(total > 5000 && total < 10000);
/// assert_eq!(flaws, deal_flaws(Weibull::BASALT, 1.0, 1000, 42)?);
/// # Ok::<(), sped_rheology::ParameterError>(())
/// ```
pub fn deal_flaws(
    weibull: Weibull,
    volume: f64,
    particles: usize,
    seed: u64,
) -> Result<Vec<DamageState>, ParameterError> {
    require_positive("deal_flaws", "volume", volume)?;
    if particles == 0 {
        return Ok(Vec::new());
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut first = vec![0u64; particles];
    let mut last = vec![0u64; particles];
    let mut count = vec![0u32; particles];
    let mut missing = particles;
    let mut j = 0u64;
    while missing > 0 {
        j += 1;
        let i = ((rng.next_u64() as u128 * particles as u128) >> 64) as usize;
        if count[i] == 0 {
            first[i] = j;
            missing -= 1;
        }
        last[i] = j;
        count[i] = count[i].saturating_add(1);
    }
    let strain = |j: u64| (j as f64 / (weibull.k * volume)).powf(1.0 / weibull.m);
    Ok((0..particles)
        .map(|i| DamageState {
            damage_cbrt: 0.0,
            min_strain: strain(first[i]) as f32,
            max_strain: strain(last[i]) as f32,
            flaws: count[i],
            active: 0,
        })
        .collect())
}

/// The Benz & Asphaug damage model (see the module documentation).
///
/// ```
/// use sped_rheology::BenzAsphaug;
/// // Basalt: E = 9Kμ/(3K + μ) and c_g = 0.4 c_L.
/// let f = BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, 9.0)?;
/// assert!((f.young_modulus() - 9.0 * 26.7e9 * 22.7e9 / (3.0 * 26.7e9 + 22.7e9)).abs() < 1.0);
/// assert!((f.crack_speed() - 0.4 * ((26.7e9 + 4.0 / 3.0 * 22.7e9) / 2700.0f64).sqrt()).abs() < 1e-9);
/// # Ok::<(), sped_rheology::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct BenzAsphaug {
    young: f64,
    crack_speed: f64,
    exponent: f64,
    radius_over_h: f64,
}

impl BenzAsphaug {
    /// From the bulk and shear moduli and reference density of the rock
    /// and the Weibull exponent `m`: `E = 9Kμ/(3K + μ)`,
    /// `c_g = 0.4 sqrt((K + 4μ/3)/ρ0)`.
    pub fn new(bulk_modulus: f64, shear_modulus: f64, density: f64, m: f64) -> Result<Self, ParameterError> {
        require_positive("BenzAsphaug", "bulk_modulus", bulk_modulus)?;
        require_positive("BenzAsphaug", "shear_modulus", shear_modulus)?;
        require_positive("BenzAsphaug", "density", density)?;
        require_positive("BenzAsphaug", "m", m)?;
        let young = 9.0 * bulk_modulus * shear_modulus / (3.0 * bulk_modulus + shear_modulus);
        let cl = ((bulk_modulus + 4.0 / 3.0 * shear_modulus) / density).sqrt();
        Ok(Self { young, crack_speed: 0.4 * cl, exponent: m, radius_over_h: 1.0 })
    }

    /// The flaws of `state` active under the effective stress (`pressure`,
    /// `deviatoric`) at damage `damage`: those whose threshold the local
    /// tensile strain `σ_1/((1 − D)E)` exceeds, never fewer than before.
    #[inline]
    pub fn active_flaws(&self, pressure: f64, deviatoric: &SymTensor, damage: f64, state: &DamageState) -> u32 {
        let mut active = state.active;
        if active < state.flaws && damage < 1.0 {
            // σ_1 ≤ −P + sqrt(2/3)|S| for a traceless S: skip the eigenvalue
            // when even that bound cannot reach the next flaw.
            let modulus = (1.0 - damage) * self.young;
            let next = state.threshold(active + 1, self.exponent);
            let bound = -pressure + (2.0 / 3.0 * deviatoric.double_dot(deviatoric)).sqrt();
            if bound > next * modulus {
                let sigma1 = (*deviatoric - SymTensor::diagonal(pressure)).max_eigenvalue();
                active = active.max(state.flaws_below(sigma1 / modulus, self.exponent));
            }
        }
        active
    }

    /// Young's modulus used for the strain.
    pub fn young_modulus(&self) -> f64 {
        self.young
    }

    /// Crack growth speed `c_g`.
    pub fn crack_speed(&self) -> f64 {
        self.crack_speed
    }
}

impl FractureModel for BenzAsphaug {
    fn stable_name() -> String {
        "benz_asphaug".into()
    }
    type State = DamageState;
    const ACTIVE: bool = true;

    #[inline(always)]
    fn damage(&self, state: &DamageState) -> f64 {
        state.damage().min(1.0)
    }

    #[inline]
    fn grow(
        &self,
        input: &StressInput,
        pressure: f64,
        deviatoric: &SymTensor,
        damage: f64,
        state: &DamageState,
        rate: &mut DamageState,
    ) {
        let active = self.active_flaws(pressure, deviatoric, damage, state);
        let cap = damage_cap(active, state.flaws);
        let growth = if state.damage_cbrt < cap {
            active as f64 * self.crack_speed / (self.radius_over_h * input.smoothing_length)
        } else {
            0.0
        };
        *rate = DamageState { damage_cbrt: growth, min_strain: 0.0, max_strain: 0.0, flaws: 0, active };
    }

    fn name(&self) -> &'static str {
        "benz_asphaug"
    }
}

/// No fracture (`None`) or the model `F`, chosen per material at run time
/// (scene files): every particle carries `F`'s state, zero damage and no
/// flaws where its material does not fracture (24 bytes with
/// [`BenzAsphaug`], 40 with [`crate::CrackVolume`]); a scene composed in
/// Rust uses [`NoFracture`] for such a material and carries nothing.
///
/// ```
/// use sped_rheology::{BenzAsphaug, FractureModel, Weibull};
/// assert!(!None::<BenzAsphaug>.active());
/// let f = Some(BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, Weibull::BASALT.m)?);
/// assert!(f.active() && f.name() == "benz_asphaug");
/// assert_eq!(Option::<BenzAsphaug>::stable_name(), "benz_asphaug_or_none");
/// # Ok::<(), sped_rheology::ParameterError>(())
/// ```
impl<F: FractureModel> FractureModel for Option<F> {
    fn stable_name() -> String {
        format!("{}_or_none", F::stable_name())
    }
    type State = F::State;
    const ACTIVE: bool = F::ACTIVE;
    #[inline]
    fn damage(&self, state: &F::State) -> f64 {
        match self {
            None => 0.0,
            Some(f) => f.damage(state),
        }
    }
    #[inline]
    fn grow(
        &self,
        input: &StressInput,
        pressure: f64,
        deviatoric: &SymTensor,
        damage: f64,
        state: &F::State,
        rate: &mut F::State,
    ) {
        match self {
            None => *rate = F::State::default(),
            Some(f) => f.grow(input, pressure, deviatoric, damage, state, rate),
        }
    }
    fn name(&self) -> &'static str {
        match self {
            None => NoFracture.name(),
            Some(f) => f.name(),
        }
    }
    #[inline]
    fn active(&self) -> bool {
        self.as_ref().is_some_and(F::active)
    }
}
