//! Plasticity through the solver: the stored stress stays on or inside the
//! yield surface with every integrator and yield model, a strain cycle
//! follows the exact elastic–perfectly-plastic loop, and a flyer-plate
//! impact meets its elastic precursor, elastic limit and Hugoniot plateau.

use proptest::prelude::*;
use sped::prelude::*;
use sped::rheology::{FractureModel, YieldCriterion};
use sped_validation::cases::plasticity::{self, CycleParams, CycleResult, PlateParams, PlateResult};

/// The yield check a user can make on the stored state: `sqrt(J2)` of every
/// particle against `Y(P(ρ, u), u, D)` of its material, where `P` is the
/// EOS pressure of the stored density and energy. Returns the largest
/// `sqrt(J2) − Y (1 + 1e-12)` over `Y`'s scale (≤ 0 when admissible).
fn yield_violation<E: EquationOfState, Y: YieldCriterion, F: FractureModel>(
    p: &Particles<F::State>,
    materials: &[Material<E, Solid<Y, F>>],
) -> f64 {
    let mut worst = f64::NEG_INFINITY;
    for i in 0..p.len() {
        let m = &materials[p.material[i] as usize];
        let pressure = m.eos.evaluate(p.density[i], p.energy[i]).pressure;
        let damage = m.rheology.fracture.damage(&p.rheology_state[i]);
        let y = m.rheology.yield_criterion.yield_stress(pressure, p.energy[i], damage).max(0.0);
        let scale = y.max(1.0);
        worst = worst.max((p.deviatoric_stress[i].j2().sqrt() - y * (1.0 + 1e-12)) / scale);
    }
    worst
}

/// A 4³ block of boundary particles driven by a piecewise-constant random
/// velocity gradient (so the strain-rate history is prescribed and every
/// particle yields within a few steps); after every step the stored stress
/// must be admissible.
fn random_history<I: Integrator, E: EquationOfState<State = ()>, Y: YieldCriterion, F: FractureModel>(
    integrator: I,
    eos: E,
    solid: Solid<Y, F>,
    gradients: &[[f64; 9]],
    flaws: impl Fn(usize) -> F::State,
) -> f64 {
    let dx = 0.1;
    let rho = eos.reference_density();
    let pts = scene::lattice::<D3>(DVec3::ZERO, DVec3::splat(0.4), dx, |_| true);
    let mut particles = Particles::new();
    let mut k = 0;
    Body::points(&pts)
        .spacing(dx)
        .density(rho)
        .kind(ParticleKind::Boundary)
        .add_with::<D3, _>(&mut particles, |p| {
            p.rheology_state = flaws(k);
            k += 1;
        })
        .unwrap();
    let mut control = TimeStepControl::default();
    control.fixed_dt = Some(1e-6);
    let mut sim = SimulationBuilder::new(D3, CubicSpline, vec![Material::new("m", eos, solid)], particles)
        .time_step(control)
        .integrator(integrator)
        .build()
        .unwrap();
    let centre = DVec3::splat(0.2);
    let mut worst = yield_violation(sim.particles(), sim.materials());
    for g in gradients {
        {
            let p = sim.particles_mut();
            for i in 0..p.len() {
                let d = p.position[i] - centre;
                p.velocity[i] = DVec3::new(
                    g[0] * d.x + g[1] * d.y + g[2] * d.z,
                    g[3] * d.x + g[4] * d.y + g[5] * d.z,
                    g[6] * d.x + g[7] * d.y + g[8] * d.z,
                );
            }
        }
        for _ in 0..6 {
            sim.step().unwrap();
            worst = worst.max(yield_violation(sim.particles(), sim.materials()));
        }
    }
    worst
}

fn basalt() -> Tillotson {
    Tillotson::new(TillotsonParameters::BASALT).unwrap()
}

fn flaws_for(n: usize) -> Vec<DamageState> {
    deal_flaws(Weibull::BASALT, 64.0 * 1e-3, n, 5).unwrap()
}

/// Every yield model, with and without damage, under one integrator.
fn all_models<I: Integrator + Copy>(integrator: I, gradients: &[[f64; 9]]) -> [(&'static str, f64); 6] {
    let hooke = HookeElastic::new(22.7e9).unwrap();
    let linear = LinearElastic::new(2700.0, 26.7e9).unwrap();
    let ba = BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, Weibull::BASALT.m).unwrap();
    let flaws = flaws_for(64);
    [
        (
            "von_mises",
            random_history(
                integrator,
                linear,
                Solid::new(hooke, VonMises::from_uniaxial(0.1e9).unwrap(), NoFracture),
                gradients,
                |_| (),
            ),
        ),
        (
            "von_mises+damage",
            random_history(
                integrator,
                linear,
                Solid::new(hooke, VonMises::from_uniaxial(0.1e9).unwrap(), ba),
                gradients,
                |k| flaws[k],
            ),
        ),
        (
            "collins",
            random_history(
                integrator,
                basalt(),
                Solid::new(hooke, Collins::sugiura_basalt(), NoFracture),
                gradients,
                |_| (),
            ),
        ),
        (
            "collins+damage",
            random_history(integrator, basalt(), Solid::new(hooke, Collins::sugiura_basalt(), ba), gradients, |k| {
                flaws[k]
            }),
        ),
        (
            "friction",
            random_history(
                integrator,
                basalt(),
                Solid::new(hooke, Friction::new(0.839).unwrap(), NoFracture),
                gradients,
                |_| (),
            ),
        ),
        (
            "friction+damage",
            random_history(
                integrator,
                basalt(),
                Solid::new(hooke, Friction::new(0.839).unwrap(), ba),
                gradients,
                |k| flaws[k],
            ),
        ),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]

    /// Integrators × yield models × random strain-rate histories: the
    /// stress a step leaves is on or inside the yield surface to 1e-12.
    /// Rates up to 300 /s at dt = 1 µs strain each particle by 3e-4 per
    /// step, several yield strains of 10 MPa-cohesion rock per segment.
    #[test]
    fn stored_stress_is_admissible_after_every_step(
        gradients in proptest::collection::vec(proptest::array::uniform9(-300.0f64..300.0), 3)
    ) {
        for (name, v) in all_models(AnyIntegrator::from(Leapfrog), &gradients) {
            prop_assert!(v <= 0.0, "leapfrog, {}: sqrt(J2) above Y by {:e} of Y", name, v);
        }
        for (name, v) in all_models(AnyIntegrator::from(MidpointRk2), &gradients) {
            prop_assert!(v <= 0.0, "midpoint RK2, {}: sqrt(J2) above Y by {:e} of Y", name, v);
        }
    }
}

fn check_cycle(name: &str, r: &CycleResult) {
    let m = CycleParams::default().material;
    let slope = m.longitudinal_modulus();
    eprintln!(
        "{name}: max |σ − σ_exact|/σ_HEL {:.2e}, sqrt(J2)/Y − 1 ≤ {:.1e}, elastic slope {:.4e} (K + 4μ/3 = {:.4e}), \
         loop work {:.5e} J/kg (exact {:.5e}), {} steps",
        r.max_stress_error, r.max_yield_excess, r.elastic_slope, slope, r.dissipated, r.dissipated_exact, r.steps
    );
    // The stored stress is exact but for the O(dt²) continuity error of the
    // density (measured 2.3e-8 at e_Y/40 per step); a stress left off the
    // yield surface, as the lost return did, errs by O(1).
    assert!(r.max_stress_error < 1e-6, "{name}: stress off the exact loop by {} σ_HEL", r.max_stress_error);
    assert!(r.max_yield_excess <= 1e-12, "{name}: sqrt(J2) above Y by {:e}", r.max_yield_excess);
    // Elastic slope: the 2 %; the fit over |e| ≤ 0.8 e_Y sees the
    // EOS's curvature, +0.14 % measured.
    assert!((r.elastic_slope / slope - 1.0).abs() < 0.02, "{name}: slope {} vs {slope}", r.elastic_slope);
    // Yield at the Hugoniot elastic limit and reverse yield: the path's
    // extreme stresses are ±(the exact values at the turning points).
    let hel = m.hugoniot_elastic_limit();
    assert!((hel / m.hugoniot_elastic_limit_linear() - 1.0).abs() < 0.01, "HEL {hel}");
    let most_compressive = r.points.iter().map(|q| q.stress).fold(f64::INFINITY, f64::min);
    let exact_most = r.points.iter().map(|q| q.exact).fold(f64::INFINITY, f64::min);
    assert!((most_compressive / exact_most - 1.0).abs() < 0.02, "{most_compressive} vs {exact_most}");
    let reverse = r.points.iter().map(|q| q.stress).fold(f64::NEG_INFINITY, f64::max);
    assert!((reverse - m.deviator_cap()).abs() < 0.02 * hel, "reverse yield at σ = {reverse}, not at (2/3)Y0");
    // Dissipated work = loop area (issue: 2 %). With the full correction the
    // energy equation's divergence is exact for this linear velocity field;
    // the rest is the time step's (measured 3e-5).
    let w = r.dissipated / r.dissipated_exact - 1.0;
    assert!(w.abs() < 0.02, "{name}: loop work {} vs {}", r.dissipated, r.dissipated_exact);
    // The exact integral against the small-strain loop: a parallelogram
    // (4/3) Y0 high and 2 e_Y wide for A = 4, per unit mass over ρ0; the
    // finite strain (ρ up to 2 % above ρ0 in the loop) makes it 1.1 % less.
    let area = (4.0 / 3.0) * m.uniaxial_yield * 2.0 * m.yield_strain() / m.density;
    assert!(
        (r.dissipated_exact / area - 1.0).abs() < 0.02,
        "exact loop {} vs parallelogram {area}",
        r.dissipated_exact
    );
}

#[test]
fn strain_cycle_follows_the_exact_elastic_plastic_loop() {
    check_cycle("leapfrog", &plasticity::cycle(AnyIntegrator::from(Leapfrog), CycleParams::default()).unwrap());
    check_cycle("midpoint RK2", &plasticity::cycle(AnyIntegrator::from(MidpointRk2), CycleParams::default()).unwrap());
}

fn report(name: &str, r: &PlateResult) {
    eprintln!(
        "{name}: precursor {:.1} m/s (c_L {:.1}), elastic limit {:.4e} Pa (exact {:.4e}), plateau {:.4e} Pa \
         (Hugoniot {:.4e}), kinetic energy left {:.4}, {} steps, {:.1} s",
        r.precursor_speed,
        r.longitudinal_speed,
        r.elastic_limit,
        r.elastic_limit_exact,
        r.plateau,
        r.plateau_exact,
        r.kinetic_fraction,
        r.steps,
        r.wall_s
    );
}

#[test]
fn flyer_plate_meets_precursor_elastic_limit_and_hugoniot() {
    let _cores = crate::common::all_cores();
    for (name, r) in [
        ("leapfrog", plasticity::flyer_plate(AnyIntegrator::from(Leapfrog), PlateParams::new(800, 0.3)).unwrap()),
        (
            "midpoint RK2",
            plasticity::flyer_plate(AnyIntegrator::from(MidpointRk2), PlateParams::new(800, 0.3)).unwrap(),
        ),
    ] {
        report(name, &r);
        // The precursor's half-height point, interpolated: 0.45 % fast at 800
        // particles per plate (0.35 % at 400, 0.19 % at 1600: the front
        // spreads by dispersion); 1 % bounds it.
        assert!((r.precursor_speed / r.longitudinal_speed - 1.0).abs() < 0.01, "{name}: {}", r.precursor_speed);
        // Elastic limit between the fronts: +1.0 % at 400, +0.09 % at 800,
        // +0.002 % at 1600 (the fronts' tails recede); 1 % at 800.
        assert!((r.elastic_limit / r.elastic_limit_exact - 1.0).abs() < 0.01, "{name}: {}", r.elastic_limit);
        // Plateau on the model's own Hugoniot: −0.06 % at 400–1600.
        assert!((r.plateau / r.plateau_exact - 1.0).abs() < 0.005, "{name}: {}", r.plateau);
        assert!(r.max_yield_excess <= 1e-12, "{name}: {}", r.max_yield_excess);
    }
}

/// Morris & Monaghan's switch (α between 0.1 and 1, β = 2α) in place of
/// the constant α = 1, β = 2: the plate impact's shock raises α where it
/// passes, so the precursor, the elastic limit and the Hugoniot plateau
/// keep the constant viscosity's values within 1 % (measured at 800
/// particles per plate: −0.4 %, +0.8 %, −0.3 %). The release is another
/// matter: the kinetic energy left after it is the viscosity's work, and
/// the constant α's is far from converged (0.21, 0.49, 0.58, 0.64 of the
/// initial at 400, 800, 1 600, 3 200 per plate; the switch's 0.50, 0.60,
/// 0.67, 0.72). The switch at 800 is nearer the constant α at 1 600 than
/// the constant α at 800 is: it removes spurious heating, and the test
/// asserts that.
#[test]
fn a_viscosity_switch_keeps_the_plate_impacts_hugoniot_and_nears_the_converged_release() {
    use sped::core::terms::MorrisMonaghan;
    let _cores = crate::common::all_cores();
    let plain = plasticity::flyer_plate(AnyIntegrator::from(Leapfrog), PlateParams::new(800, 0.3)).unwrap();
    let finer = plasticity::flyer_plate(AnyIntegrator::from(Leapfrog), PlateParams::new(1600, 0.3)).unwrap();
    let switched = plasticity::flyer_plate_with_terms(
        AnyIntegrator::from(Leapfrog),
        PlateParams::new(800, 0.3),
        MorrisMonaghan::new(ArtificialViscosity::default()),
    )
    .unwrap();
    report("constant α", &plain);
    report("constant α, 1 600 per plate", &finer);
    report("Morris & Monaghan", &switched);
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(rel(switched.precursor_speed, plain.precursor_speed) < 0.01, "{switched:?}");
    assert!(rel(switched.elastic_limit, plain.elastic_limit) < 0.01, "{switched:?}");
    assert!(rel(switched.plateau, plain.plateau) < 0.01, "{switched:?}");
    assert!(switched.max_yield_excess <= 1e-12);
    let (k_switched, k_plain, k_finer) = (switched.kinetic_fraction, plain.kinetic_fraction, finer.kinetic_fraction);
    assert!(
        (k_switched - k_finer).abs() < 0.5 * (k_plain - k_finer).abs(),
        "kinetic energy left: switched {k_switched}, constant {k_plain}, constant at twice the resolution {k_finer}"
    );
}

#[test]
fn flyer_plate_release_converges_with_the_step_for_both_integrators() {
    let _cores = crate::common::all_cores();
    // After release the kinetic energy left depends on the plastic work of
    // unloading: both integrators must converge to the same value as dt
    // falls (with the return lost under leapfrog they did not: 0.87 against
    // 0.77 of the initial kinetic energy).
    let mut diffs = Vec::new();
    let mut previous: Option<(f64, f64)> = None;
    let mut changes = Vec::new();
    for c in [0.4, 0.2, 0.1] {
        let lf = plasticity::flyer_plate(AnyIntegrator::from(Leapfrog), PlateParams::new(400, c)).unwrap();
        let rk = plasticity::flyer_plate(AnyIntegrator::from(MidpointRk2), PlateParams::new(400, c)).unwrap();
        report(&format!("leapfrog C = {c}"), &lf);
        report(&format!("midpoint RK2 C = {c}"), &rk);
        assert!(lf.max_yield_excess <= 1e-12 && rk.max_yield_excess <= 1e-12);
        diffs.push((lf.kinetic_fraction - rk.kinetic_fraction).abs());
        if let Some((a, b)) = previous {
            changes.push(((lf.kinetic_fraction - a).abs(), (rk.kinetic_fraction - b).abs()));
        }
        previous = Some((lf.kinetic_fraction, rk.kinetic_fraction));
    }
    eprintln!("|KE_leapfrog − KE_rk2|/KE0 by C = 0.4, 0.2, 0.1: {diffs:?}; self-changes {changes:?}");
    // Each integrator converges: halving the step at least halves its own
    // change (measured 0.072 → 0.016 for leapfrog, 0.066 → 0.023 for RK2).
    // The two agree within that truncation error: their gap at the finest
    // step is below the smaller one's last change, and below 1 % of KE0.
    // (With the textbook RK2 corrector the gap itself fell as 0.075, 0.017,
    // 0.004; with the trapezoidal one, whose positions move as leapfrog's,
    // it is 0.0013, 0.0080, 0.0010: the two share their leading position
    // error, so the gap is no longer one error term that halves.)
    assert!(changes[1].0 < 0.5 * changes[0].0 && changes[1].1 < 0.5 * changes[0].1, "{changes:?}");
    assert!(diffs[2] < changes[1].0.min(changes[1].1), "{diffs:?} {changes:?}");
    assert!(diffs[2] < 0.01, "integrators differ by {} of the initial kinetic energy", diffs[2]);
}
