//! Two colliding rubber rings (Monaghan 2000; Gray, Monaghan & Swift 2001),
//! the classic test of the tensile instability, in the dimensionless form of
//! the reference sheet: K = 1, μ = 0.22, ρ0 = 1, radii 3 and 4, centres at
//! x = ±5, each moving toward the other at 0.059.

use sped::core::terms::MorrisMonaghan;
use sped::prelude::*;

/// Parameters.
#[derive(Copy, Clone, Debug)]
pub struct RingParams {
    /// Lattice spacing (reference: 0.075).
    pub dx: f64,
    /// `h / dx` (1.5 as in PySPH, cubic spline).
    pub h_over_dx: f64,
    /// End time.
    pub end_time: f64,
    /// Artificial stress on (the tensile remedy).
    pub remedy: bool,
    /// XSPH factor, if any.
    pub xsph: Option<f64>,
    /// Kernel-gradient correction.
    pub kernel_correction: KernelCorrection,
    /// Morris & Monaghan's viscosity switch with this `α_min` (and
    /// `α_max` = 1) in place of the constant α = 1, β = 2; `None` for the
    /// constant.
    pub viscosity_alpha_min: Option<f64>,
}

impl RingParams {
    /// The example's default.
    pub fn example(remedy: bool) -> Self {
        Self {
            dx: 0.1,
            h_over_dx: 1.5,
            end_time: 120.0,
            remedy,
            xsph: None,
            kernel_correction: KernelCorrection::VelocityGradient,
            viscosity_alpha_min: None,
        }
    }
    /// The CI test's size.
    pub fn ci(remedy: bool) -> Self {
        Self {
            dx: 0.15,
            h_over_dx: 1.5,
            end_time: 120.0,
            remedy,
            xsph: None,
            kernel_correction: KernelCorrection::VelocityGradient,
            viscosity_alpha_min: None,
        }
    }
}

/// Integrity of one ring at the end.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RingIntegrity {
    /// Largest distance from a particle to its nearest ring-neighbour, in spacings.
    pub max_gap: f64,
    /// Connected pieces with linking length 2 spacings.
    pub pieces: usize,
    /// Particles not in the largest piece.
    pub detached: usize,
    /// Centre-of-mass x-velocity at the start and at the end.
    pub vx_start: f64,
    /// At the end.
    pub vx_end: f64,
}

impl RingIntegrity {
    /// Whole: no particle more than 2 spacings from its neighbours, one piece.
    pub fn whole(&self) -> bool {
        self.max_gap <= 2.0 && self.pieces == 1
    }
    /// The ring bounced: its centre of mass reversed its x-velocity.
    pub fn reversed(&self) -> bool {
        self.vx_start * self.vx_end < 0.0
    }
}

/// Result of a run.
#[derive(Clone, Debug)]
pub struct RingResult {
    /// Both rings.
    pub rings: [RingIntegrity; 2],
    /// |E − E0| / KE0 at the end.
    pub energy_error: f64,
    /// Particles.
    pub particles: usize,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
}

/// Gaps and pieces of one ring (O(n²), a few thousand particles).
fn integrity(points: &[DVec3], dx: f64) -> (f64, usize, usize) {
    let n = points.len();
    let link2 = (2.0 * dx) * (2.0 * dx);
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let mut max_gap: f64 = 0.0;
    for i in 0..n {
        let mut nearest = f64::INFINITY;
        for j in 0..n {
            if i == j {
                continue;
            }
            let d2 = (points[i] - points[j]).length_squared();
            nearest = nearest.min(d2);
            if j > i && d2 <= link2 {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                if a != b {
                    parent[a] = b;
                }
            }
        }
        max_gap = max_gap.max(nearest.sqrt() / dx);
    }
    let mut size = vec![0usize; n];
    for i in 0..n {
        let r = find(&mut parent, i);
        size[r] += 1;
    }
    let pieces = size.iter().filter(|&&s| s > 0).count();
    let largest = size.iter().copied().max().unwrap_or(0);
    (max_gap, pieces, n - largest)
}

fn ring_state(p: &Particles<()>, ring_of: impl Fn(u64) -> usize, ring: usize) -> (Vec<DVec3>, f64) {
    let mut pts = Vec::new();
    let (mut m, mut mv) = (0.0, 0.0);
    for i in 0..p.len() {
        if ring_of(p.id[i]) == ring {
            pts.push(p.position[i]);
            m += p.mass[i];
            mv += p.mass[i] * p.velocity[i].x;
        }
    }
    (pts, mv / m)
}

/// Run the case.
pub fn run(params: RingParams) -> Result<RingResult, SpedError> {
    let RingParams { dx, h_over_dx, end_time, remedy, xsph, kernel_correction, viscosity_alpha_min } = params;
    let h = h_over_dx * dx;
    let (r_in, r_out, x_c, v0) = (3.0, 4.0, 5.0, 0.059);
    let mut particles = Particles::new();
    let mut counts = [0usize; 2];
    for (k, sign) in [(0usize, -1.0f64), (1, 1.0)] {
        let c = DVec3::new(sign * x_c, 0.0, 0.0);
        let pts = scene::lattice::<D2>(c - DVec3::splat(r_out), c + DVec3::splat(r_out), dx, |x| {
            let r = (x - c).truncate().length();
            (r_in..=r_out).contains(&r)
        });
        counts[k] = pts.len();
        Body::points(&pts).spacing(dx).density(1.0).smoothing_length(h).add_with::<D2, _>(&mut particles, |q| {
            q.velocity = DVec3::new(-sign * v0, 0.0, 0.0);
        })?;
    }
    let n0 = counts[0] as u64;
    let ring_of = move |id: u64| usize::from(id >= n0);
    let eos = LinearElastic::new(1.0, 1.0)?;
    let materials = vec![Material::new("rubber", eos, HookeElastic::new(0.22)?)];
    let config = SphConfig {
        viscosity: Some(ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 }),
        xsph,
        kernel_correction,
        artificial_stress: remedy.then(|| ArtificialStress {
            epsilon: 0.3,
            exponent: 4,
            spacing_over_h: 1.0 / h_over_dx,
        }),
        ..Default::default()
    };
    let builder = SimulationBuilder::new(D2, CubicSpline, materials, particles).config(config);
    let measure = Measure { ring_of, dx, remedy, end_time, particles: counts[0] + counts[1] };
    match viscosity_alpha_min {
        None => measure.run(builder.build()?),
        Some(alpha_min) => {
            let viscosity = MorrisMonaghan {
                alpha_min,
                ..MorrisMonaghan::new(ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 })
            };
            let terms = (viscosity, config.artificial_stress, xsph.map(|epsilon| Xsph { epsilon }));
            measure.run(builder.terms(terms).build()?)
        }
    }
}

/// The rings' simulation with pair terms `T`.
type RingSimulation<T> =
    Simulation<Models<D2, CubicSpline, LinearElastic, HookeElastic, NoGravity, Leapfrog, CellList, T>>;

/// What the run measures, for whichever terms it runs.
struct Measure<F> {
    ring_of: F,
    dx: f64,
    remedy: bool,
    end_time: f64,
    particles: usize,
}

impl<F: Fn(u64) -> usize + Copy> Measure<F> {
    fn run<T: PairTerm>(self, mut sim: RingSimulation<T>) -> Result<RingResult, SpedError> {
        let Measure { ring_of, dx, remedy, end_time, particles } = self;
        let e0 = sim.conserved();
        let start: Vec<f64> = (0..2).map(|r| ring_state(sim.particles(), ring_of, r).1).collect();
        sim.observe(
            Schedule::Steps(50),
            Progress::new(if remedy { "rings (remedy)" } else { "rings (plain)" }, end_time),
        );
        let summary = sim.run_until(end_time)?;
        let e1 = sim.conserved();
        let mut rings = [RingIntegrity { max_gap: 0.0, pieces: 0, detached: 0, vx_start: 0.0, vx_end: 0.0 }; 2];
        for r in 0..2 {
            let (pts, vx) = ring_state(sim.particles(), ring_of, r);
            let (max_gap, pieces, detached) = integrity(&pts, dx);
            rings[r] = RingIntegrity { max_gap, pieces, detached, vx_start: start[r], vx_end: vx };
        }
        Ok(RingResult {
            rings,
            energy_error: (e1.total_energy() - e0.total_energy()).abs() / e0.kinetic_energy,
            particles,
            steps: summary.steps,
            wall_s: summary.wall_seconds,
        })
    }
}
