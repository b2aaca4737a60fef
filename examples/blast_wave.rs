//! The Sedov–Taylor point explosion in an ideal gas (γ = 5/3, E = 1,
//! ρ0 = 1, the unit cube), summation density with `h` following it: the
//! shock radius against the self-similar `ξ₀ (E t²/ρ0)^{1/5}`, and what the
//! run cost in memory and time while the evacuated centre's `h` grows and
//! the shell's shrinks (each particle searched with its own radius).
//!
//! `cargo run --release --example blast_wave -- [--side N] [--end T]`

use clap::Parser;
use sped::summary::{Headline, print};
use sped_validation::cases::variable_h::{self, SedovParams};

/// The Sedov–Taylor blast wave.
#[derive(Parser, Debug)]
#[command(about = "The Sedov-Taylor blast wave: shock radius, memory and time with variable smoothing lengths")]
struct Args {
    /// Particles per side of the unit cube.
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u64).range(8..=200))]
    side: u64,
    /// End time.
    #[arg(long, default_value_t = 0.05)]
    end: f64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a = Args::parse();
    if !(a.end > 0.0 && a.end.is_finite()) {
        eprintln!("error: --end must be finite and > 0, got {}", a.end);
        std::process::exit(2);
    }
    let mut p = SedovParams::new(a.side as usize);
    p.end_time = a.end;
    let r = variable_h::sedov(p)?;
    eprintln!(
        "{} particles: shock at {:.4} against {:.4}; h spread {:.1}, neighbours max/median {:.1}; {:.0} B per particle; |ΔE|/E0 {:.1e}; {} steps, {:.1} s",
        r.particles,
        r.shock_radius,
        r.sedov_radius,
        r.h_spread,
        r.neighbour_spread,
        r.bytes_per_particle,
        r.energy_error,
        r.steps,
        r.wall_s
    );
    let mut h = Headline {
        case: "blast_wave".into(),
        resolution: serde_json::json!({"particles": r.particles, "side": a.side}),
        measured: r.shock_radius,
        reference: r.sedov_radius,
        wall_s: r.wall_s,
        steps: r.steps,
        ..Default::default()
    };
    h.extra.insert("quantity".into(), "shock radius (density peak) against Sedov-Taylor".into());
    h.extra.insert("h_spread".into(), r.h_spread.into());
    h.extra.insert("neighbour_spread".into(), r.neighbour_spread.into());
    h.extra.insert("bytes_per_particle".into(), r.bytes_per_particle.into());
    h.extra.insert("energy_error".into(), r.energy_error.into());
    print(&[h], Default::default());
    Ok(())
}
