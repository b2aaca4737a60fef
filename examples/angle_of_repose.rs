//! Angle of repose of the friction model: a symmetric pile steeper than the
//! friction angle slumps to it, a gentler one stays at rest.
//!
//! With `sqrt(J2) ≤ μ_d P` in plane strain and `S_zz = 0` (it starts at zero
//! and its rate, −(2μ/3) tr ε̇, vanishes for the nearly incompressible flow),
//! `J2 = S_xx² + S_xy²` is the square of the largest in-plane shear stress
//! `τ = (σ1 − σ3)/2`, and `P = −(σ_xx + σ_yy)/2` its mean normal stress:
//! the limit is Mohr–Coulomb without cohesion, `τ = sin φ · P`, so
//! `sin φ = μ_d` and a cohesionless slope stands at `φ = asin(0.382) = 22.5°`.
//!
//! `cargo run --release --example angle_of_repose`

use clap::Parser;
use sped::summary::{Headline, print};
use sped_validation::cases::granular::{self, GranularParams, MU_D};

/// This example takes no options (`--help` describes it).
#[derive(Parser, Debug)]
#[command(
    about = "Angle of repose of the friction model: a steep pile slumps to the friction angle, a gentle one stays"
)]
struct Args {}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    Args::parse();
    let phi = MU_D.asin().to_degrees();
    let mut runs = Vec::new();
    for angle in [35.0, 15.0] {
        let r = granular::run(GranularParams::wedge(angle))?;
        eprintln!(
            "pile at {angle}°: final slope {:.1}° (φ = {phi:.1}°), half-width {:.3} → {:.3} m, KE/PE {:.1e}, {} detached, {} particles, {} steps, {:.1} s",
            r.final_slope_deg,
            r.initial_length,
            r.final_length,
            r.kinetic_over_potential,
            r.detached,
            r.particles,
            r.steps,
            r.wall_s
        );
        let mut h = Headline {
            case: format!("angle_of_repose/pile_{angle}deg"),
            resolution: serde_json::json!({"particles": r.particles}),
            measured: r.final_slope_deg,
            reference: if angle > phi { phi } else { angle },
            wall_s: r.wall_s,
            steps: r.steps,
            ..Default::default()
        };
        h.extra.insert("initial_angle_deg".into(), angle.into());
        h.extra.insert("kinetic_over_potential".into(), r.kinetic_over_potential.into());
        h.extra.insert("detached".into(), r.detached.into());
        runs.push(h);
    }
    print(&runs, Default::default());
    Ok(())
}
