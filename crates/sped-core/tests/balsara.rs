//! The Balsara switch in a whole system: off in shear, on in compression
//! (the unit tests of the switch itself are in sped-sph's `terms::balsara`).

use sped_core::terms::{ArtificialViscosity, Balsara, PairTerm};
use sped_core::{Material, Particles, SimulationBuilder, scene::Body};
use sped_eos::LinearElastic;
use sped_kernels::CubicSpline;
use sped_math::{D2, DVec3};
use sped_rheology::HookeElastic;

/// The switch's `η` (`terms::balsara`'s `ETA`).
const ETA: f64 = 1e-4;

/// The heating rate `Σ m du/dt` of a 2D block at rest density (no
/// stress: the viscosity alone heats) in the velocity field `v(x)`, and
/// the block's `η c/h`.
fn heating<T: PairTerm>(terms: T, velocity: impl Fn(DVec3) -> DVec3) -> (f64, f64) {
    let mut particles = Particles::new();
    Body::block(DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0))
        .spacing(0.05)
        .density(1000.0)
        .add_with::<D2, _>(&mut particles, |p| p.velocity = velocity(p.position))
        .unwrap();
    let material = Material::new("block", LinearElastic::new(1000.0, 1e6).unwrap(), HookeElastic::new(5e5).unwrap());
    let sim = SimulationBuilder::new(D2, CubicSpline, vec![material], particles).terms(terms).build().unwrap();
    let p = sim.particles();
    let heat = p.mass.iter().zip(sim.energy_rates()).map(|(m, du)| m * du).sum();
    (heat, ETA * p.sound_speed[0] / p.smoothing_length[0])
}

#[test]
fn the_switch_is_off_in_shear_and_on_in_compression() {
    let visc = ArtificialViscosity::default();
    // Simple shear v = (γ y, 0), γ = 1/s: ∇·v = 0, |∇×v| = γ. The plain
    // viscosity heats it (half the pairs approach); behind the switch
    // nothing is left but the round-off of a zero divergence (the
    // consistent correction makes the gradient of a linear field exact).
    let shear = |x: DVec3| DVec3::new(x.y, 0.0, 0.0);
    let (plain, _) = heating(visc, shear);
    let (switched, _) = heating(Balsara(visc), shear);
    assert!(plain > 0.0, "the plain viscosity heats a shear flow: {plain:e}");
    assert!(switched.abs() < 1e-10 * plain, "the switch leaves {switched:e} of {plain:e}");
    // Uniform compression v = −γ (x − x_c): ∇·v = −2γ, no curl, so every
    // particle has f = 2γ/(2γ + η c/h) and the heating is that fraction
    // of the plain one (to round-off).
    let squeeze = |x: DVec3| (DVec3::new(0.5, 0.5, 0.0) - x) * 1.0;
    let (plain, eta_c_h) = heating(visc, squeeze);
    let (switched, _) = heating(Balsara(visc), squeeze);
    let f = 2.0 / (2.0 + eta_c_h);
    assert!(plain > 0.0 && f < 1.0);
    assert!((switched / plain - f).abs() < 1e-9, "{} against f = {f}", switched / plain);
}
