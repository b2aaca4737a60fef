//! Invariants of the strength and fracture models (proptest) and their
//! closed-form values.

use proptest::prelude::*;
use sped_math::SymTensor;
use sped_rheology::*;

fn input(pressure: f64, energy: f64, strain_rate: SymTensor) -> StressInput {
    StressInput {
        density: 2700.0,
        energy,
        pressure,
        sound_speed: 3000.0,
        strain_rate,
        smoothing_length: 100.0,
        ..Default::default()
    }
}

fn sym(a: [f64; 6]) -> SymTensor {
    SymTensor::new(a[0], a[1], a[2], a[3], a[4], a[5]).deviatoric()
}

fn rock() -> Solid<Collins, BenzAsphaug> {
    let hooke = HookeElastic::new(22.7e9).unwrap();
    Solid::new(hooke, Collins::sugiura_basalt(), BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, 9.0).unwrap())
}

#[test]
fn collins_limits_and_blend() {
    let c = Collins::sugiura_basalt();
    // Y_i(0) = Y0; Y_i → Y_M at high pressure; Y_d = μ_d P.
    assert!((c.yield_stress(0.0, 0.0, 0.0) - 1e7).abs() < 1e-6);
    assert!((c.yield_stress(1e13, 0.0, 0.0) / 3.5e9 - 1.0).abs() < 1e-3);
    let p = 1e8;
    let yi = 1e7 + p / (1.0 + p / (3.5e9 - 1e7));
    assert!((c.yield_stress(p, 0.0, 0.0) - yi).abs() < 1e-6 * yi);
    // Fully damaged: friction, capped at the intact strength.
    assert!((c.yield_stress(p, 0.0, 1.0) - 0.8391 * p).abs() < 1e-3 * p);
    assert!(c.yield_stress(1e12, 0.0, 1.0) <= c.intact(1e12));
    // Tension: cohesion for intact, nothing for damaged.
    assert_eq!(c.yield_stress(-1e8, 0.0, 0.0), 1e7);
    assert_eq!(c.yield_stress(-1e8, 0.0, 1.0), 0.0);
    // Melt softening.
    let m = c.with_melt_energy(3.4e6).unwrap();
    assert!((m.yield_stress(0.0, 1.7e6, 0.0) - 0.5e7).abs() < 1e-3);
    assert_eq!(m.yield_stress(0.0, 4e6, 0.0), 0.0);
    assert!(Collins::new(1e7, 1.0, 1e6, 0.8).is_err());
}

#[test]
fn flaws_are_dealt_until_every_particle_has_one() {
    let n = 2000;
    let w = Weibull::BASALT;
    let volume = 1.0;
    let f = deal_flaws(w, volume, n, 42).unwrap();
    let total: u64 = f.iter().map(|s| s.flaws as u64).sum();
    // The coupon collector needs N H_N ≈ N (ln N + 0.577) draws, with a
    // standard deviation of π N/√6 (Gumbel limit): allow four of them.
    let expected = n as f64 * ((n as f64).ln() + 0.5772);
    let sigma = std::f64::consts::PI * n as f64 / 6f64.sqrt();
    assert!((total as f64 - expected).abs() < 4.0 * sigma, "{total} vs {expected} ± {sigma}");
    assert!(f.iter().all(|s| s.flaws >= 1 && s.min_strain <= s.max_strain));
    // The weakest flaw of the body is flaw 1: ε_1 = (1/(kV))^(1/m).
    let e1 = (1.0 / (w.k * volume)).powf(1.0 / w.m) as f32;
    let weakest = f.iter().map(|s| s.min_strain).fold(f32::INFINITY, f32::min);
    assert!((weakest / e1 - 1.0).abs() < 1e-6);
    // Reproducible from the seed, different for another.
    assert_eq!(f, deal_flaws(w, volume, n, 42).unwrap());
    assert_ne!(f, deal_flaws(w, volume, n, 43).unwrap());
}

#[test]
fn flaw_count_interpolation_is_exact_at_the_ends() {
    let s = DamageState { damage_cbrt: 0.0, min_strain: 1e-4, max_strain: 3e-4, flaws: 9, active: 0 };
    let (lo, hi) = (s.min_strain as f64, s.max_strain as f64);
    assert_eq!(s.flaws_below(0.99 * lo, 9.0), 0);
    assert_eq!(s.flaws_below(lo, 9.0), 1);
    assert_eq!(s.flaws_below(hi, 9.0), 9);
    for j in 1..=9 {
        let e = s.threshold(j, 9.0);
        assert_eq!(s.flaws_below(e * (1.0 + 1e-9), 9.0), j, "flaw {j} at {e}");
    }
}

#[test]
fn tension_activates_flaws_and_damage_grows_to_the_cap() {
    let r = rock();
    let mut state = DamageState { damage_cbrt: 0.0, min_strain: 1e-5, max_strain: 1e-3, flaws: 4, active: 0 };
    let mut stress = SymTensor::ZERO;
    let mut rate = DamageState::default();
    // σ_1 = 1 MPa: ε = 1e6/E ≈ 1.9e-5 > ε_min, far below ε_max.
    let resp = r.evaluate(&input(-1e6, 0.0, SymTensor::ZERO), &mut stress, &mut state, &mut rate);
    assert_eq!(rate.active, 1);
    let cg = BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, 9.0).unwrap().crack_speed();
    assert!((rate.damage_cbrt - cg / 100.0).abs() < 1e-9 * cg);
    assert_eq!(resp.pressure, -1e6);
    // Integrate: D^{1/3} stops at (1/4)^{1/3}.
    for _ in 0..100 {
        r.evaluate(&input(-1e6, 0.0, SymTensor::ZERO), &mut stress, &mut state, &mut rate);
        state.advance(&rate, 1e-3);
    }
    assert!((state.damage() - 0.25).abs() < 1e-12, "{state:?}");
    let resp = r.evaluate(&input(-1e6, 0.0, SymTensor::ZERO), &mut stress, &mut state, &mut rate);
    assert!((resp.pressure + 0.75e6).abs() < 1e-3);
    // Compression activates nothing.
    let mut fresh = DamageState { active: 0, damage_cbrt: 0.0, ..state };
    r.evaluate(&input(1e9, 0.0, SymTensor::ZERO), &mut stress, &mut fresh, &mut rate);
    assert_eq!(rate.active, 0);
    assert_eq!(rate.damage_cbrt, 0.0);
}

proptest! {
    #[test]
    fn limited_stress_is_on_or_inside_the_yield_surface(
        a in proptest::array::uniform6(-1e10f64..1e10), p in -1e10f64..1e10, d in 0.0f64..=1.0, u in 0.0f64..1e7
    ) {
        let c = Collins::sugiura_basalt().with_melt_energy(3.4e6).unwrap();
        let solid = Solid::new(HookeElastic::new(22.7e9).unwrap(), c, NoFracture);
        let mut s = sym(a);
        let before = s;
        solid.evaluate(&input(p, u, SymTensor::ZERO), &mut s, &mut (), &mut ());
        let y = c.yield_stress(p, u, d.min(0.0));
        prop_assert!(s.j2().sqrt() <= y * (1.0 + 1e-12) + 1e-300);
        // f ∈ [0, 1]: the limiter only scales down, along the same direction.
        let f = if before.j2() > 0.0 { (s.j2() / before.j2()).sqrt() } else { 1.0 };
        prop_assert!((0.0..=1.0 + 1e-12).contains(&f));
        prop_assert!((s - before * f).max_abs() <= 1e-9 * before.max_abs() + 1e-300);
    }

    #[test]
    fn yield_is_continuous_in_pressure_and_damage(
        p in -1e10f64..1e10, d in 0.0f64..=1.0, dp in -1.0f64..1.0, dd in -1.0f64..1.0
    ) {
        let c = Collins::sugiura_basalt();
        let y = c.yield_stress(p, 0.0, d);
        let y2 = c.yield_stress(p + dp * 1e-6 * p.abs().max(1.0), 0.0, (d + dd * 1e-9).clamp(0.0, 1.0));
        // Lipschitz: |∂Y/∂P| ≤ max(μ_i, μ_d), |∂Y/∂D| ≤ Y_M.
        prop_assert!((y - y2).abs() <= 1.0 * 1e-6 * p.abs().max(1.0) + 3.5e9 * 1e-9 + 1e-6);
        prop_assert!(y.is_finite() && y >= 0.0);
    }

    #[test]
    fn damage_stays_in_unit_interval_and_never_decreases(
        steps in proptest::collection::vec((-1e9f64..1e9, proptest::array::uniform6(-1e9f64..1e9), 1e-6f64..1e-2), 1..40),
        flaws in 1u32..50
    ) {
        let r = rock();
        let mut state = DamageState { damage_cbrt: 0.0, min_strain: 1e-6, max_strain: 1e-3, flaws, active: 0 };
        let mut rate = DamageState::default();
        let mut last = (0.0, 0);
        for (p, a, dt) in steps {
            let mut stress = sym(a);
            r.evaluate(&input(p, 0.0, SymTensor::ZERO), &mut stress, &mut state, &mut rate);
            state.advance(&rate, dt);
            let d = state.damage();
            prop_assert!((0.0..=1.0).contains(&d), "{state:?}");
            prop_assert!(d >= last.0 && state.active >= last.1, "{state:?} after {last:?}");
            prop_assert!(d <= (state.active as f64 / flaws as f64) * (1.0 + 1e-12));
            last = (d, state.active);
        }
    }
}

#[test]
fn von_mises_limits_at_constant_yield_and_fracture_scales_stress() {
    // Elastic + von Mises: J2 capped at Y whatever the pressure.
    let vm = Solid::new(HookeElastic::new(1e9).unwrap(), VonMises::new(1e6).unwrap(), NoFracture);
    for p in [-1e8, 0.0, 1e9] {
        let mut s = sym([3e6, -1e6, 0.0, 2e6, 0.0, 1e6]);
        vm.evaluate(&input(p, 0.0, SymTensor::ZERO), &mut s, &mut (), &mut ());
        assert!((s.j2().sqrt() - 1e6).abs() < 1e-6 * 1e6);
    }
    // Elastic + fracture (no strength law): the transmitted deviatoric
    // stress is (1 − D) S, the stored one is left alone.
    let ef = Solid::new(
        HookeElastic::new(22.7e9).unwrap(),
        Unlimited,
        BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, 9.0).unwrap(),
    );
    let mut state = DamageState { damage_cbrt: 0.5f64.cbrt(), min_strain: 1e-3, max_strain: 2e-3, flaws: 2, active: 1 };
    let mut s = sym([1e6, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let before = s;
    let mut rate = DamageState::default();
    let r = ef.evaluate(&input(-2e6, 0.0, SymTensor::ZERO), &mut s, &mut state, &mut rate);
    assert_eq!(s, before);
    assert!((r.deviatoric_stress - before * 0.5).max_abs() < 1e-6);
    assert!((r.pressure + 1e6).abs() < 1e-6);
}

#[test]
fn damage_is_capped_by_the_active_flaws() {
    // Damage may not exceed (n_act/n)^{1/3}: a state given D = 1 without any
    // flaw is intact after its first advance (the pitfall of writing
    // `damage_cbrt = 1` by hand), while `fully_damaged` (one flaw, active)
    // stays at D = 1.
    let mut bare = DamageState { damage_cbrt: 1.0, ..Default::default() };
    bare.advance(&DamageState::default(), 1.0);
    assert_eq!(bare.damage(), 0.0);
    let mut full = DamageState::fully_damaged();
    full.advance(&DamageState::default(), 1.0);
    assert_eq!(full.damage(), 1.0);
}
