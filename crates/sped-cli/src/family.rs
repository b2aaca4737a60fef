//! The rheology type a scene file runs with, chosen once from its materials
//! (the family), so that a scene pays for the per-particle state of the
//! models it uses and no more: no state without fracture, a
//! [`DamageState`] with Benz & Asphaug's model, a [`CrackState`] with the
//! crack-volume model, and no stress integration at all when every
//! material is a fluid.

use sped::prelude::*;
use sped::rheology::{CrackState, CrackVolume, FractureModel, RheologyState};

/// A material of a scene file, its models built and checked.
#[derive(Clone, Debug)]
pub struct SceneMaterial {
    /// Name the bodies refer to.
    pub name: String,
    /// Equation of state (of the matrix, for a porous material).
    pub eos: AnyEos,
    /// The porous body of matrix `eos` (`porosity` in the file), `None`
    /// without pores.
    pub porous: Option<PAlpha<AnyEos>>,
    /// Stress model.
    pub rheology: MaterialRheology,
}

/// The stress model of one material.
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum MaterialRheology {
    /// [`Fluid`]: no deviatoric stress.
    Fluid,
    /// [`Solid`]: Hooke's law, a yield criterion, a fracture model.
    Solid {
        /// Elasticity.
        hooke: HookeElastic,
        /// Yield criterion.
        strength: AnyYield,
        /// Fracture model.
        fracture: MaterialFracture,
    },
}

impl MaterialRheology {
    /// The material's fracture model ([`MaterialFracture::None`] for a fluid).
    pub fn fracture(&self) -> MaterialFracture {
        match self {
            MaterialRheology::Fluid => MaterialFracture::None,
            MaterialRheology::Solid { fracture, .. } => *fracture,
        }
    }
}

/// The fracture model of one material, with its flaws.
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum MaterialFracture {
    /// No damage.
    None,
    /// [`BenzAsphaug`].
    BenzAsphaug(BenzAsphaug, Flaws),
    /// [`CrackVolume`].
    CrackVolume(CrackVolume, Flaws),
}

impl MaterialFracture {
    /// The flaws to deal, `None` without fracture.
    pub fn flaws(&self) -> Option<Flaws> {
        match *self {
            MaterialFracture::None => None,
            MaterialFracture::BenzAsphaug(_, f) | MaterialFracture::CrackVolume(_, f) => Some(f),
        }
    }
}

/// The flaws of a fracturing material: their distribution and the seed of
/// the draw (body `k` draws with `seed + k`).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Flaws {
    /// Weibull distribution.
    pub weibull: Weibull,
    /// Seed.
    pub seed: u64,
}

/// The rheology type a scene runs with, chosen from all its materials.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum RheologyFamily {
    /// Every material a fluid: [`Fluid`], no state, no stress integration.
    Fluid,
    /// Solids (and fluids among them, as solids with μ = 0) without
    /// fracture: `Solid<AnyYield, NoFracture>`, no state.
    Solid,
    /// Some material with Benz & Asphaug fracture:
    /// `Solid<AnyYield, Option<BenzAsphaug>>`, a [`DamageState`] per particle.
    BenzAsphaug,
    /// Some material with crack-volume fracture:
    /// `Solid<AnyYield, Option<CrackVolume>>`, a [`CrackState`] per particle.
    CrackVolume,
}

impl RheologyFamily {
    /// The family of a scene with these materials; `None` when materials
    /// fracture by both models (one scene carries one kind of state).
    pub fn of(materials: &[SceneMaterial]) -> Option<Self> {
        let has = |f: fn(&MaterialFracture) -> bool| materials.iter().any(|m| f(&m.rheology.fracture()));
        let benz = has(|f| matches!(f, MaterialFracture::BenzAsphaug(..)));
        let crack = has(|f| matches!(f, MaterialFracture::CrackVolume(..)));
        Some(match (benz, crack) {
            (true, true) => return None,
            (true, false) => RheologyFamily::BenzAsphaug,
            (false, true) => RheologyFamily::CrackVolume,
            (false, false) if materials.iter().all(|m| m.rheology == MaterialRheology::Fluid) => RheologyFamily::Fluid,
            (false, false) => RheologyFamily::Solid,
        })
    }

    /// Names of the per-particle state's snapshot fields.
    pub fn state_fields(self) -> Vec<&'static str> {
        fn names<S: RheologyState>() -> Vec<&'static str> {
            (0..S::FIELD_COUNT).map(S::field_name).collect()
        }
        match self {
            RheologyFamily::Fluid | RheologyFamily::Solid => names::<()>(),
            RheologyFamily::BenzAsphaug => names::<DamageState>(),
            RheologyFamily::CrackVolume => names::<CrackState>(),
        }
    }
}

/// A rheology type of a [`RheologyFamily`]: how a scene material becomes
/// one, and a particle's state from its flaws.
pub trait FamilyRheology: Rheology {
    /// The family.
    const FAMILY: RheologyFamily;
    /// Material `m` as this type; `None` when it needs another family
    /// (never for the family [`RheologyFamily::of`] chose).
    fn of(m: &MaterialRheology) -> Option<Self>;
    /// The state of a particle dealt `flaws` (materials that fracture).
    fn flawed(flaws: DamageState) -> Self::State;
}

/// An EOS type of the command: [`AnyEos`] when no material of the scene is
/// porous (no EOS state), `PAlpha<AnyEos>` when some is (a [`Compaction`]
/// per particle; the others are bodies without pores, exactly their
/// matrix).
pub trait FamilyEos: EquationOfState {
    /// Material `m`'s EOS as this type; `None` when it needs the other.
    fn of(m: &SceneMaterial) -> Option<Self>;
}

impl FamilyEos for AnyEos {
    fn of(m: &SceneMaterial) -> Option<Self> {
        m.porous.is_none().then(|| m.eos.clone())
    }
}

impl FamilyEos for PAlpha<AnyEos> {
    fn of(m: &SceneMaterial) -> Option<Self> {
        Some(m.porous.clone().unwrap_or_else(|| PAlpha::without_pores(m.eos.clone())))
    }
}

/// A fluid among solids: a solid without shear stiffness or strength.
fn shearless<F: FractureModel>(none: F) -> Option<Solid<AnyYield, F>> {
    Some(Solid::new(HookeElastic::new(0.0).ok()?, AnyYield::Unlimited, none))
}

impl FamilyRheology for Fluid {
    const FAMILY: RheologyFamily = RheologyFamily::Fluid;
    fn of(m: &MaterialRheology) -> Option<Self> {
        (*m == MaterialRheology::Fluid).then_some(Fluid)
    }
    fn flawed(_: DamageState) {}
}

impl FamilyRheology for Solid<AnyYield, NoFracture> {
    const FAMILY: RheologyFamily = RheologyFamily::Solid;
    fn of(m: &MaterialRheology) -> Option<Self> {
        match *m {
            MaterialRheology::Fluid => shearless(NoFracture),
            MaterialRheology::Solid { hooke, strength, fracture: MaterialFracture::None } => {
                Some(Solid::new(hooke, strength, NoFracture))
            }
            MaterialRheology::Solid { .. } => None,
        }
    }
    fn flawed(_: DamageState) {}
}

impl FamilyRheology for Solid<AnyYield, Option<BenzAsphaug>> {
    const FAMILY: RheologyFamily = RheologyFamily::BenzAsphaug;
    fn of(m: &MaterialRheology) -> Option<Self> {
        match *m {
            MaterialRheology::Fluid => shearless(None),
            MaterialRheology::Solid { hooke, strength, fracture } => match fracture {
                MaterialFracture::None => Some(Solid::new(hooke, strength, None)),
                MaterialFracture::BenzAsphaug(f, _) => Some(Solid::new(hooke, strength, Some(f))),
                MaterialFracture::CrackVolume(..) => None,
            },
        }
    }
    fn flawed(flaws: DamageState) -> DamageState {
        flaws
    }
}

impl FamilyRheology for Solid<AnyYield, Option<CrackVolume>> {
    const FAMILY: RheologyFamily = RheologyFamily::CrackVolume;
    fn of(m: &MaterialRheology) -> Option<Self> {
        match *m {
            MaterialRheology::Fluid => shearless(None),
            MaterialRheology::Solid { hooke, strength, fracture } => match fracture {
                MaterialFracture::None => Some(Solid::new(hooke, strength, None)),
                MaterialFracture::CrackVolume(f, _) => Some(Solid::new(hooke, strength, Some(f))),
                MaterialFracture::BenzAsphaug(..) => None,
            },
        }
    }
    fn flawed(flaws: DamageState) -> CrackState {
        CrackState::from(flaws)
    }
}
