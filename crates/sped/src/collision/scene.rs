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

/// Two bodies of the seed's basalt (Tillotson, μ = 22.7 GPa, Weibull
/// k = 4e35 m⁻³, m = 9, Collins Y0 = 10 MPa, μ_i = 1, Y_M = 3.5 GPa,
/// μ_d = tan 40°), each a hydrostatic sphere on an HCP lattice with its own
/// flaws, placed by [`place_bodies`] at twice the contact distance.
#[derive(Clone, Debug)]
pub struct CollisionBuilder {
    /// Target radius (m).
    pub target_radius: f64,
    /// Impactor radius (m).
    pub impactor_radius: f64,
    /// Particles in the target (the impactor gets the same spacing).
    pub target_particles: usize,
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
    /// Two equal 50 km basalt bodies of `particles` each.
    pub fn equal_basalt(particles: usize, speed: f64, angle_deg: f64) -> Self {
        Self {
            target_radius: 50e3,
            impactor_radius: 50e3,
            target_particles: particles,
            speed,
            angle_deg,
            separation_factor: 2.0,
            h_over_dx: 1.3,
            seed: 1,
            gravitational_constant: GRAVITATIONAL_CONSTANT,
        }
    }

    /// Particle spacing.
    pub fn spacing(&self) -> f64 {
        self.target_radius * (4.0 / 3.0 * std::f64::consts::PI / self.target_particles as f64).cbrt()
    }

    /// The basalt's equation of state and rock model.
    pub fn material() -> Result<(Tillotson, Rock), SpedError> {
        let eos = Tillotson::new(TillotsonParameters::BASALT)?;
        let rock = Solid::new(
            HookeElastic::new(22.7e9)?,
            Collins::sugiura_basalt(),
            BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, Weibull::BASALT.m)?,
        );
        Ok((eos, rock))
    }

    /// The particles (material 0: target, 1: impactor, same basalt) and
    /// the placement of the bodies.
    pub fn particles(&self) -> Result<(Particles<DamageState>, Placement), SpedError> {
        let (eos, _) = Self::material()?;
        let g = self.gravitational_constant;
        let dx = self.spacing();
        let h = self.h_over_dx * dx;
        let mut bodies = Vec::new();
        for (k, radius) in [(0u32, self.target_radius), (1u32, self.impactor_radius)] {
            let mut p: Particles<DamageState> = Particles::new();
            let n = Body::sphere(DVec3::ZERO, radius)
                .spacing(dx)
                .smoothing_length(h)
                .material(k)
                .add_hydrostatic(&mut p, &eos, g, |_| {})?
                .len();
            let flaws = deal_flaws(Weibull::BASALT, n as f64 * dx.powi(3), n, self.seed + k as u64)?;
            let mass: f64 = p.mass.iter().sum();
            bodies.push((p, flaws, mass));
        }
        let placement = place_bodies(
            g,
            (bodies[0].2, self.target_radius),
            (bodies[1].2, self.impactor_radius),
            self.speed,
            self.angle_deg,
            self.separation_factor * (self.target_radius + self.impactor_radius),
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
                init.velocity = v0;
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
