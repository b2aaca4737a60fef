//! The largest remnant of a collision, measured: its mass, shape, spin,
//! class and the collision's outcome regime.
//!
//! These read only positions, velocities, masses, densities and smoothing
//! lengths, so they take the particles of any rheology (`Particles<S>`):
//! a collision's own state, a snapshot read back with another model, or a
//! fluid.

use crate::analysis::{Axes, Outcome, ShapeClass, ShapeRules, caliper_axes, classify, inertia_axes, short_axis_offset};
use crate::prelude::*;
use sped_analysis::{Clump, Rotation, find_clumps, merge_bound, rotation};
use sped_rheology::RheologyState;

/// The largest remnant: the largest friends-of-friends clump (the connected
/// body, whose shape is measured) and the mass of it together with every
/// clump gravitationally bound to it (which will fall back on it).
///
/// The linking length is `linking` times the mean smoothing length of all
/// particles; `g` is the gravitational constant of the boundness test.
/// Returns the connected body's particle indices (sorted) and the bound
/// mass (0 and no members for no particles).
pub fn largest_remnant<S: RheologyState>(p: &Particles<S>, linking: f64, g: f64) -> (Vec<usize>, f64) {
    let c = census(p, linking, g);
    (c.body, c.largest[0] + c.largest[1])
}

/// What [`largest_remnant`] finds: the connected body, the masses of the
/// largest and second-largest remnants split by origin (`[target's
/// material 0, the rest]`), the largest satellite still to land (bound to
/// the body on an orbit that reaches it) and the number of
/// friends-of-friends clumps.
struct Census {
    body: Vec<usize>,
    largest: [f64; 2],
    second: [f64; 2],
    satellite: f64,
    clumps: usize,
}

fn census<S: RheologyState>(p: &Particles<S>, linking: f64, g: f64) -> Census {
    let hbar = p.smoothing_length.iter().sum::<f64>() / p.len() as f64;
    // (Sorted by mass, the largest first.)
    let clumps = find_clumps(&p.position, &p.velocity, &p.mass, linking * hbar);
    let count = clumps.len();
    let merged = merge_bound(clumps.clone(), g);
    // The largest remnant is the heaviest group of bound clumps (the first
    // of equals), the second the next; the body whose shape is measured is
    // the largest clump of the first group, the satellite its next.
    let mut order: Vec<usize> = (0..merged.len()).collect();
    order.sort_by(|&a, &b| merged[b].mass.total_cmp(&merged[a].mass).then(a.cmp(&b)));
    let split = |k: Option<&usize>| {
        k.map_or([0.0; 2], |&k| {
            merged[k]
                .members
                .iter()
                .fold([0.0; 2], |[t, r], &i| if p.material[i] == 0 { [t + p.mass[i], r] } else { [t, r + p.mass[i]] })
        })
    };
    let (largest, second) = (split(order.first()), split(order.get(1)));
    let mut in_largest = clumps
        .into_iter()
        .filter(|c| order.first().is_some_and(|&k| merged[k].members.binary_search(&c.members[0]).is_ok()));
    let body = in_largest.next();
    // The heaviest of the others whose orbit about the body reaches it (in
    // mass order, the first that lands); one on an orbit that stays clear
    // is a lasting satellite, part of M_lr but no reason to wait.
    let satellite = body.as_ref().map_or(0.0, |b| {
        let reach =
            |c: &Clump| c.members.iter().map(|&i| (p.position[i] - c.centre_of_mass).length()).fold(0.0, f64::max);
        let r_body = reach(b);
        in_largest.find(|c| lands(b, c, r_body + reach(c) + hbar, g)).map_or(0.0, |c| c.mass)
    });
    Census { body: body.map(|c| c.members).unwrap_or_default(), largest, second, satellite, clumps: count }
}

/// Whether `satellite` falls onto `body`: its Kepler orbit about the body
/// (the two-body problem of their centres of mass, gravitational constant
/// `g`) comes within `contact` of the body's centre. The pericentre is
/// `q = ℓ²/(μ(1 + e))` with `μ = g(M + m)`, `ℓ = |r × v|`, `e² = 1 + 2εℓ²/μ²`
/// and `ε = v²/2 − μ/r` (e.g. Murray & Dermott 1999, §2.4); an unbound
/// orbit already receding never returns. `contact` is the two clumps'
/// largest extents from their centres plus a smoothing length, so that an
/// elongated body counts every orbit that could graze its ends.
fn lands(body: &Clump, satellite: &Clump, contact: f64, g: f64) -> bool {
    let r = satellite.centre_of_mass - body.centre_of_mass;
    let v = satellite.velocity - body.velocity;
    let d = r.length();
    if d <= contact {
        return true;
    }
    let mu = g * (body.mass + satellite.mass);
    let energy = 0.5 * v.length_squared() - mu / d;
    if energy >= 0.0 && r.dot(v) >= 0.0 {
        return false;
    }
    let l2 = r.cross(v).length_squared();
    let e = (1.0 + 2.0 * energy * l2 / (mu * mu)).max(0.0).sqrt();
    l2 / (mu * (1.0 + e)) <= contact
}

/// Two energies of a remnant (J): its internal motion against what holds it
/// together (a diagnostic of its time series).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RemnantEnergy {
    /// Kinetic energy beyond the rigid translation and rotation: the
    /// remnant's internal motion (oscillation, sliding debris), which
    /// decays as it settles.
    pub internal_kinetic: f64,
    /// Its binding-energy scale `(3/5) G M² / R_eq`, `R_eq` the radius of a
    /// sphere of its volume `Σ m/ρ`.
    pub binding: f64,
}

impl RemnantEnergy {
    /// True when the internal motion is below `fraction` of the binding
    /// energy (a diagnostic of the remnant's time series; the run's stop is
    /// [`SettleRule`](super::SettleRule)'s, on what a user reads).
    pub fn settled(&self, fraction: f64) -> bool {
        self.internal_kinetic < fraction * self.binding
    }
}

/// The two energies of the particles `members` (e.g. the body of
/// [`largest_remnant`]) under the gravitational constant `g`: their
/// non-rigid kinetic energy against their binding energy, in the remnant's
/// time series as a measure of its internal motion (the run's stop reads
/// the outcome itself: [`SettleRule`](super::SettleRule)).
pub fn remnant_energy<S: RheologyState>(p: &Particles<S>, members: &[usize], g: f64) -> RemnantEnergy {
    let rot = remnant_rotation(p, members);
    let m: f64 = members.iter().map(|&i| p.mass[i]).sum();
    let volume: f64 = members.iter().map(|&i| p.mass[i] / p.density[i]).sum();
    let radius = (3.0 * volume / (4.0 * std::f64::consts::PI)).cbrt();
    RemnantEnergy { internal_kinetic: rot.internal_kinetic_energy, binding: 0.6 * g * m * m / radius }
}

/// The rigid rotation of the particles `members`: `ω = I⁻¹ L` about their
/// centre of mass, its spin period and axis, and the kinetic energy left
/// beyond it.
pub fn remnant_rotation<S: RheologyState>(p: &Particles<S>, members: &[usize]) -> Rotation {
    let x: Vec<DVec3> = members.iter().map(|&i| p.position[i]).collect();
    let v: Vec<DVec3> = members.iter().map(|&i| p.velocity[i]).collect();
    let m: Vec<f64> = members.iter().map(|&i| p.mass[i]).collect();
    rotation(&x, &v, &m)
}

/// The largest remnant measured at one time: what the time series of a run
/// records and what its result reports at the end.
#[derive(Clone, Debug, PartialEq)]
pub struct RemnantSample {
    /// Simulated time (s).
    pub time: f64,
    /// Mass of the remnant with its bound clumps over the target mass.
    pub mass_fraction: f64,
    /// Mass of the connected body alone over the target mass.
    pub body_fraction: f64,
    /// Mass of the second-largest remnant (the most massive group of bound
    /// clumps apart from the largest's) over the target mass.
    pub second_fraction: f64,
    /// Mass of the largest clump bound to the remnant, not yet on it and on
    /// an orbit that reaches it (a satellite, which changes the body's shape
    /// and spin when it lands) over the target mass. A clump whose orbit's
    /// pericentre stays clear of the body is a lasting satellite: its mass
    /// is in `mass_fraction`, not here.
    pub satellite_fraction: f64,
    /// The collision's outcome regime ([`Outcome::of`] of the two
    /// remnants, the target and the impactor, material 1 and above).
    pub outcome: Outcome,
    /// Friends-of-friends clumps of all the particles (1: one body).
    pub clumps: usize,
    /// Caliper axes of the connected body.
    pub calipers: Axes,
    /// Its inertia-ellipsoid axes.
    pub inertia: Axes,
    /// Spin period of its rigid rotation (s; infinite at rest).
    pub spin_period: f64,
    /// Its unit spin axis.
    pub spin_axis: DVec3,
    /// Shape class.
    pub class: ShapeClass,
    /// Its centre of mass off the middle of its extent along the short
    /// caliper axis, over that extent ([`short_axis_offset`]): the
    /// hemispherical rule's measure (above 0.06 with b/a ≥ 0.7; a half
    /// ball's is 0.125, a whole one's 0).
    pub short_axis_offset: f64,
    /// Its internal motion against its binding ([`remnant_energy`]).
    pub energy: RemnantEnergy,
}

/// The connected body of [`measure_remnant`]: its particles' positions
/// about its centre of mass, and their indices.
#[derive(Clone, Debug, Default)]
pub struct RemnantBody {
    /// Indices of its particles (sorted).
    pub members: Vec<usize>,
    /// Their positions relative to its centre of mass.
    pub positions: Vec<DVec3>,
}

/// Measure the largest remnant of `p` at time `time`: [`largest_remnant`]
/// (linking length `linking` mean smoothing lengths, gravitational constant
/// `g`), its mass over `target_mass`, the clump count, calipers (particles
/// `dx` across), inertia axes, spin and shape class.
pub fn measure_remnant<S: RheologyState>(
    p: &Particles<S>,
    time: f64,
    linking: f64,
    g: f64,
    target_mass: f64,
    dx: f64,
) -> (RemnantSample, RemnantBody) {
    let Census { body: members, largest, second, satellite, clumps: count } = census(p, linking, g);
    let (m_lr, second_mass) = (largest[0] + largest[1], second[0] + second[1]);
    // (The impactor: every particle not of the target's material 0.)
    let impactor_mass: f64 = (0..p.len()).filter(|&i| p.material[i] != 0).map(|i| p.mass[i]).sum();
    let outcome = Outcome::of(largest, second, target_mass, impactor_mass);
    let pos: Vec<DVec3> = members.iter().map(|&i| p.position[i]).collect();
    let mass: Vec<f64> = members.iter().map(|&i| p.mass[i]).collect();
    let m_body: f64 = mass.iter().sum();
    let com = pos.iter().zip(&mass).map(|(x, m)| *x * *m).sum::<DVec3>() / m_body;
    let rel: Vec<DVec3> = pos.iter().map(|x| *x - com).collect();
    let calipers = caliper_axes(&rel, dx);
    let inertia = inertia_axes(&rel, &mass);
    let fraction = m_lr / target_mass;
    let class = classify(&rel, &mass, &calipers, outcome, &ShapeRules::default());
    let offset = short_axis_offset(&rel, &mass, &calipers);
    let spin = remnant_rotation(p, &members);
    let energy = remnant_energy(p, &members, g);
    let sample = RemnantSample {
        time,
        mass_fraction: fraction,
        body_fraction: m_body / target_mass,
        second_fraction: second_mass / target_mass,
        satellite_fraction: satellite / target_mass,
        outcome,
        clumps: count,
        calipers,
        inertia,
        spin_period: spin.period(),
        spin_axis: spin.axis(),
        class,
        short_axis_offset: offset,
        energy,
    };
    (sample, RemnantBody { members, positions: rel })
}

/// The time series of [`RemnantSample`]s as CSV (a header line, then one
/// line per sample; lengths in m, the period in hours, empty for a remnant
/// at rest).
pub fn remnant_csv(samples: &[RemnantSample]) -> String {
    let mut csv = String::from(REMNANT_CSV_HEADER);
    for s in samples {
        csv.push_str(&remnant_csv_line(s));
    }
    csv
}

/// The header line of [`remnant_csv`] (with its newline).
pub const REMNANT_CSV_HEADER: &str = "time_s,mass_fraction,body_fraction,second_fraction,satellite_fraction,outcome,\
clumps,a_caliper_m,b_caliper_m,c_caliper_m,a_inertia_m,b_inertia_m,c_inertia_m,spin_period_h,spin_axis_x,spin_axis_y,\
spin_axis_z,class,internal_kinetic_J,binding_J,short_axis_offset\n";

/// One sample's line of [`remnant_csv`] (with its newline).
pub fn remnant_csv_line(s: &RemnantSample) -> String {
    let period = if s.spin_period.is_finite() { format!("{:e}", s.spin_period / 3600.0) } else { String::new() };
    format!(
        "{:e},{:e},{:e},{:e},{:e},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{period},{:e},{:e},{:e},{},{:e},{:e},{:e}\n",
        s.time,
        s.mass_fraction,
        s.body_fraction,
        s.second_fraction,
        s.satellite_fraction,
        s.outcome.name(),
        s.clumps,
        s.calipers.a,
        s.calipers.b,
        s.calipers.c,
        s.inertia.a,
        s.inertia.b,
        s.inertia.c,
        s.spin_axis.x,
        s.spin_axis.y,
        s.spin_axis.z,
        s.class.name(),
        s.energy.internal_kinetic,
        s.energy.binding,
        s.short_axis_offset,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rheology::DamageState;

    const G: f64 = 6.674e-11;

    /// A 5 km sphere of 1 km cubes of 3000 kg/m³ at the origin, at rest,
    /// and a 7-particle satellite 20 km out along x moving along y at
    /// `v_sat`: the body, its mass and the satellite's.
    fn body_and_satellite(v_sat: f64) -> (Particles<DamageState>, f64, f64) {
        let (dx, rho, h) = (1e3, 3000.0, 1.3e3);
        let m = rho * dx * dx * dx;
        let mut p = Particles::new();
        let mut body = 0.0;
        for i in -5..=5 {
            for j in -5..=5 {
                for k in -5..=5 {
                    let x = DVec3::new(i as f64, j as f64, k as f64) * dx;
                    if x.length() <= 5e3 {
                        p.push(ParticleInit::new(x, m, rho, h, 0));
                        body += m;
                    }
                }
            }
        }
        let centre = DVec3::new(20e3, 0.0, 0.0);
        let offsets = [DVec3::ZERO, DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z];
        for o in offsets {
            let mut q = ParticleInit::new(centre + o * dx, m, rho, h, 1);
            q.velocity = DVec3::new(0.0, v_sat, 0.0);
            p.push(q);
        }
        (p, body, offsets.len() as f64 * m)
    }

    /// A bound satellite counts as still to land only where its Kepler
    /// orbit reaches the body: at rest (radial infall) and on an orbit of
    /// pericentre 2.9 km it does; on the circular orbit at 20 km and on one
    /// of pericentre 13.6 km (beyond the 5 km body, its 1 km satellite and
    /// a smoothing length) it does not, and in every case its mass is in
    /// M_lr; past the escape speed it is neither.
    #[test]
    fn a_satellite_is_still_to_land_only_on_an_orbit_that_reaches_the_body() {
        let (_, body, sat) = body_and_satellite(0.0);
        let mu = G * (body + sat);
        let v_circ = (mu / 20e3).sqrt();
        // Tangential speed v at apocentre r: q = r k/(2 − k), k = v² r/μ.
        let pericentre = |f: f64| 20.0 * f * f / (2.0 - f * f);
        assert!((pericentre(0.5) - 2.857).abs() < 1e-3 && (pericentre(0.9) - 13.61).abs() < 1e-2);
        for (fraction, lands) in [(0.0, true), (0.5, true), (0.9, false), (1.0, false)] {
            let (p, body, sat) = body_and_satellite(fraction * v_circ);
            let (s, b) = measure_remnant(&p, 0.0, 1.5, G, body, 1e3);
            assert_eq!(b.members.len(), p.len() - 7, "the body is one clump, the satellite another");
            // (The masses are sums of the same particle masses in another
            // order: to a few ulp.)
            assert!((s.mass_fraction - (body + sat) / body).abs() < 1e-12, "v = {fraction} v_circ: {s:?}");
            let expected = if lands { sat / body } else { 0.0 };
            assert!((s.satellite_fraction - expected).abs() < 1e-12, "v = {fraction} v_circ: {}", s.satellite_fraction);
        }
        let (p, body, _) = body_and_satellite(1.5 * v_circ);
        let (s, _) = measure_remnant(&p, 0.0, 1.5, G, body, 1e3);
        assert!((s.mass_fraction - 1.0).abs() < 1e-12 && s.satellite_fraction == 0.0, "{s:?}");
    }
}
