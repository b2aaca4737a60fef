//! Options of the SPH discretisation.

use crate::terms::PairTerm;
pub use crate::terms::{ArtificialStress, ArtificialViscosity};
use sped_math::{DVec3, ParameterError, error::require_non_negative};

/// How density is obtained.
#[derive(Copy, Clone, Debug, PartialEq, Default)]
pub enum DensityMode {
    /// Integrate `dρ/dt = −ρ ∇·v` (the seed's choice; exact zero-pressure
    /// state at free surfaces, needed for tiny compressions such as
    /// self-gravitating rock).
    #[default]
    Continuity,
    /// `ρ_i = Σ_j m_j W_ij` each evaluation (exact mass conservation, but
    /// under-estimates density within `κh` of a free surface). Allowed with
    /// self-gravity (a gas); for a self-gravitating solid it is the wrong
    /// choice: the surface deficit is far larger than the ~1e-4 compression
    /// that holds a rocky body up. With smoothing lengths following the
    /// density, continuity also balances the softening term of the gravity
    /// exactly, summation only to its neglected `∂W/∂h` terms.
    Summation,
}

/// How the smoothing length evolves.
#[derive(Copy, Clone, Debug, PartialEq, Default)]
pub enum SmoothingMode {
    /// Constant per particle.
    #[default]
    Constant,
    /// `h = η (m/ρ)^(1/d)`, following the density.
    FollowDensity {
        /// The factor η (≈ 1.2–1.3 for the cubic spline).
        eta: f64,
    },
}

/// Normalisation of the kernel gradient (Randles & Libersky 1996; Bonet &
/// Lok 1999) with the moment matrix `M_i = Σ_j V_j (x_j − x_i) ⊗ ∇_i W_ij`,
/// which is exactly `δ` for a complete, fine neighbourhood and
/// deficient within `κh` of a free surface or on coarse lattices.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum KernelCorrection {
    /// The default: [`KernelCorrection::Consistent`] for materials with
    /// deviatoric stress (solids, granular media), whose stress must exert
    /// no torque and whose rigid rotation must make no strain;
    /// [`KernelCorrection::None`] for fluids, whose pressure forces are
    /// central and conserve angular momentum with the plain gradient.
    #[default]
    Auto,
    /// Plain kernel gradients everywhere. The velocity gradient of a rigid
    /// rotation is then not zero near a free surface: the strain rate it
    /// shows builds a stress that brakes a spinning solid (a sphere loses
    /// its spin within a turn).
    None,
    /// `∇v_i = G_i · M_i⁻¹`: the velocity gradient (strain and rotation rates,
    /// `dρ/dt`) is exact for linear velocity fields, also at free surfaces,
    /// so a rigid rotation has zero strain rate to round-off. Momentum and
    /// energy keep the plain symmetric gradient, so momentum, angular
    /// momentum (for central forces) and energy stay conserved to round-off.
    /// Where a particle's neighbourhood cannot support the inverse (an
    /// isolated particle, a pair, a line or a plane of particles, a sparse
    /// fragment: support quality `q = det M/(tr M/d)^{d−1}` below 0.15) the
    /// correction is blended towards the plain gradient, which it reaches at
    /// `q = 0.05`.
    VelocityGradient,
    /// As `VelocityGradient`, and the momentum and energy equations use the
    /// pair gradient `½(L_i + L_j)·∇_i W_ij`, `L = M⁻ᵀ`. Still antisymmetric in
    /// the pair, so momentum and energy stay conserved to round-off; the pair
    /// forces are no longer central, so angular momentum is conserved only to
    /// the discretisation error. Restores most of the stiffness of thin
    /// structures whose particles all lie near a free surface, but the
    /// inverse moment matrix grows large at corners and such runs can go
    /// unstable over long times; it does not cure the soft bending of the
    /// oscillating plate (both measured in docs/verification.md). Use with
    /// care.
    Full,
    /// The variationally consistent corrected SPH of Bonet & Lok (1999):
    /// the corrected gradient `L_i ∇_i W_ij` (`L_i = M_i⁻¹`, with the same
    /// fallback as `VelocityGradient`) enters the velocity gradient and, with
    /// each particle's own correction on its own stress, the momentum
    /// equation `dv_i/dt = Σ_j m_j (σ_i L_i + σ_j L_j) ∇_i W_ij /(ρ_i ρ_j)`;
    /// the energy equation is `du_i/dt = σ_i : ∇v_i / ρ_i` with that same
    /// velocity gradient. Pair forces stay antisymmetric (momentum to
    /// round-off), the work of the stress on the velocity is exactly the
    /// internal energy it makes (energy to round-off, also with the density
    /// rate of the corrected divergence), and since `Σ_j V_j x_ji ⊗ L_i ∇W_ij
    /// = I` wherever the inverse applies in full, the stress's torque
    /// vanishes: angular momentum is conserved to round-off for any symmetric
    /// stress, not only for central (pressure) forces. Where the inverse
    /// applies only in part (support quality below 0.15, the blend
    /// `L_i = w M_i⁻¹ + (1 − w) I`), the pressure acts through `L_i` and the
    /// deviatoric stress through `w M_i⁻¹` alone, both torque-free (`L_i M_i`
    /// is symmetric, `w M_i⁻¹ M_i = w I`), with the stress power of the same
    /// split; a particle without support (`w = 0`) exerts its pressure only.
    /// A rigid rotation has
    /// zero strain rate. Viscosity and artificial stress keep their plain
    /// pair forms. Costs a 3 × 3 tensor per particle (72 B) and one
    /// tensor–vector product per pair. Less proven than the plain form on
    /// thin structures and granular piles (docs/verification.md).
    Consistent,
    /// The velocity gradient from a weighted least-squares fit with linear
    /// and quadratic terms (moving least squares), exact for quadratic
    /// velocity fields also at free surfaces, where the first-order
    /// `VelocityGradient` evaluates a bending strain at the centroid of the
    /// one-sided neighbourhood, a fraction of `h` inside the body. Momentum
    /// and energy keep the plain symmetric gradient (conserved to round-off,
    /// as with `VelocityGradient`). Costs a 5 × 5 (2D) or 9 × 9 (3D) solve
    /// per particle and evaluation, nothing per particle in memory. For thin
    /// bending structures; what it leaves of the oscillating plate's error
    /// is the surface particles' momentum equation (docs/verification.md).
    Quadratic,
}

/// The wave speed at the head of the Courant limit's signal speed,
/// `dt = C_cfl h / (c_s + 1.2 (α c + β max_j |μ_ij|))` (Monaghan 1992 with
/// the factor of Monaghan & Gingold; the viscous part only where a
/// viscosity is on).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum SignalSpeed {
    /// The fastest wave the material carries: the longitudinal elastic
    /// speed `c_L = (c² + 4μ/3ρ)^½` with the shear modulus the rheology
    /// still gives (damage and yielding lower it; `c` in a fluid). Leapfrog
    /// is stable below a Courant factor of order one on this speed
    /// (measured in docs/verification.md).
    #[default]
    Longitudinal,
    /// The bulk sound speed `c` of the equation of state, as the seed's
    /// code and most hydrodynamic SPH write it. Longer steps in intact rock
    /// (`c_L/c` = 1.46 for basalt at rest), whose shear waves the Courant
    /// factor must then cover by itself.
    Bulk,
}

impl SignalSpeed {
    /// Both, in the order of their names.
    pub const ALL: [Self; 2] = [Self::Longitudinal, Self::Bulk];

    /// The name scene files and flags use: `longitudinal` or `bulk`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Longitudinal => "longitudinal",
            Self::Bulk => "bulk",
        }
    }

    /// The signal speed of a [`name`](Self::name).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// Periodic boundaries: for each axis, `Some((lo, hi))` makes `[lo, hi)` a
/// period.
#[derive(Copy, Clone, Debug, PartialEq, Default)]
pub struct Periodicity {
    /// Per axis.
    pub axes: [Option<(f64, f64)>; 3],
}

impl Periodicity {
    /// No periodic axis.
    pub const NONE: Self = Self { axes: [None; 3] };

    /// Make axis `axis` (0, 1, 2) periodic over `[lo, hi)`.
    pub fn with_axis(mut self, axis: usize, lo: f64, hi: f64) -> Self {
        self.axes[axis] = Some((lo, hi));
        self
    }

    /// True if any axis is periodic.
    pub fn any(&self) -> bool {
        self.axes.iter().any(|a| a.is_some())
    }

    /// Box lengths (0 for open axes).
    pub fn lengths(&self) -> DVec3 {
        let l = |a: Option<(f64, f64)>| a.map_or(0.0, |(lo, hi)| hi - lo);
        DVec3::new(l(self.axes[0]), l(self.axes[1]), l(self.axes[2]))
    }

    /// The minimum-image displacement of two positions inside the box
    /// (`|d_k| < L_k` on periodic axes, as positions are kept wrapped).
    #[inline(always)]
    pub fn minimum_image(&self, mut d: DVec3, lengths: DVec3) -> DVec3 {
        for k in 0..3 {
            let l = lengths[k];
            if l > 0.0 {
                if d[k] > 0.5 * l {
                    d[k] -= l;
                } else if d[k] < -0.5 * l {
                    d[k] += l;
                }
            }
        }
        d
    }

    /// Wrap a position into the box.
    #[inline]
    pub fn wrap(&self, mut x: DVec3) -> DVec3 {
        for k in 0..3 {
            if let Some((lo, hi)) = self.axes[k] {
                let l = hi - lo;
                let mut c = x[k];
                c = lo + (c - lo).rem_euclid(l);
                if c >= hi {
                    c = lo;
                }
                x[k] = c;
            }
        }
        x
    }

    fn validate(&self) -> Result<(), ParameterError> {
        for (k, a) in self.axes.iter().enumerate() {
            if let Some((lo, hi)) = a {
                let name = ["periodic.x", "periodic.y", "periodic.z"][k];
                if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                    return Err(ParameterError::new("Periodicity", name, hi - lo, "finite with hi > lo"));
                }
            }
        }
        Ok(())
    }
}

/// All options of the SPH right-hand side.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SphConfig {
    /// Density by continuity or summation.
    pub density: DensityMode,
    /// Constant or density-following smoothing length.
    pub smoothing: SmoothingMode,
    /// Artificial viscosity (`None`: off), one of the standard terms
    /// ([`crate::terms::StandardTerms`]; a builder given its own terms reads
    /// neither this nor the next two).
    pub viscosity: Option<ArtificialViscosity>,
    /// Artificial stress (`None`: off).
    pub artificial_stress: Option<ArtificialStress>,
    /// XSPH velocity smoothing factor ε ([`crate::terms::Xsph`]; `None`: off).
    pub xsph: Option<f64>,
    /// Kernel-gradient normalisation (off by default: the seed's equations).
    pub kernel_correction: KernelCorrection,
    /// Periodic axes.
    pub periodic: Periodicity,
    /// Verlet skin of the neighbour lists in units of the largest `h`: lists
    /// are rebuilt only when an unlisted pair may have closed to within the
    /// support, `|Δx|₁ + |Δx|₂ + κ Δh_max ≥ skin` with `|Δx|₁`, `|Δx|₂` the
    /// two largest displacements (of two particles) since the last build.
    /// 0 rebuilds every evaluation.
    pub neighbour_skin: f64,
    /// Steps between renumberings of the particles along the Z-order curve
    /// (0: never; the simulation always sorts them so when it is built).
    /// Where particles travel far from where they started, as the bodies
    /// of a collision do, the neighbours of a particle drift apart in
    /// memory; renumbering brings them back together. It changes the
    /// order of the sums over neighbours, so a run's last digits.
    pub reorder_every: u64,
    /// Stress floor of the relative-change time-step limit, as a strain:
    /// `dt ≤ C_r (|S| + ε_f ρ c_L²)/|Ṡ|`.
    pub stress_change_floor: f64,
    /// Lowest density the continuity equation may reach (0: none). Where a
    /// pair or a few particles of sparse debris fly apart while each stays in
    /// the other's growing support (`h ∝ ρ^(-1/d)`), the plain gradient's
    /// `V_j = m_j/ρ_j` weights drive their densities down without bound; the
    /// floor keeps density, `h` and `V_j` finite, as OpenSPH's density range
    /// does (Ševeček et al. 2017, A&A 604; 10 kg/m³ by default there). It
    /// touches only particles far below their material's density, whose
    /// pressure is then that of the floor.
    pub density_floor: f64,
    /// The wave speed of the Courant limit (default: the longitudinal).
    pub signal_speed: SignalSpeed,
}

impl Default for SphConfig {
    fn default() -> Self {
        Self {
            density: DensityMode::Continuity,
            smoothing: SmoothingMode::Constant,
            viscosity: Some(ArtificialViscosity::default()),
            artificial_stress: None,
            xsph: None,
            kernel_correction: KernelCorrection::Auto,
            periodic: Periodicity::NONE,
            neighbour_skin: 0.2,
            reorder_every: 0,
            stress_change_floor: 0.05,
            density_floor: 0.0,
            signal_speed: SignalSpeed::Longitudinal,
        }
    }
}

impl SphConfig {
    /// The options with [`KernelCorrection::Auto`] resolved for a rheology
    /// with (`true`) or without deviatoric stress.
    pub fn resolved(mut self, has_deviatoric_stress: bool) -> Self {
        if self.kernel_correction == KernelCorrection::Auto {
            self.kernel_correction =
                if has_deviatoric_stress { KernelCorrection::Consistent } else { KernelCorrection::None };
        }
        self
    }

    /// Check every option.
    pub fn validate(&self) -> Result<(), ParameterError> {
        const M: &str = "SphConfig";
        if let SmoothingMode::FollowDensity { eta } = self.smoothing {
            sped_math::error::require_positive(M, "smoothing.eta", eta)?;
        }
        // (The standard terms' parameters, checked by the terms.)
        crate::terms::standard_terms(self).validate()?;
        require_non_negative(M, "neighbour_skin", self.neighbour_skin)?;
        require_non_negative(M, "stress_change_floor", self.stress_change_floor)?;
        require_non_negative(M, "density_floor", self.density_floor)?;
        self.periodic.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signal_speeds_read_back_from_their_names() {
        for s in SignalSpeed::ALL {
            assert_eq!(SignalSpeed::from_name(s.name()), Some(s));
        }
        assert_eq!(SignalSpeed::from_name("shear"), None);
    }

    #[test]
    fn minimum_image_and_wrap() {
        let p = Periodicity::NONE.with_axis(0, 0.0, 10.0);
        let l = p.lengths();
        assert_eq!(p.minimum_image(DVec3::new(9.0, 9.0, 0.0), l), DVec3::new(-1.0, 9.0, 0.0));
        assert_eq!(p.wrap(DVec3::new(-0.5, 20.0, 0.0)), DVec3::new(9.5, 20.0, 0.0));
        assert_eq!(p.wrap(DVec3::new(10.0, 0.0, 0.0)).x, 0.0);
    }

    #[test]
    fn rejects_bad_options() {
        let c = SphConfig { xsph: Some(-1.0), ..Default::default() };
        assert!(c.validate().is_err());
        let c = SphConfig { periodic: Periodicity::NONE.with_axis(1, 1.0, 1.0), ..Default::default() };
        assert!(c.validate().is_err());
        assert!(SphConfig::default().validate().is_ok());
    }
}
