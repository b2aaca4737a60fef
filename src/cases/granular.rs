//! Granular flows of fully damaged rock (Jutzi 2015 friction): the column
//! collapse of Lube et al. (2005) / Lajeunesse et al. (2005), and the angle
//! of repose of a pile.
//!
//! 2D plane strain, `Solid<Friction, NoFracture>` with `μ_d = 0.382`
//! (Jutzi 2015's fit to Lajeunesse), a weakly compressible linear EOS with a
//! bulk sound speed of 10 sqrt(g H0) (density changes ≲ 1 %), uniform
//! gravity, and a rigid floor of fixed particles of the same material (so
//! the floor has the same friction). Piles are symmetric about x = 0: the
//! symmetry plane is the frictionless back wall of the experiments (a wall
//! of fixed particles would hold the column by friction, as in a silo).
//! The initial state is lithostatic (P = ρ g depth, zero deviatoric
//! stress). Lengths are half-widths, measured from x = 0.

use sped::prelude::*;
use sped::rheology::Friction;

/// Friction coefficient of Jutzi (2015) for Lajeunesse's glass beads.
pub const MU_D: f64 = 0.382;
const G: f64 = 9.81;
const RHO: f64 = 2500.0;
/// Rows of floor particles (the kernel support is 2.6 spacings).
const WALL: usize = 3;

/// Shape of the initial pile.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Pile {
    /// A column of half-width `L0 = 1` m and height `a L0`.
    Column {
        /// Aspect ratio `H0/L0`.
        aspect: f64,
    },
    /// A symmetric triangular pile of height 1 m whose sides slope at
    /// `angle` (degrees).
    Wedge {
        /// Slope angle (degrees).
        angle: f64,
    },
}

/// Parameters.
#[derive(Copy, Clone, Debug)]
pub struct GranularParams {
    /// Initial pile.
    pub pile: Pile,
    /// Particles across the pile's smaller dimension.
    pub resolution: usize,
    /// Run time in units of sqrt(H0/g).
    pub duration: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Kernel-gradient correction: the plain gradient by default here (with
    /// the consistent form a 35° pile slumps to 18.7°, below φ = 22.5°, at
    /// 12 and 16 particles in the height; the plain gradient gives 22.8° and
    /// 20.8°).
    pub kernel_correction: KernelCorrection,
}

impl GranularParams {
    /// A column of aspect ratio `a`, 12 particles across its smaller side,
    /// run for 10 sqrt(H0/g) (Lube's flows stop within ~3 sqrt(H0/g)).
    pub fn column(aspect: f64) -> Self {
        Self {
            pile: Pile::Column { aspect },
            resolution: 12,
            duration: 10.0,
            friction: MU_D,
            kernel_correction: KernelCorrection::None,
        }
    }
    /// A wedge of slope `angle` (degrees), 16 particles in its height.
    pub fn wedge(angle: f64) -> Self {
        Self {
            pile: Pile::Wedge { angle },
            resolution: 16,
            duration: 12.0,
            friction: MU_D,
            kernel_correction: KernelCorrection::None,
        }
    }
}

/// The deposit.
#[derive(Clone, Debug)]
pub struct GranularResult {
    /// Free particles.
    pub particles: usize,
    /// Initial length of the pile's base (m).
    pub initial_length: f64,
    /// Initial height (m).
    pub initial_height: f64,
    /// Final length of the deposit (front of the connected deposit, m).
    pub final_length: f64,
    /// Final height at the centre (m).
    pub final_height: f64,
    /// Slope of the deposit's free surface between 20 % and 80 % of its
    /// length (degrees, least squares).
    pub final_slope_deg: f64,
    /// Kinetic energy at the end over the potential energy of the initial
    /// pile above the floor.
    pub kinetic_over_potential: f64,
    /// Free particles further than 2 spacings from every other free particle.
    pub detached: usize,
    /// Profile (x, height) in bins of one spacing.
    pub profile: Vec<(f64, f64)>,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
}

impl GranularResult {
    /// Runout `(L∞ − L0)/L0`.
    pub fn runout(&self) -> f64 {
        (self.final_length - self.initial_length) / self.initial_length
    }
}

/// Lube et al. (2005) runout: `1.2 a` for `a ≲ 1.8`, `1.9 a^{2/3}` above
/// (the branches cross near a ≈ 4.1 for the power law; at a = 2 they differ
/// by ~25 %).
pub fn lube_runout(aspect: f64) -> f64 {
    if aspect < 1.8 { 1.2 * aspect } else { 1.9 * aspect.powf(2.0 / 3.0) }
}

/// Run one pile to rest.
pub fn run(p: GranularParams) -> Result<GranularResult, SpedError> {
    let (length, height) = match p.pile {
        Pile::Column { aspect } => (1.0, aspect),
        Pile::Wedge { angle } => (1.0 / angle.to_radians().tan(), 1.0),
    };
    let dx = length.min(height) / p.resolution as f64;
    let h = 1.3 * dx;
    let c = 10.0 * (G * height).sqrt();
    let bulk = RHO * c * c;
    let eos = LinearElastic::new(RHO, bulk)?;
    let solid = Solid::new(HookeElastic::new(0.6 * bulk)?, Friction::new(p.friction)?, NoFracture);
    let reach = length * (3.0 + 2.0 * lube_runout(height / length)) + 4.0 * dx;
    let inside = |x: DVec3| -> bool {
        match p.pile {
            Pile::Column { .. } => x.x.abs() < length && x.y < height,
            Pile::Wedge { angle } => x.y < height - x.x.abs() * angle.to_radians().tan(),
        }
    };
    let depth_below_surface = |x: DVec3| -> f64 {
        match p.pile {
            Pile::Column { .. } => (height - x.y).max(0.0),
            Pile::Wedge { angle } => (height - x.x.abs() * angle.to_radians().tan() - x.y).max(0.0),
        }
    };
    let rho_at = |depth: f64| RHO * (1.0 + RHO * G * depth / bulk);
    let mut particles = Particles::new();
    let pile = scene::lattice::<D2>(DVec3::new(-length, 0.0, 0.0), DVec3::new(length, height, 0.0), dx, inside);
    for &x in &pile {
        let d = depth_below_surface(x);
        particles.push(ParticleInit::new(x, RHO * dx * dx, rho_at(d), h, 0));
    }
    let n_free = pile.len();
    let wall = WALL as f64 * dx;
    let floor = scene::lattice::<D2>(DVec3::new(-reach, -wall, 0.0), DVec3::new(reach, 0.0, 0.0), dx, |_| true);
    for &x in &floor {
        // Lithostatic pressure where the pile rests on the floor.
        let top = DVec3::new(x.x, 0.5 * dx, 0.0);
        let load = if inside(top) { depth_below_surface(top) - x.y } else { 0.0 };
        let mut init = ParticleInit::new(x, RHO * dx * dx, rho_at(load), h, 0);
        init.kind = ParticleKind::Boundary;
        particles.push(init);
    }
    let config = SphConfig {
        viscosity: Some(ArtificialViscosity { alpha: 0.5, beta: 1.0, epsilon: 0.01 }),
        artificial_stress: None,
        kernel_correction: p.kernel_correction,
        ..Default::default()
    };
    let mut sim = SimulationBuilder::new(D2, CubicSpline, vec![Material::new("grains", eos, solid)], particles)
        .config(config)
        .gravity(UniformGravity::new(DVec3::new(0.0, -G, 0.0))?)
        .build()?;
    let potential0: f64 = pile.iter().map(|x| RHO * dx * dx * G * x.y).sum();
    let end = p.duration * (height / G).sqrt();
    sim.observe(Schedule::Steps(200), Progress::new("granular", end));
    let summary = sim.run_until(end)?;
    let ps = sim.particles();
    let free: Vec<usize> = (0..ps.len()).filter(|&i| ps.kind[i] == ParticleKind::Free).collect();
    let pos: Vec<DVec3> = free.iter().map(|&i| ps.position[i]).collect();
    let kinetic: f64 = free.iter().map(|&i| 0.5 * ps.mass[i] * ps.velocity[i].length_squared()).sum();
    // Connected deposit: particles with a free neighbour within 2 dx.
    let connected: Vec<bool> = (0..pos.len())
        .map(|a| (0..pos.len()).any(|b| b != a && (pos[a] - pos[b]).length_squared() < 4.0 * dx * dx))
        .collect();
    let detached = connected.iter().filter(|c| !**c).count();
    // Half-width: the mean of the two fronts.
    let right = pos.iter().zip(&connected).filter(|(_, c)| **c).map(|(x, _)| x.x).fold(0.0, f64::max);
    let left = pos.iter().zip(&connected).filter(|(_, c)| **c).map(|(x, _)| -x.x).fold(0.0, f64::max);
    let final_length = 0.5 * (right + left) + 0.5 * dx;
    let bins = (right.max(left) / dx).ceil() as usize + 1;
    let mut top = vec![0.0f64; bins];
    for (x, c) in pos.iter().zip(&connected) {
        if *c {
            let k = ((x.x.abs() / dx).floor() as usize).min(bins - 1);
            top[k] = top[k].max(x.y + 0.5 * dx);
        }
    }
    let profile: Vec<(f64, f64)> = top.iter().enumerate().map(|(k, &y)| ((k as f64 + 0.5) * dx, y)).collect();
    let (sx, sy): (Vec<f64>, Vec<f64>) =
        profile.iter().filter(|(x, y)| *x > 0.2 * final_length && *x < 0.8 * final_length && *y > 0.0).copied().unzip();
    let slope = if sx.len() >= 2 { -crate::cases::linear_fit(&sx, &sy).0 } else { f64::NAN };
    Ok(GranularResult {
        particles: n_free,
        initial_length: length,
        initial_height: height,
        final_length,
        final_height: top.first().copied().unwrap_or(0.0),
        final_slope_deg: slope.atan().to_degrees(),
        kinetic_over_potential: kinetic / potential0,
        detached,
        profile,
        steps: summary.steps,
        wall_s: summary.wall_seconds,
    })
}
