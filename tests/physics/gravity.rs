//! Integration tests of self-gravity: the tree's accuracy, a uniform
//! sphere's binding energy, hydrostatic equilibrium, a Kepler orbit and
//! the Evrard collapse. Each tolerance says why.

use sped::prelude::*;
use sped_validation::cases::gravity;

#[test]
fn tree_gravity_is_accurate_and_nearly_momentum_free() {
    let (pos, mass, h, _) = gravity::unit_sphere(10_000);
    let (sample, reference, _) = gravity::direct_sample(&pos, &mass, &h, 10);
    let r = gravity::accuracy(&pos, &mass, &h, &sample, &reference, 0.5, Multipole::Quadrupole);
    // The bound: 99th percentile below 1e-2 at θ = 0.5 with quadrupoles
    // (measured 4.2e-3 at N = 1e4).
    assert!(r.p99 < 1e-2, "{r:?}");
    // Barnes–Hut is not symmetric: the net force is small, bounded by 1e-4.
    assert!(r.net_force < 1e-4, "{r:?}");
}

#[test]
fn uniform_sphere_binding_energy_within_one_percent() {
    let be = gravity::binding_energy(10_000, false);
    // −3GM²/(5R) for the sphere of equal volume; the lattice's surface
    // roughness and the kernel softening (which weakens the ~70 nearest pairs
    // of each particle) make the discrete sum 0.45 % shallower at N = 1e4.
    let err = (be.tree - be.reference).abs() / be.reference.abs();
    assert!(err < 1e-2, "{be:?}");
}

#[test]
fn basalt_sphere_stays_in_hydrostatic_equilibrium() {
    let _cores = crate::common::all_cores();
    let r = gravity::hydrostatic(gravity::HydrostaticParams::ci()).unwrap();
    // Central pressure within 10 % of (2/3)πGρ²R² (the bound; the fit
    // of P_c(1 − r²/R²) over ~4 particle radii is good to a few per cent).
    let err = (r.central_pressure - r.reference_pressure).abs() / r.reference_pressure;
    assert!(err < 0.1, "{r:?}");
    let (lo, hi) = r.central_pressure_range;
    assert!(lo > 0.9 * r.reference_pressure && hi < 1.1 * r.reference_pressure, "{r:?}");
    // Quiet and not ringing up.
    assert!(r.max_rms_velocity < 1.0, "{r:?}");
    assert!(r.rms_first_last.1 <= r.rms_first_last.0, "{r:?}");
    assert!(r.gravity.reused > 0, "{r:?}");
}

#[test]
fn two_bodies_follow_their_kepler_orbit() {
    let _cores = crate::common::all_cores();
    let p = gravity::KeplerParams { dx: 0.5, ..gravity::KeplerParams::example() };
    let r = gravity::kepler(p).unwrap();
    // The bound: period within 1 % after one orbit (bodies ten radii
    // apart: tidal and quadrupole corrections are ~(R/a)² × small).
    assert!((r.period - r.reference).abs() < 0.01 * r.reference, "{r:?}");
}

#[test]
fn evrard_collapse_conserves_total_energy() {
    let _cores = crate::common::all_cores();
    use sped_validation::cases::evrard::{self, EvrardParams};
    // Evrard (1988): γ = 5/3, G = M = R = 1, ρ ∝ 1/r, u = 0.05, to t = 3
    // (collapse, bounce, virialisation). Without the softening term of the
    // smoothing lengths that follow the density, this run lost 5.0 % of E0;
    // with it, 1.4e-4 (continuity) and 7.7e-4 (summation) were measured:
    // the bounds leave a margin of 7 and 4 for the time-step error.
    let r = evrard::run(EvrardParams::new(1200)).unwrap();
    let i = r.initial();
    eprintln!(
        "{} particles: W0 {:.5}, U0 {:.5}, max |ΔE|/|E0| {:.2e}, {} steps",
        r.particles, i.potential, i.internal, r.energy_error, r.steps
    );
    assert!(r.energy_error < 1e-3, "{}", r.energy_error);
    assert!((i.internal - 0.05).abs() < 1e-12);
    // The stretched lattice and the softening make W0 less bound than the
    // continuum's −2/3 by 1.8 % at 1207 particles (0.7 % at 5009).
    assert!((i.potential + 2.0 / 3.0).abs() < 0.025, "{}", i.potential);
    let s = evrard::run(EvrardParams { density: DensityMode::Summation, ..EvrardParams::new(1200) }).unwrap();
    eprintln!("summation: max |ΔE|/|E0| {:.2e}", s.energy_error);
    assert!(s.energy_error < 3e-3, "{}", s.energy_error);
}
