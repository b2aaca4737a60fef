//! The rheology type a scene file runs with follows from its materials: a
//! scene without fracture carries no per-particle state, one with fracture
//! the state of its model, and every family builds and runs.

use sped_cli::family::RheologyFamily;
use sped_cli::runner::Existing;
use sped_cli::{RunOptions, RunReport, Scene, run_scene};
use std::path::Path;

fn shipped(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes").join(name);
    std::fs::read_to_string(path).unwrap()
}

const FRACTURE: &str = "fracture = { model = \"benz_asphaug\", weibull_k = 4e35, weibull_m = 9.0, seed = 7 }";

/// Build `text` (`check`) or run it for three steps, writing nothing.
fn run(text: &str, check: bool, name: &str) -> (Scene, RunReport) {
    let text = text.replace("end_time = 2.0e-3", "end_time = 2.0e-3\nmax_steps = 3");
    let scene = Scene::parse(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
    let dir = std::env::temp_dir().join(format!("sped-families-{name}-{}", std::process::id()));
    // An existing folder of its own: the write probe of `--check` goes into
    // it, not into a parent that the tests running beside share.
    std::fs::create_dir_all(&dir).unwrap();
    let opts = RunOptions {
        quiet: true,
        output_dir: Some(dir.clone()),
        existing: Existing::Replace,
        check_only: check,
        ..Default::default()
    };
    let report = run_scene(&scene, &opts, None).unwrap_or_else(|e| panic!("{name}: {e}"));
    let _ = std::fs::remove_dir_all(&dir);
    (scene, report)
}

#[test]
fn a_scene_without_fracture_pays_nothing_for_it() {
    let bar = shipped("rock_bar.toml");
    assert!(bar.contains(FRACTURE));
    let (broken, with) = run(&bar, true, "with");
    let (intact, without) = run(&bar.replace(FRACTURE, ""), true, "without");
    assert_eq!(broken.family, RheologyFamily::BenzAsphaug);
    assert_eq!(intact.family, RheologyFamily::Solid);
    assert_eq!(with.particles, without.particles);
    eprintln!(
        "bytes per particle: {:.1} with fracture, {:.1} without",
        with.bytes_per_particle, without.bytes_per_particle
    );
    // The damage state (24 bytes) and its rate are gone.
    assert!(
        without.bytes_per_particle + 48.0 <= with.bytes_per_particle,
        "{} without, {} with",
        without.bytes_per_particle,
        with.bytes_per_particle
    );
}

#[test]
fn every_family_runs() {
    let bar = shipped("rock_bar.toml");
    let cracks = bar.replace("\"benz_asphaug\"", "\"crack_volume\"");
    let (scene, r) = run(&cracks, false, "cracks");
    assert_eq!(scene.family, RheologyFamily::CrackVolume);
    assert_eq!(r.steps, 3);
    let (_, benz) = run(&bar, true, "benz");
    // The crack-volume state is 40 bytes, Benz & Asphaug's 24.
    let (_, crack) = run(&cracks, true, "cracks-check");
    assert!(crack.bytes_per_particle > benz.bytes_per_particle);

    let water = shipped("sand_column.toml")
        .replace("end_time = 1.0", "end_time = 1.0\nmax_steps = 3")
        .replace("shear_modulus = 1.2e7\n", "rheology = \"fluid\"\n")
        .replace("strength = { model = \"friction\", coefficient = 0.382 }\n", "");
    let (scene, r) = run(&water, false, "water");
    assert_eq!(scene.family, RheologyFamily::Fluid);
    assert_eq!(r.steps, 3);
    let (_, sand) = run(&shipped("sand_column.toml"), true, "sand");
    let (_, fluid) = run(&water, true, "fluid");
    // A fluid carries no state and holds no more than a solid.
    assert!(
        fluid.bytes_per_particle <= sand.bytes_per_particle,
        "{} > {}",
        fluid.bytes_per_particle,
        sand.bytes_per_particle
    );
}
