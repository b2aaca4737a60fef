//! Scene files with random values for every key, inside and outside their
//! ranges (issue 17): parsing and running never panic and never hang. Each
//! scene is parsed and, when valid, pre-flighted, built and run for a
//! bounded number of steps; the outcome is a finished run or a typed error
//! whose exit code is one of the documented ones.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use sped_cli::error::{EXIT_CHECKPOINT, EXIT_IO, EXIT_SIMULATION, EXIT_USAGE};
use sped_cli::runner::Existing;
use sped_cli::{RunOptions, Scene, run_scene};
use std::fmt::Write;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A TOML float: within `lo..hi` (log-uniform when the range spans decades)
/// 19 times in 20, else one of the values that make no sense for most keys
/// (NaN, ±∞, negative, zero, extreme). With some 25 keys a scene, about a
/// third of the scenes are valid throughout and run; the others each probe
/// a value out of range somewhere.
fn float(lo: f64, hi: f64) -> impl Strategy<Value = String> {
    let special = prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("-1.0".to_string()),
        Just("0.0".to_string()),
        Just("1e300".to_string()),
        Just("1e-300".to_string()),
    ];
    let inside = (0.0..1.0f64).prop_map(move |u| {
        let v = if lo > 0.0 && hi / lo > 100.0 { lo * (hi / lo).powf(u) } else { lo + u * (hi - lo) };
        format!("{v:e}")
    });
    prop_oneof![19 => inside, 1 => special]
}

fn pick(options: &'static [&'static str]) -> impl Strategy<Value = String> {
    proptest::sample::select(options).prop_map(|s| s.to_string())
}

/// One of `valid`, or once in 20 a name the file format does not have.
fn name(valid: &'static [&'static str], bad: &'static str) -> impl Strategy<Value = String> {
    prop_oneof![19 => pick(valid), 1 => Just(bad.to_string())]
}

fn maybe(s: impl Strategy<Value = String>) -> impl Strategy<Value = Option<String>> {
    proptest::option::weighted(0.5, s)
}

/// `key = value` lines for the keys that were drawn.
fn optional_keys<const N: usize>(s: &mut String, keys: [(&str, Option<String>); N]) {
    for (k, x) in keys {
        if let Some(x) = x {
            writeln!(s, "{k} = {x}").unwrap();
        }
    }
}

fn vec3(lo: f64, hi: f64) -> impl Strategy<Value = String> {
    (float(lo, hi), float(lo, hi), float(lo, hi)).prop_map(|(a, b, c)| format!("[{a}, {b}, {c}]"))
}

/// One `[[bodies]]` table: a ball of radius 0.2–0.5 m or a box of edges
/// 0.2–0.75 m, and an in-range spacing of 0.1–0.2 m, so that a valid body
/// holds at most about 500 particles; the out-of-range spacings include one far too fine
/// for any machine (refused by the memory check before any particle is
/// placed) and one larger than the body.
fn body() -> impl Strategy<Value = String> {
    let shape = prop_oneof![
        (vec3(-0.5, 0.5), float(0.2, 0.5))
            .prop_map(|(c, r)| format!("{{ sphere = {{ centre = {c}, radius = {r} }} }}")),
        (vec3(-0.25, 0.0), vec3(0.2, 0.5)).prop_map(|(lo, hi)| format!("{{ box = {{ min = {lo}, max = {hi} }} }}")),
    ];
    let spacing = prop_oneof![
        19 => (0.1..0.2f64).prop_map(|dx| format!("{dx:e}")),
        1 => pick(&["0.0", "-0.1", "nan", "inf", "1e-9", "10.0"]),
    ];
    (
        shape,
        spacing,
        maybe(float(1.0, 2.0)),
        maybe(float(100.0, 1e4)),
        maybe(float(0.0, 1e6)),
        maybe(vec3(-10.0, 10.0)),
        maybe(vec3(-1.0, 1.0)),
        proptest::bool::weighted(0.1),
        proptest::bool::weighted(0.2),
        name(&["rock", "rock", "fluid"], "nothing"),
    )
        .prop_map(|(shape, spacing, h, rho, u, v, w, hydrostatic, boundary, material)| {
            let mut s = format!("[[bodies]]\nmaterial = \"{material}\"\nshape = {shape}\nspacing = {spacing}\n");
            optional_keys(
                &mut s,
                [("smoothing_factor", h), ("density", rho), ("energy", u), ("velocity", v), ("angular_velocity", w)],
            );
            writeln!(s, "hydrostatic = {hydrostatic}\nboundary = {boundary}").unwrap();
            s
        })
}

fn materials() -> impl Strategy<Value = String> {
    let eos = prop_oneof![
        (float(100.0, 1e4), float(1e5, 1e11))
            .prop_map(|(d, k)| format!("{{ model = \"linear\", density = {d}, bulk_modulus = {k} }}")),
        name(&["basalt", "ice", "iron", "granite"], "marble")
            .prop_map(|p| format!("{{ model = \"tillotson\", preset = \"{p}\" }}")),
        (float(1.1, 2.0), float(0.1, 10.0))
            .prop_map(|(g, d)| format!("{{ model = \"ideal_gas\", gamma = {g}, density = {d} }}")),
    ];
    let strength = prop_oneof![
        Just(String::new()),
        float(1e5, 1e9).prop_map(|y| format!("strength = {{ model = \"von_mises\", yield_stress = {y} }}\n")),
        Just("strength = { model = \"collins\", preset = \"sugiura_basalt\" }\n".to_string()),
        (float(1e4, 1e8), float(0.1, 2.0), float(1e7, 1e10), float(0.1, 1.0)).prop_map(|(c, f, l, d)| format!(
            "strength = {{ model = \"collins\", cohesion = {c}, intact_friction = {f}, limit = {l}, damaged_friction = {d} }}\n"
        )),
        float(0.0, 1.0).prop_map(|c| format!("strength = {{ model = \"friction\", coefficient = {c} }}\n")),
    ];
    let model = name(&["benz_asphaug", "benz_asphaug", "crack_volume"], "griffith");
    let fracture = prop_oneof![
        2 => Just(String::new()),
        1 => (model, float(1e30, 1e40), float(1.0, 12.0), 0..100u64).prop_map(|(model, k, m, seed)| format!(
            "fracture = {{ model = \"{model}\", weibull_k = {k}, weibull_m = {m}, seed = {seed} }}\n"
        )),
    ];
    // The second material: a solid without shear stiffness or a fluid.
    let fluid = prop_oneof![Just("shear_modulus = 0.0"), Just("rheology = \"fluid\"")];
    (eos, float(1e5, 5e10), strength, fracture, fluid).prop_map(|(eos, g, strength, fracture, fluid)| {
        format!(
            "[[materials]]\nname = \"rock\"\neos = {eos}\nshear_modulus = {g}\n{strength}{fracture}\n\
             [[materials]]\nname = \"fluid\"\neos = {{ model = \"linear\", density = 1000.0, bulk_modulus = 2.2e9 }}\n\
             {fluid}\n"
        )
    })
}

fn sections() -> impl Strategy<Value = String> {
    let head = (
        prop_oneof![19 => pick(&["2", "3", "3"]), 1 => pick(&["1", "4", "0"])],
        name(&["cubic_spline", "wendland_c2", "wendland_c4", "gaussian"], "quintic"),
        name(&["leapfrog", "midpoint_rk2"], "euler"),
        float(1e-6, 1e-2),
        maybe(float(0.01, 2.0)),
    )
        .prop_map(|(d, k, i, end, guard)| {
            let guard = guard.map(|g| format!("energy_guard = {g}\n")).unwrap_or_default();
            format!(
                "dimension = {d}\nkernel = \"{k}\"\nintegrator = \"{i}\"\n[run]\nend_time = {end}\nmax_steps = 3\n{guard}"
            )
        });
    let sph = (
        name(&["continuity", "continuity", "summation"], "volume"),
        float(0.0, 2.0),
        float(0.0, 4.0),
        maybe(float(0.0, 0.5).prop_map(|e| format!("{{ epsilon = {e}, exponent = 4 }}"))),
        maybe(float(0.0, 1.0)),
        name(&["auto", "none", "velocity_gradient", "full", "consistent", "quadratic"], "best"),
        maybe(float(0.0, 1.0)),
        name(&["longitudinal", "bulk"], "shear"),
    )
        .prop_map(|(density, alpha, beta, stress, xsph, correction, skin, signal)| {
            let mut s = format!(
                "[sph]\ndensity = \"{density}\"\nviscosity = {{ alpha = {alpha}, beta = {beta} }}\nkernel_correction = \"{correction}\"\nsignal_speed = \"{signal}\"\n"
            );
            optional_keys(&mut s, [("artificial_stress", stress), ("xsph", xsph), ("neighbour_skin", skin)]);
            s
        });
    let time_step = (maybe(float(0.05, 1.0)), maybe(float(1e-9, 1e-3)), maybe(float(1e-12, 1e-6))).prop_map(
        |(courant, fixed, min)| {
            let mut s = String::from("[time_step]\n");
            optional_keys(&mut s, [("courant", courant), ("fixed_dt", fixed), ("min_dt", min)]);
            s
        },
    );
    let gravity = prop_oneof![
        Just(String::new()),
        vec3(-20.0, 20.0).prop_map(|a| format!("[gravity]\nmodel = \"uniform\"\nacceleration = {a}\n")),
        maybe(float(1e-11, 1.0)).prop_map(|g| format!(
            "[gravity]\nmodel = \"direct\"\n{}",
            g.map(|g| format!("constant = {g}\n")).unwrap_or_default()
        )),
        (float(0.1, 1.0), maybe(float(0.0, 0.2))).prop_map(|(t, r)| format!(
            "[gravity]\nmodel = \"tree\"\ntheta = {t}\n{}",
            r.map(|r| format!("reuse_fraction = {r}\n")).unwrap_or_default()
        )),
        Just("[gravity]\nmodel = \"newtonian\"\n".to_string()),
        Just(String::new()),
        Just(String::new()),
    ];
    let output = (
        maybe(float(1e-6, 1e-3)),
        name(&["[\"vtu\"]", "[\"csv\"]", "[\"vtu\", \"csv\"]", "[]"], "[\"png\"]"),
        maybe(name(&["[\"velocity\", \"density\"]", "[\"pressure\"]"], "[\"colour\"]")),
        maybe(name(&["1", "2"], "0")),
    )
        .prop_map(|(every, formats, fields, ck)| {
            let mut s = format!("[output]\nformats = {formats}\n");
            optional_keys(&mut s, [("every", every), ("fields", fields), ("checkpoint_every_steps", ck)]);
            s
        });
    (head, sph, time_step, gravity, materials(), proptest::collection::vec(body(), 1..=2), output).prop_map(
        |(head, sph, ts, g, m, bodies, out)| format!("{head}\n{sph}\n{ts}\n{g}\n{m}\n{}\n{out}", bodies.join("\n")),
    )
}

static CASE: AtomicUsize = AtomicUsize::new(0);
static RAN: AtomicUsize = AtomicUsize::new(0);

fn one_scene(text: &str) -> Result<(), TestCaseError> {
    let scene = match Scene::parse(text) {
        Ok(s) => s,
        // A scene error names its key (the messages are checked in cli.rs).
        Err(e) => {
            prop_assert!(!e.to_string().is_empty());
            return Ok(());
        }
    };
    let k = CASE.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("sped-fuzz-{}-{k}", std::process::id()));
    let opts =
        RunOptions { quiet: true, output_dir: Some(dir.clone()), existing: Existing::Replace, ..Default::default() };
    let outcome = run_scene(&scene, &opts, None);
    let _ = std::fs::remove_dir_all(&dir);
    match outcome {
        // The step budget of 3 bounds every run.
        Ok(r) => {
            prop_assert!(r.steps <= 3, "{} steps\n{text}", r.steps);
            RAN.fetch_add(1, Ordering::Relaxed);
        }
        Err(e) => {
            let code = e.exit_code();
            prop_assert!(
                [EXIT_SIMULATION, EXIT_USAGE, EXIT_IO, EXIT_CHECKPOINT].contains(&code),
                "exit {code}: {e}\n{text}"
            );
            prop_assert!(!e.to_string().is_empty());
        }
    }
    Ok(())
}

/// Runs `f` on a thread with the `sped` binary's main-thread stack
/// (8 MiB) rather than a test thread's 2 MiB: the command is compiled
/// unoptimised in a test build, where a run's frames (one solver type per
/// scene family) take 2–4 MiB.
fn on_a_main_thread_stack(f: impl FnOnce() + Send + 'static) {
    let t = std::thread::Builder::new().stack_size(8 << 20).spawn(f).unwrap();
    if let Err(panic) = t.join() {
        std::panic::resume_unwind(panic);
    }
}

/// 400 random scene files (a panic fails the case and proptest shrinks the
/// file); at least a few of them must be valid throughout and run, or the
/// generator has drifted into testing only the parser. The draw is the same
/// every run, so CI is reproducible; `SPED_FUZZ=random` draws afresh (and
/// `SPED_FUZZ_CASES=N` sets the count) to search further. A file found that
/// way joins [`scenes_the_search_found`].
#[test]
fn random_scene_files_end_in_a_run_or_a_typed_error() {
    on_a_main_thread_stack(random_scenes);
}

fn random_scenes() {
    let cases: u32 = std::env::var("SPED_FUZZ_CASES").ok().and_then(|n| n.parse().ok()).unwrap_or(400);
    let config = Config { cases, failure_persistence: None, ..Config::default() };
    let mut runner = if std::env::var("SPED_FUZZ").is_ok_and(|v| v == "random") {
        TestRunner::new(config)
    } else {
        TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha))
    };
    if let Err(e) = runner.run(&sections(), |text| one_scene(&text)) {
        panic!("{e}");
    }
    let ran = RAN.load(Ordering::Relaxed);
    eprintln!("{ran} of {cases} random scenes ran their 3 steps; {} were valid", CASE.load(Ordering::Relaxed));
    assert!(ran >= cases as usize / 40, "only {ran} of {cases} random scenes ran");
}

/// Scenes the random search found that once failed, kept as fixed cases:
/// a material of shear modulus 1e300 under a fixed step throws particles to
/// 1e300 m, where the cell list's grid size overflowed (a panic in debug
/// builds, a wrapped and wrong grid in release ones).
#[test]
fn scenes_the_search_found() {
    on_a_main_thread_stack(found_scenes);
}

fn found_scenes() {
    let stiff = "dimension = 2\nkernel = \"cubic_spline\"\nintegrator = \"midpoint_rk2\"\n[run]\nend_time = 1e-6\nmax_steps = 3\n\n\
        [sph]\ndensity = \"continuity\"\nviscosity = { alpha = 0e0, beta = 0e0 }\nkernel_correction = \"auto\"\n\n\
        [time_step]\nfixed_dt = 1e-9\n\n[[materials]]\nname = \"rock\"\neos = { model = \"linear\", density = 1e2, bulk_modulus = 1e5 }\n\
        shear_modulus = 1e300\n\n[[materials]]\nname = \"fluid\"\neos = { model = \"linear\", density = 1000.0, bulk_modulus = 2.2e9 }\n\
        shear_modulus = 0.0\n\n[[bodies]]\nmaterial = \"rock\"\n\
        shape = { sphere = { centre = [-5e-1, -5e-1, -8.819612164205126e-2], radius = 2e-1 } }\nspacing = 1e-1\n\
        angular_velocity = [-1e0, -1e0, -1e0]\nhydrostatic = false\nboundary = false\n\n[output]\nformats = [\"vtu\"]\n";
    one_scene(stiff).unwrap();
}
