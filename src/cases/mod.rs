//! The verification cases.

pub mod conservation;
pub mod elastic_wave;
pub mod evrard;
pub mod granular;
pub mod gravity;
pub mod oscillating_plate;
pub mod plasticity;
pub mod rubber_rings;
pub mod sod;
pub mod spin;
pub mod stability;
pub mod tensile_bar;
pub mod variable_h;

/// Least-squares slope and intercept of `y` against `x`.
pub fn linear_fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let slope = sxy / sxx;
    (slope, my - slope * mx)
}
