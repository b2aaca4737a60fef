//! Two equal 50 km basalt planetesimals collide (Sugiura et al. 2018):
//! Tillotson, Hooke, Benz–Asphaug fracture, Collins strength with friction
//! μ_d = tan 40°, Barnes–Hut self-gravity, artificial viscosity. Runs until
//! the largest remnant settles (or 8 free-fall times after contact), then
//! measures its mass, axes (calipers and inertia ellipsoid) and shape class.
//! Writes a picture of the remnant coloured by the body each particle came
//! from, or by damage (`--colour-by`; three projections in its caliper
//! frame), and the energy budget (CSV and plot) to
//! `output/planetesimal_collision/`.
//!
//! `cargo run --release --example planetesimal_collision -- --v 200 --theta 15 [--particles N] [--settle S]`

use clap::{Parser, ValueEnum};
use sped::collision::{self, CollisionIntegrator, CollisionParams};
use sped::parse::{impact_angle, impact_speed, non_negative, positive};
use sped::prelude::{KernelCorrection, SignalSpeed};
use sped::summary::print;
use sped_validation::output;

#[derive(Copy, Clone, Debug, ValueEnum)]
enum IntegratorArg {
    Leapfrog,
    Rk2,
}

#[derive(Copy, Clone, Debug, ValueEnum)]
enum CorrectionArg {
    None,
    VelocityGradient,
    Consistent,
}

/// One planetesimal collision.
#[derive(Parser, Debug)]
#[command(about = "Two equal 50 km basalt planetesimals collide (Sugiura et al. 2018)", allow_negative_numbers = true)]
struct Args {
    /// Impact speed (m/s, > 0, at most 1e5).
    #[arg(long, default_value_t = 200.0, value_parser = impact_speed)]
    v: f64,
    /// Impact angle (degrees, 0 = head-on).
    #[arg(long, default_value_t = 15.0, value_parser = impact_angle)]
    theta: f64,
    /// Particles per body.
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(50..))]
    particles: u64,
    /// Longest run after contact (s).
    #[arg(long, value_parser = positive)]
    settle: Option<f64>,
    /// Time integrator.
    #[arg(long, value_enum, default_value = "leapfrog")]
    integrator: IntegratorArg,
    /// Kernel-gradient correction.
    #[arg(long, value_enum, default_value = "consistent")]
    kernel_correction: CorrectionArg,
    /// Reuse the gravity field while particles move less than this
    /// fraction of h (0: recompute every evaluation).
    #[arg(long, default_value_t = 0.2, value_parser = non_negative)]
    gravity_reuse: f64,
    /// Barnes–Hut opening angle.
    #[arg(long, default_value_t = 0.4, value_parser = positive)]
    theta_open: f64,
    /// Lowest density of the continuity equation (kg/m³; 0: none).
    #[arg(long, default_value_t = 10.0, value_parser = non_negative)]
    density_floor: f64,
    /// Courant factor of the time step.
    #[arg(long, default_value_t = collision::COLLISION_COURANT, value_parser = positive)]
    courant: f64,
    /// Signal speed of the Courant limit.
    #[arg(long, value_enum, default_value = "longitudinal")]
    signal_speed: SignalArg,
    /// What colours the remnant's picture: the body each particle came
    /// from, or its damage.
    #[arg(long, default_value = "body", value_parser = ["body", "damage"])]
    colour_by: String,
}

#[derive(Copy, Clone, Debug, ValueEnum)]
enum SignalArg {
    /// The longitudinal elastic speed `c_L`.
    Longitudinal,
    /// The bulk sound speed `c`.
    Bulk,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a = Args::parse();
    let (v, theta) = (a.v, a.theta);
    let mut params = CollisionParams::new(a.particles as usize, v, theta);
    if let Some(s) = a.settle {
        params.settle_time = s;
    }
    params.integrator = match a.integrator {
        IntegratorArg::Leapfrog => CollisionIntegrator::Leapfrog,
        IntegratorArg::Rk2 => CollisionIntegrator::MidpointRk2,
    };
    params.kernel_correction = match a.kernel_correction {
        CorrectionArg::None => KernelCorrection::None,
        CorrectionArg::VelocityGradient => KernelCorrection::VelocityGradient,
        CorrectionArg::Consistent => KernelCorrection::Consistent,
    };
    params.set_gravity_reuse(a.gravity_reuse);
    params.opening_angle = a.theta_open;
    params.density_floor = a.density_floor;
    params.courant = a.courant;
    params.signal_speed = match a.signal_speed {
        SignalArg::Longitudinal => SignalSpeed::Longitudinal,
        SignalArg::Bulk => SignalSpeed::Bulk,
    };
    let dir = output::dir("planetesimal_collision");
    let case_dir = dir.join(format!("v{v}_theta{theta}_{}", a.particles));
    std::fs::create_dir_all(&case_dir)?;
    params.final_snapshot = Some(case_dir.join("final.csv"));
    let r = collision::run(&params)?;
    // The result first; the files and the picture after it, each failure a
    // warning (a missing font must not cost the run's result).
    eprintln!("{}", r.describe(v, theta));
    print(&[r.headline(v, theta, a.particles as usize)], Default::default());
    if let Err(e) = r.write_energy(&case_dir, "energy") {
        eprintln!("planetesimal_collision: warning: the energy history was not written: {e}");
    }
    let by = sped::plot::ColourBy::from_name(&a.colour_by).unwrap_or_default();
    if let Err(e) = r.picture(&dir.join(format!("remnant_v{v}_theta{theta}.svg")), v, theta, by) {
        eprintln!("planetesimal_collision: warning: the remnant picture was not drawn: {e}");
    }
    Ok(())
}
