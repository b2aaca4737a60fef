//! Collisions of two self-gravitating bodies: placing them so that they
//! meet at the intended speed and angle, and building the seed's scene.
//!
//! The bodies are put at the contact state (centres `R1 + R2` apart, the
//! line of centres at the impact angle θ to the relative velocity, 0 =
//! head-on) and their relative motion is integrated backwards under
//! point-mass gravity (fourth-order Runge–Kutta, steps of 1e-4 of the
//! current `r/|v|`, the last one cut to land on the separation) to a
//! separation of `2(R1 + R2)` (as Sugiura's code does). A bound orbit whose
//! apocentre is inside that separation never reaches it: then
//! [`SpedError::Configuration`] says so (head-on, two 50 km basalt bodies
//! below ≈ 43 m/s).

use crate::prelude::*;
use sped_math::ParameterError;
use sped_rheology::{BenzAsphaug, Collins, DamageState, Weibull, deal_flaws};

/// Positions and velocities of the two bodies' centres in the centre-of-mass
/// frame, and the time they take to reach contact.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Placement {
    /// Target centre.
    pub target_position: DVec3,
    /// Target velocity.
    pub target_velocity: DVec3,
    /// Impactor centre.
    pub impactor_position: DVec3,
    /// Impactor velocity.
    pub impactor_velocity: DVec3,
    /// Time from the placement to contact (s).
    pub time_to_contact: f64,
}

type State = (DVec3, DVec3);

fn rk4(mu: f64, (x, v): State, dt: f64) -> State {
    let acc = |x: DVec3| -x * (mu / x.length().powi(3));
    let (k1x, k1v) = (v, acc(x));
    let (k2x, k2v) = (v + k1v * (0.5 * dt), acc(x + k1x * (0.5 * dt)));
    let (k3x, k3v) = (v + k2v * (0.5 * dt), acc(x + k2x * (0.5 * dt)));
    let (k4x, k4v) = (v + k3v * dt, acc(x + k3x * dt));
    (x + (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * (dt / 6.0), v + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (dt / 6.0))
}

/// Integrate the relative motion `(x, v)` under `μ = G(M1 + M2)` by `dt_sign`
/// (+1 forward, −1 backward) until `|x|` reaches `radius` (growing when
/// `outward`); returns the state there and the time taken.
pub fn two_body_until(mu: f64, start: State, radius: f64, dt_sign: f64, outward: bool) -> Option<(State, f64)> {
    let mut s = start;
    let mut t = 0.0;
    let reached = |x: DVec3| if outward { x.length() >= radius } else { x.length() <= radius };
    for _ in 0..10_000_000 {
        let dt = 1e-4 * s.0.length() / s.1.length().max(1e-300) * dt_sign;
        let next = rk4(mu, s, dt);
        if reached(next.0) {
            // Bisect the step to land on the radius.
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if reached(rk4(mu, s, dt * mid).0) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Some((rk4(mu, s, dt * hi), t + (dt * hi).abs()));
        }
        s = next;
        t += dt.abs();
    }
    None
}

/// Place two bodies (masses `m1` target, `m2` impactor, radii `r1`, `r2`)
/// so that they touch with relative speed `speed` at impact angle
/// `angle_deg`, starting `separation` apart (centre to centre).
pub fn place_bodies(
    g: f64,
    (m1, r1): (f64, f64),
    (m2, r2): (f64, f64),
    speed: f64,
    angle_deg: f64,
    separation: f64,
) -> Result<Placement, SpedError> {
    for (name, v) in [("speed", speed), ("separation", separation), ("m1", m1), ("m2", m2), ("r1", r1), ("r2", r2)] {
        sped_math::error::require_positive("place_bodies", name, v)?;
    }
    if !(0.0..90.0).contains(&angle_deg) {
        return Err(ParameterError::new("place_bodies", "angle_deg", angle_deg, "in [0, 90)").into());
    }
    let contact = r1 + r2;
    let th = angle_deg.to_radians();
    // Impactor relative to target: offset by the angle, moving along +x.
    let x = DVec3::new(-th.cos(), th.sin(), 0.0) * contact;
    let v = DVec3::new(speed, 0.0, 0.0);
    let mu = g * (m1 + m2);
    let energy = 0.5 * speed * speed - mu / contact;
    if separation > contact && energy < 0.0 {
        let a = -mu / (2.0 * energy);
        let h = x.cross(v).length();
        let e = (1.0 - h * h / (mu * a)).max(0.0).sqrt();
        if a * (1.0 + e) < separation {
            return Err(SpedError::Configuration(format!(
                "bodies meeting at {speed} m/s and {angle_deg}° are bound with apocentre {:.4e} m, inside the \
                 starting separation {separation:.4e} m: use a higher speed or a smaller separation",
                a * (1.0 + e)
            )));
        }
    }
    let ((xs, vs), time) = if separation > contact {
        two_body_until(mu, (x, v), separation, -1.0, true)
            .ok_or_else(|| SpedError::Configuration("back-integration did not reach the separation".into()))?
    } else {
        ((x, v), 0.0)
    };
    let (f1, f2) = (m2 / (m1 + m2), m1 / (m1 + m2));
    Ok(Placement {
        target_position: -xs * f1,
        target_velocity: -vs * f1,
        impactor_position: xs * f2,
        impactor_velocity: vs * f2,
        time_to_contact: time,
    })
}

/// The seed's rock: Hooke, Collins strength blended with friction, and
/// Benz–Asphaug fracture.
pub type Rock = Solid<Collins, BenzAsphaug>;

/// The rocks a collision's bodies can be made of: one Tillotson equation of
/// state, shear modulus, Collins strength and Weibull flaw distribution
/// each (see `docs/collisions.md` for every value's source). All four are
/// the same model type ([`Rock`] with [`Tillotson`]), so bodies of
/// different rock share one compiled solver.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum RockPreset {
    /// The seed's basalt: Tillotson and fracture of Benz & Asphaug (1999),
    /// Sugiura et al.'s Collins strength (Y0 = 10 MPa, μ_i = 1,
    /// Y_M = 3.5 GPa, μ_d = tan 40°).
    #[default]
    Basalt,
    /// Granite: Tillotson of Melosh (1989); μ = 25 GPa, Weibull
    /// k = 1e33 m⁻³, m = 6.2 (Spheral's and SPHLATCH's granite); Collins
    /// Y0 = 90 MPa, μ_i = 2, Y_M = 1.5 GPa, μ_d = 0.8 (miluphcuda's
    /// giant-collision granite).
    Granite,
    /// Water ice: Tillotson, μ = 2.8 GPa, Y_M = 1 GPa and Weibull
    /// k = 1.4e38 m⁻³, m = 9.6 of Benz & Asphaug (1999); the cohesion
    /// (1 MPa), μ_i = 1 and μ_d = 0.55 are assumptions of this library (no
    /// published Collins fit for ice was found).
    Ice,
    /// Iron: Tillotson of Benz, Slattery & Cameron (1987); μ = 76 GPa and a
    /// von Mises limit of 0.68 GPa (SPHLATCH's iron); cohesion 0.6 GPa
    /// (Spheral's iron), μ_i = 2, μ_d = 0.8 and basalt's flaws (k = 4e35
    /// m⁻³, m = 9) are assumptions, as in the codes these come from.
    Iron,
}

impl RockPreset {
    /// Every preset.
    pub const ALL: [Self; 4] = [Self::Basalt, Self::Granite, Self::Ice, Self::Iron];

    /// The name in flags and scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Basalt => "basalt",
            Self::Granite => "granite",
            Self::Ice => "ice",
            Self::Iron => "iron",
        }
    }

    /// The preset of `name` (as [`RockPreset::name`] writes it).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The Tillotson parameters.
    pub fn tillotson(self) -> TillotsonParameters {
        match self {
            Self::Basalt => TillotsonParameters::BASALT,
            Self::Granite => TillotsonParameters::GRANITE,
            Self::Ice => TillotsonParameters::ICE,
            Self::Iron => TillotsonParameters::IRON,
        }
    }

    /// Reference density (kg/m³).
    pub fn density(self) -> f64 {
        self.tillotson().reference_density
    }

    /// Shear modulus μ (Pa).
    pub fn shear_modulus(self) -> f64 {
        match self {
            Self::Basalt => 22.7e9,
            Self::Granite => 25e9,
            Self::Ice => 2.8e9,
            Self::Iron => 76e9,
        }
    }

    /// The flaw distribution.
    pub fn weibull(self) -> Weibull {
        match self {
            Self::Basalt | Self::Iron => Weibull::BASALT,
            Self::Granite => Weibull { k: 1e33, m: 6.2 },
            Self::Ice => Weibull { k: 1.4e38, m: 9.6 },
        }
    }

    /// The strength model.
    pub fn strength(self) -> Collins {
        let collins = |cohesion, intact_friction, limit, damaged_friction| Collins {
            cohesion,
            intact_friction,
            limit,
            damaged_friction,
            melt_energy: f64::INFINITY,
        };
        match self {
            Self::Basalt => Collins::sugiura_basalt(),
            Self::Granite => collins(90e6, 2.0, 1.5e9, 0.8),
            Self::Ice => collins(1e6, 1.0, 1e9, 0.55),
            Self::Iron => collins(0.6e9, 2.0, 0.68e9, 0.8),
        }
    }

    /// The equation of state and the rock model, checked.
    pub fn models(self) -> Result<(Tillotson, Rock), SpedError> {
        let t = self.tillotson();
        let eos = Tillotson::new(t)?;
        let rock = Solid::new(
            HookeElastic::new(self.shear_modulus())?,
            self.strength(),
            BenzAsphaug::new(t.a_modulus, self.shear_modulus(), t.reference_density, self.weibull().m)?,
        );
        Ok((eos, rock))
    }
}

/// What a body's rock holds together with at the start: its own flaws
/// (intact rock that fractures as it is loaded), or already fully damaged.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum Integrity {
    /// Intact rock with its Weibull flaws (the seed's bodies).
    #[default]
    Intact,
    /// Fully damaged from the start, with the rock's damaged friction: a
    /// rubble pile held by friction and gravity (Jutzi 2015's pre-shattered
    /// bodies).
    Shattered,
    /// Fully damaged and without friction: no tension and no yield stress,
    /// a fluid held by gravity alone (the strengthless bodies of the
    /// gravity regime's scaling laws, Leinhardt & Stewart 2012).
    Strengthless,
}

impl Integrity {
    /// Every variant.
    pub const ALL: [Self; 3] = [Self::Intact, Self::Shattered, Self::Strengthless];

    /// The name in flags and scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Intact => "intact",
            Self::Shattered => "shattered",
            Self::Strengthless => "strengthless",
        }
    }

    /// The variant of `name` (as [`Integrity::name`] writes it).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// One body of a collision: a hydrostatic sphere of one rock on an HCP
/// lattice, possibly spinning.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CollisionBody {
    /// Radius (m).
    pub radius: f64,
    /// Rock.
    pub material: RockPreset,
    /// Intact, shattered or strengthless at the start.
    pub integrity: Integrity,
    /// Particles (about: the lattice inside the sphere decides).
    pub particles: usize,
    /// Rigid spin about its centre (angular velocity, rad/s).
    pub spin: DVec3,
}

impl CollisionBody {
    /// A body at rest.
    pub fn new(radius: f64, material: RockPreset, particles: usize) -> Self {
        Self { radius, material, integrity: Integrity::Intact, particles, spin: DVec3::ZERO }
    }

    /// The same body, intact, shattered or strengthless.
    pub fn with_integrity(mut self, integrity: Integrity) -> Self {
        self.integrity = integrity;
        self
    }

    /// The equation of state and the rock model of this body: its preset's
    /// ([`RockPreset::models`]), without friction where it is strengthless.
    pub fn models(&self) -> Result<(Tillotson, Rock), SpedError> {
        let (eos, mut rock) = self.material.models()?;
        if self.integrity == Integrity::Strengthless {
            // Fully damaged rock yields at `μ_d P` (Collins); with `μ_d = 0`
            // at zero deviatoric stress, and damage takes its tension.
            rock.yield_criterion.damaged_friction = 0.0;
        }
        Ok((eos, rock))
    }

    /// Spinning with period `period` (s) about `axis` (any length but zero).
    pub fn with_spin_period(mut self, period: f64, axis: DVec3) -> Self {
        self.spin = axis.normalize_or_zero() * (2.0 * std::f64::consts::PI / period);
        self
    }

    /// The spacing `R (4π/3N)^{1/3}` of `N` = [`CollisionBody::particles`]
    /// particles of volume `dx³` filling the sphere.
    pub fn nominal_spacing(&self) -> f64 {
        self.radius * (4.0 / 3.0 * std::f64::consts::PI / self.particles as f64).cbrt()
    }

    /// The particle spacing: `dx = R (4π/3n)^{1/3}` for the count `n` of
    /// [`CollisionBody::placed_particles`], so that the `n` particles of
    /// volume `dx³` (mass `ρ0 dx³`) hold the sphere's volume and mass
    /// exactly. At the nominal spacing ([`CollisionBody::nominal_spacing`])
    /// where the lattice's shells cross the surface sets the count, and the
    /// mass with it: 967 of 1 000 (3.3 % light), 57 of 63 at 25 km (9.5 %
    /// light).
    pub fn spacing(&self) -> f64 {
        self.lattice().spacing
    }

    /// The particles the body is placed with: the whole shells of its HCP
    /// lattice ([`hcp_ball`](crate::core::scene::hcp_ball)) nearest
    /// [`CollisionBody::particles`] in number (within one shell: 51 for
    /// 50, 991 for 1 000, 16 001 for 16 000).
    pub fn placed_particles(&self) -> usize {
        self.lattice().count
    }

    /// The lattice of the body: the ball's HCP lattice scales with its
    /// spacing (the points of spacing `dx` inside `r` are the unit
    /// lattice's inside `r/dx`), so its shells' cumulative counts are
    /// those of the unit lattice; the one nearest the requested count
    /// sets `n`, and `dx` follows from `n dx³ = (4π/3) R³`.
    fn lattice(&self) -> Lattice {
        use crate::core::scene::hcp_ball;
        let n0 = self.particles.max(1);
        if n0 > LATTICE_MATCH_LIMIT {
            // (Too many to place for a check: the count the memory check
            // refuses, or a surface error under 0.1 %.)
            return Lattice { spacing: self.nominal_spacing(), count: n0, cut: self.radius };
        }
        // The unit lattice's radii, sorted, out past 1.25 N (and a shell).
        let reach = (3.0 * (1.25 * n0 as f64 + 64.0) / (4.0 * std::f64::consts::PI)).cbrt() + 1.5;
        let mut radii: Vec<f64> = hcp_ball(DVec3::ZERO, reach, 1.0).iter().map(|p| p.length()).collect();
        radii.sort_by(f64::total_cmp);
        // Whole shells: counts `c` with a gap after the c-th radius (radii
        // equal to 1e-9 of a spacing are one shell).
        let shell_ends = (1..radii.len()).filter(|&c| radii[c] - radii[c - 1] > 1e-9);
        let c = shell_ends.min_by_key(|&c| (c as i64 - n0 as i64).unsigned_abs()).unwrap_or(n0);
        let spacing = self.radius * (4.0 / 3.0 * std::f64::consts::PI / c as f64).cbrt();
        let next = radii.get(c).copied().unwrap_or(radii[c - 1] + 1.0);
        let cut = 0.5 * (radii[c - 1] + next) * spacing;
        debug_assert_eq!(hcp_ball(DVec3::ZERO, cut, spacing).len(), c);
        Lattice { spacing, count: c, cut }
    }

    /// The mass of the uncompressed sphere, `ρ0 (4π/3) R³`.
    pub fn nominal_mass(&self) -> f64 {
        self.material.density() * 4.0 / 3.0 * std::f64::consts::PI * self.radius.powi(3)
    }

    /// The spin rate at which a strengthless sphere of this density flies
    /// apart at its equator, `sqrt((4π/3) G ρ0)` (rad/s).
    pub fn breakup_rate(&self, g: f64) -> f64 {
        (4.0 / 3.0 * std::f64::consts::PI * g * self.material.density()).sqrt()
    }

    /// The particle count at `spacing`, `(4π/3) (R/dx)³`, rounded.
    pub fn particles_at_spacing(radius: f64, spacing: f64) -> usize {
        (4.0 / 3.0 * std::f64::consts::PI * (radius / spacing).powi(3)).round() as usize
    }

    fn check(&self, which: &str, g: f64) -> Result<(), SpedError> {
        let bad = |what: &str, v: f64, need: &str| {
            Err(SpedError::Configuration(format!("the {which}'s {what} is {v}: it must be {need}")))
        };
        if !(self.radius > 0.0) || !self.radius.is_finite() {
            return bad("radius", self.radius, "a positive length in metres");
        }
        if self.particles < MIN_PARTICLES_PER_BODY {
            return bad(
                "particle count",
                self.particles as f64,
                "at least 50 (fewer cannot resolve a body's shape: the remnant's axes would be noise)",
            );
        }
        if !self.spin.is_finite() {
            return Err(SpedError::Configuration(format!("the {which}'s spin {} is not finite", self.spin)));
        }
        let (w, w_max) = (self.spin.length(), self.breakup_rate(g));
        if w >= w_max {
            let period = |w: f64| 2.0 * std::f64::consts::PI / w / 3600.0;
            return Err(SpedError::Configuration(format!(
                "the {which}'s spin period {:.3} h is at or below the breakup period {:.3} h of a strengthless {} \
                 sphere (its equator would leave the surface): spin it more slowly",
                period(w),
                period(w_max),
                self.material.name()
            )));
        }
        Ok(())
    }
}

/// The physical set-up of a collision as placed, stated before it runs
/// and in its result line ([`CollisionBuilder::summary`]).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CollisionSummary {
    /// The target as placed.
    pub target: PlacedBody,
    /// The impactor as placed.
    pub impactor: PlacedBody,
    /// `M_impactor / M_target`.
    pub mass_ratio: f64,
    /// `Q_R = ½ μ v² / M_tot` (J/kg), `μ` the reduced mass, `v` the speed
    /// at contact (Leinhardt & Stewart 2012, eq. 1).
    pub specific_energy: f64,
    /// The mutual escape speed at contact (m/s).
    pub escape_speed: f64,
    /// Leinhardt & Stewart's catastrophic threshold `Q*'_RD` of this total
    /// mass and mass ratio, head-on (J/kg), for `c*` = 1.9 (small bodies)
    /// and 5 (strengthless): an estimate, to set `Q_R` against.
    pub catastrophic_threshold: [f64; 2],
}

/// One body as placed.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PlacedBody {
    /// The particles asked for.
    pub particles_requested: usize,
    /// The particles placed ([`CollisionBody::placed_particles`]).
    pub particles: usize,
    /// Its mass (kg): `ρ0 dx³` a particle.
    pub mass: f64,
    /// The radius of a sphere of that mass at the rock's density (m).
    pub radius_of_mass: f64,
    /// Particle spacing (m).
    pub spacing: f64,
}

impl PlacedBody {
    fn of(body: &CollisionBody) -> Self {
        let lattice = body.lattice();
        let rho = body.material.density();
        let mass = rho * lattice.count as f64 * lattice.spacing.powi(3);
        Self {
            particles_requested: body.particles,
            particles: lattice.count,
            mass,
            radius_of_mass: (3.0 * mass / (4.0 * std::f64::consts::PI * rho)).cbrt(),
            spacing: lattice.spacing,
        }
    }
}

/// Above this many particles a body is placed at its nominal spacing: the
/// lattice is not worked out shell by shell (the unit lattice's radii
/// would be sorted on every call), and the shells' crossing of the surface
/// costs its mass little (at the nominal spacing: 1 000 → 967, −3.3 %;
/// 10⁵ → 100 177, +0.18 %; 2 × 10⁶ → 1 999 393, −0.03 %).
const LATTICE_MATCH_LIMIT: usize = 2_000_000;

/// A body's lattice: spacing, count, and the radius it is cut at.
#[derive(Copy, Clone, Debug)]
struct Lattice {
    spacing: f64,
    count: usize,
    cut: f64,
}

/// The fewest particles per body the collision accepts.
pub const MIN_PARTICLES_PER_BODY: usize = 50;

/// Two bodies (material 0: target, 1: impactor), each a hydrostatic sphere
/// of its own rock on an HCP lattice with its own flaws and spin, placed by
/// [`place_bodies`] at `separation_factor (R1 + R2)`.
#[derive(Clone, Debug)]
pub struct CollisionBuilder {
    /// The target.
    pub target: CollisionBody,
    /// The impactor.
    pub impactor: CollisionBody,
    /// Impact speed (m/s).
    pub speed: f64,
    /// Impact angle (degrees, 0 = head-on).
    pub angle_deg: f64,
    /// Starting separation over `R1 + R2`.
    pub separation_factor: f64,
    /// Smoothing length over spacing.
    pub h_over_dx: f64,
    /// Flaw seed (the impactor uses `seed + 1`).
    pub seed: u64,
    /// Gravitational constant.
    pub gravitational_constant: f64,
}

impl CollisionBuilder {
    /// Two equal 50 km basalt bodies of `particles` each, the seed's scene.
    pub fn equal_basalt(particles: usize, speed: f64, angle_deg: f64) -> Self {
        let body = CollisionBody::new(50e3, RockPreset::Basalt, particles);
        Self::two_bodies(body, body, speed, angle_deg)
    }

    /// Any two bodies.
    pub fn two_bodies(target: CollisionBody, impactor: CollisionBody, speed: f64, angle_deg: f64) -> Self {
        Self {
            target,
            impactor,
            speed,
            angle_deg,
            separation_factor: 2.0,
            h_over_dx: 1.3,
            seed: 1,
            gravitational_constant: GRAVITATIONAL_CONSTANT,
        }
    }

    /// The impact angle of impact parameter `b` (in units of `R1 + R2`,
    /// `0 ≤ b < 1`): `θ = asin b` (degrees), rounded to 1e-10° (so that
    /// `b = 0.5` is 30°, not 30.000000000000004°, in results and file names).
    pub fn angle_of_impact_parameter(b: f64) -> f64 {
        (b.asin().to_degrees() * 1e10).round() / 1e10
    }

    /// The pair's free-fall time `1/sqrt(G ρ̄)` (s), `ρ̄` the two bodies'
    /// uncompressed mass over their volume: the clock of a collision's
    /// aftermath (2356 s for basalt), in which its end time and its settle
    /// rule count.
    pub fn free_fall_time(&self) -> f64 {
        let volume = |b: &CollisionBody| 4.0 / 3.0 * std::f64::consts::PI * b.radius.powi(3);
        let mass = self.target.nominal_mass() + self.impactor.nominal_mass();
        let density = mass / (volume(&self.target) + volume(&self.impactor));
        1.0 / (self.gravitational_constant * density).sqrt()
    }

    /// The target's particle spacing (the remnant's calipers resolve it).
    pub fn spacing(&self) -> f64 {
        self.target.spacing()
    }

    /// Check the scene before anything is built: each body (radius, at
    /// least [`MIN_PARTICLES_PER_BODY`] particles, spin below breakup), the
    /// speed and angle, and that the bodies, meeting as asked, were ever
    /// apart by the starting separation (a bound pair whose apocentre is
    /// inside it never was), from their uncompressed masses.
    pub fn validate(&self) -> Result<(), SpedError> {
        let g = self.gravitational_constant;
        self.target.check("target", g)?;
        self.impactor.check("impactor", g)?;
        if !(self.h_over_dx > 0.0) || !(self.separation_factor >= 1.0) {
            return Err(SpedError::Configuration(format!(
                "smoothing length over spacing {} (> 0) or separation factor {} (≥ 1) out of range",
                self.h_over_dx, self.separation_factor
            )));
        }
        place_bodies(
            g,
            (self.target.nominal_mass(), self.target.radius),
            (self.impactor.nominal_mass(), self.impactor.radius),
            self.speed,
            self.angle_deg,
            self.separation_factor * (self.target.radius + self.impactor.radius),
        )
        .map(|_| ())
    }

    /// The set-up as the bodies will be placed: counts, masses, the mass
    /// ratio, `Q_R`, the escape speed and Leinhardt & Stewart's threshold
    /// (worked out from the lattices, without placing a particle).
    pub fn summary(&self) -> CollisionSummary {
        use crate::analysis::scaling;
        let (t, i) = (PlacedBody::of(&self.target), PlacedBody::of(&self.impactor));
        let g = self.gravitational_constant;
        let total = t.mass + i.mass;
        let gamma = i.mass.min(t.mass) / i.mass.max(t.mass);
        let threshold = |c: f64| scaling::unequal_mass_threshold(scaling::catastrophic_threshold(c, g, total), gamma);
        CollisionSummary {
            target: t,
            impactor: i,
            mass_ratio: i.mass / t.mass,
            specific_energy: scaling::specific_energy(t.mass, i.mass, self.speed),
            escape_speed: scaling::mutual_escape_speed(g, (t.mass, t.radius_of_mass), (i.mass, i.radius_of_mass)),
            catastrophic_threshold: [threshold(scaling::C_STAR_STRONG), threshold(scaling::C_STAR_STRENGTHLESS)],
        }
    }

    /// The particles (material 0: target, 1: impactor) and the placement
    /// of the bodies.
    pub fn particles(&self) -> Result<(Particles<DamageState>, Placement), SpedError> {
        self.validate()?;
        let g = self.gravitational_constant;
        let mut bodies = Vec::new();
        for (k, body) in [(0u32, self.target), (1u32, self.impactor)] {
            let (eos, _) = body.models()?;
            let lattice = body.lattice();
            let dx = lattice.spacing;
            let mut p: Particles<DamageState> = Particles::new();
            let n = Body::sphere(DVec3::ZERO, lattice.cut)
                .spacing(dx)
                .smoothing_length(self.h_over_dx * dx)
                .material(k)
                .spin(body.spin)
                .add_hydrostatic(&mut p, &eos, g, |_| {})?
                .len();
            let flaws = match body.integrity {
                Integrity::Intact => {
                    deal_flaws(body.material.weibull(), n as f64 * dx.powi(3), n, self.seed + k as u64)?
                }
                Integrity::Shattered | Integrity::Strengthless => vec![DamageState::fully_damaged(); n],
            };
            let mass: f64 = p.mass.iter().sum();
            bodies.push((p, flaws, mass));
        }
        let placement = place_bodies(
            g,
            (bodies[0].2, self.target.radius),
            (bodies[1].2, self.impactor.radius),
            self.speed,
            self.angle_deg,
            self.separation_factor * (self.target.radius + self.impactor.radius),
        )?;
        let mut out = Particles::new();
        for (k, (p, flaws, _)) in bodies.into_iter().enumerate() {
            let (x0, v0) = if k == 0 {
                (placement.target_position, placement.target_velocity)
            } else {
                (placement.impactor_position, placement.impactor_velocity)
            };
            for i in 0..p.len() {
                let mut init =
                    ParticleInit::new(p.position[i] + x0, p.mass[i], p.density[i], p.smoothing_length[i], k as u32);
                // (The body's own spin, then its orbital motion.)
                init.velocity = p.velocity[i] + v0;
                init.rheology_state = flaws[i];
                out.push(init);
            }
        }
        Ok((out, placement))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The set-up of the seed's bodies at 200 m/s: equal masses, `Q_R =
    /// v²/8 = 5 000 J/kg`, the mutual escape speed 61.4 m/s (the reference
    /// sheet) and the thresholds of `c*` 1.9 and 5 (2.452e3 and 6.454e3
    /// J/kg, by hand in `sped_analysis::scaling`'s tests).
    #[test]
    fn the_summary_states_the_seeds_set_up() {
        let s = CollisionBuilder::equal_basalt(1000, 200.0, 15.0).summary();
        assert_eq!((s.target.particles, s.target.particles_requested), (991, 1000));
        assert!((s.target.radius_of_mass / 50e3 - 1.0).abs() < 1e-12);
        assert!((s.mass_ratio - 1.0).abs() < 1e-12 && (s.specific_energy / 5000.0 - 1.0).abs() < 1e-12);
        assert!((s.escape_speed - 61.4).abs() < 0.05, "{}", s.escape_speed);
        assert!((s.catastrophic_threshold[0] / 2.452e3 - 1.0).abs() < 1e-3, "{:?}", s.catastrophic_threshold);
        assert!((s.catastrophic_threshold[1] / 6.454e3 - 1.0).abs() < 1e-3, "{:?}", s.catastrophic_threshold);
    }

    /// Each body's mass is its sphere's, `ρ0 (4π/3) R³`, at 50, 500 and
    /// 5 000 particles, for the 50 km target and a 25 km impactor (at the
    /// nominal spacing they are up to 9.5 % off): exact by construction
    /// (`n dx³ = V`), so to the rounding of the sums (1e-12), far inside
    /// the 1 % a user needs; the count is within a shell of the request
    /// (51 for 50, 491 for 500, 5 009 for 5 000: under 3 %) and the
    /// spacing within 1 % of the nominal.
    #[test]
    fn each_body_carries_its_spheres_mass() {
        for n in [50, 500, 5000] {
            let target = CollisionBody::new(50e3, RockPreset::Basalt, n);
            let impactor = CollisionBody::new(25e3, RockPreset::Basalt, n);
            let scene = CollisionBuilder::two_bodies(target, impactor, 200.0, 15.0);
            let (p, _) = scene.particles().unwrap();
            for (k, body) in [(0u32, target), (1u32, impactor)] {
                let mass: f64 = (0..p.len()).filter(|&i| p.material[i] == k).map(|i| p.mass[i]).sum();
                let placed = p.material.iter().filter(|&&m| m == k).count();
                assert_eq!(placed, body.placed_particles(), "{n}, body {k}");
                let err = (mass / body.nominal_mass() - 1.0).abs();
                assert!(err < 1e-12, "{n} per body, body {k}: mass off by {err:e}");
                let off = (placed as f64 / body.particles as f64 - 1.0).abs();
                assert!(off < 0.03, "{n}, body {k}: {placed} placed of {}", body.particles);
                assert!((body.spacing() / body.nominal_spacing() - 1.0).abs() < 0.01, "{n}, body {k}");
            }
        }
    }

    #[test]
    fn strengthless_and_shattered_bodies_start_fully_damaged() {
        use sped_rheology::YieldCriterion;
        let body = CollisionBody::new(50e3, RockPreset::Basalt, 60);
        for integrity in Integrity::ALL {
            assert_eq!(Integrity::from_name(integrity.name()), Some(integrity));
            let b = body.with_integrity(integrity);
            let mut scene = CollisionBuilder::two_bodies(b, body, 200.0, 0.0);
            scene.separation_factor = 1.2;
            let (p, _) = scene.particles().unwrap();
            let target: Vec<f64> =
                (0..p.len()).filter(|&i| p.material[i] == 0).map(|i| p.rheology_state[i].damage()).collect();
            let impactor_intact =
                (0..p.len()).filter(|&i| p.material[i] == 1).all(|i| p.rheology_state[i].damage() == 0.0);
            assert!(impactor_intact, "{integrity:?}: the other body keeps its own integrity");
            let (_, rock) = b.models().unwrap();
            // At 10 MPa of confining pressure, fully damaged: μ_d P (below
            // the intact strength, which caps it), or none.
            let y = rock.yield_criterion.yield_stress(1e7, 0.0, 1.0);
            match integrity {
                Integrity::Intact => assert!(target.iter().all(|&d| d == 0.0)),
                Integrity::Shattered => {
                    assert!(target.iter().all(|&d| d == 1.0));
                    assert!((y / (40f64.to_radians().tan() * 1e7) - 1.0).abs() < 1e-12, "{y}");
                }
                Integrity::Strengthless => {
                    assert!(target.iter().all(|&d| d == 1.0));
                    assert_eq!(y, 0.0);
                }
            }
        }
    }

    #[test]
    fn back_integration_meets_at_the_requested_speed_and_angle() {
        let g = GRAVITATIONAL_CONSTANT;
        let m = 1.4137e18;
        let r = 50e3;
        for (v, th) in [(50.0, 5.0), (200.0, 30.0), (100.0, 45.0), (400.0, 0.0)] {
            let p = place_bodies(g, (m, r), (m, r), v, th, 4.0 * r).unwrap();
            assert!(((p.impactor_position - p.target_position).length() / (4.0 * r) - 1.0).abs() < 1e-9);
            // Forward again, independently, to contact.
            let x = p.impactor_position - p.target_position;
            let u = p.impactor_velocity - p.target_velocity;
            let ((xc, vc), _) = two_body_until(g * 2.0 * m, (x, u), 2.0 * r, 1.0, false).unwrap();
            let speed = vc.length();
            let angle = (-xc).angle_between(vc).to_degrees();
            // The bound: within 0.5 % (RK4 at 1e-4 r/v reaches ~1e-9).
            assert!((speed / v - 1.0).abs() < 5e-3, "{v} {th}: {speed}");
            assert!((angle - th).abs() < 5e-3 * th.max(1.0), "{v} {th}: {angle}");
            // Centre-of-mass frame.
            assert!((p.target_velocity + p.impactor_velocity).length() < 1e-9 * v);
        }
        // Head-on at 30 m/s is bound inside 4R: rejected.
        assert!(matches!(place_bodies(g, (m, r), (m, r), 30.0, 0.0, 4.0 * r), Err(SpedError::Configuration(_))));
    }
}
