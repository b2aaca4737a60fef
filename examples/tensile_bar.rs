//! A basalt bar pulled at constant strain rate: peak tensile stress against
//! strain rate, with the fitted slope beside the Grady–Kipp 3/(m+3) = 0.25.
//!
//! `cargo run --release --example tensile_bar [-- --rates r1,r2,...] [--particles N] [--width W] [--crack-volume]`
//!
//! `--crack-volume` grows damage as the summed crack volume (Grady & Kipp
//! 1980) instead of Benz & Asphaug's summed crack radii.
//! (`--width W`: a 3D bar of W × W particles across with free sides).

use clap::Parser;
use sped::parse::positive;
use sped::summary::{Headline, print};
use sped_validation::cases::linear_fit;
use sped_validation::cases::tensile_bar::{self, BarParams, Growth};

/// A basalt bar pulled at constant strain rate.
#[derive(Parser, Debug)]
#[command(about = "Peak tensile stress of a basalt bar against strain rate (Grady–Kipp 3/(m+3))")]
struct Args {
    /// Strain rates (1/s), comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1e2, 3e2, 1e3, 3e3, 1e4, 3e4, 1e5], value_parser = positive)]
    rates: Vec<f64>,
    /// Particles along the bar.
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u32).range(10..))]
    particles: u32,
    /// A 3D bar of W × W particles across with free sides (0: 1D).
    #[arg(long, default_value_t = 0)]
    width: u32,
    /// Grow damage as the summed crack volume (Grady & Kipp 1980) instead
    /// of Benz & Asphaug's summed crack radii.
    #[arg(long)]
    crack_volume: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let (rates, particles, width) = (args.rates, args.particles as usize, args.width as usize);
    let mut rows = Vec::new();
    for &r in &rates {
        let growth = if args.crack_volume { Growth::CrackVolume } else { Growth::RadiusSum };
        let bar = BarParams { particles, growth, ..BarParams::new(r) };
        let res = if width > 0 { tensile_bar::run_3d(bar, width)? } else { tensile_bar::run(bar)? };
        eprintln!(
            "ε̇ = {r:.1e} /s: peak {:.3e} Pa at strain {:.3e} (first flaw {:.3e}), mean D {:.2}, {} steps, {:.2} s",
            res.peak_stress, res.peak_strain, res.first_flaw_strain, res.mean_damage, res.steps, res.wall_s
        );
        rows.push(res);
    }
    let x: Vec<f64> = rows.iter().map(|r| r.strain_rate.ln()).collect();
    let y: Vec<f64> = rows.iter().map(|r| r.peak_stress.ln()).collect();
    let (slope, _) = linear_fit(&x, &y);
    eprintln!("fitted slope {slope:.3} (Grady–Kipp 0.25)");
    let runs: Vec<Headline> = rows
        .iter()
        .map(|r| {
            let mut h = Headline {
                case: "tensile_bar/peak_stress".into(),
                resolution: serde_json::json!({"particles": particles, "strain_rate": r.strain_rate}),
                measured: r.peak_stress,
                reference: f64::NAN,
                wall_s: r.wall_s,
                steps: r.steps,
                ..Default::default()
            };
            h.extra.insert("peak_strain".into(), r.peak_strain.into());
            h
        })
        .collect();
    let head = Headline {
        case: "tensile_bar/slope".into(),
        resolution: serde_json::json!({"particles": particles, "rates": rates}),
        measured: slope,
        reference: 0.25,
        wall_s: rows.iter().map(|r| r.wall_s).sum(),
        steps: rows.iter().map(|r| r.steps).sum(),
        ..Default::default()
    };
    let mut all = vec![head];
    all.extend(runs);
    print(&all, Default::default());
    Ok(())
}
