//! The rheology type a scene file runs with follows from its materials: a
//! scene without fracture carries no per-particle state, one with fracture
//! the state of its model, and every family builds and runs.

use sped::core::SnapshotTable;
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

const POROSITY: &str = "porosity = { initial_distention = 1.25, elastic_pressure = 1e6, solid_pressure = 1e8 }";

/// The rock bar as a porous bar (20 % porosity) squeezed by its two
/// pistons, which stay solid basalt.
fn porous_bar() -> String {
    shipped("rock_bar.toml")
        .replace(FRACTURE, &format!("{FRACTURE}\n\n[[materials]]\nname = \"porous\"\n{}", porous_material()))
        .replacen("material = \"basalt\"", "material = \"porous\"", 1)
        .replace("velocity = [0.0, 0.0, -10.0]", "velocity = [0.0, 0.0, 10.0]")
        .replace(
            "velocity = [0.0, 0.0, 10.0]\nboundary = true\n\n[output]",
            "velocity = [0.0, 0.0, -10.0]\nboundary = true\n\n[output]",
        )
}

fn porous_material() -> String {
    format!(
        "eos = {{ model = \"tillotson\", preset = \"basalt\" }}\nshear_modulus = 22.7e9\n\
         strength = {{ model = \"collins\", preset = \"sugiura_basalt\" }}\n{FRACTURE}\n{POROSITY}\n"
    )
}

#[test]
fn porous_materials_run_from_a_scene_file() {
    // Squeezed for 40 steps (≈ 0.2 ms): the pores next to the pistons crush,
    // the solid pistons keep none; the state reaches the snapshots. (The
    // pistons do work on the bar: no energy guard.)
    let text = porous_bar()
        .replace("end_time = 2.0e-3", "end_time = 2.0e-3\nmax_steps = 40\nenergy_guard = 1e3")
        .replace("every = 2.0e-4", "every = 1.0e-4")
        .replace("formats = [\"vtu\", \"csv\"]", "formats = [\"csv\"]");
    let scene = Scene::parse(&text).unwrap_or_else(|e| panic!("{e}"));
    assert!(scene.porous);
    assert_eq!(scene.family, RheologyFamily::BenzAsphaug);
    let dir = std::env::temp_dir().join(format!("sped-families-porous-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let opts =
        RunOptions { quiet: true, output_dir: Some(dir.clone()), existing: Existing::Replace, ..Default::default() };
    let report = run_scene(&scene, &opts, None).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(report.steps, 40);
    let mut frames: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv") && p.to_string_lossy().contains("snapshot_"))
        .collect();
    frames.sort();
    let last = SnapshotTable::read_csv(frames.last().expect("a snapshot")).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let (compaction, material) = (last.column("compaction").unwrap(), last.column("material").unwrap());
    assert!(last.time.is_some_and(|t| t > 0.0), "the last frame is after the start ({:?})", last.time);
    // Compaction is a fraction; the solid material (index 0: the pistons)
    // has no pores to crush.
    assert!(compaction.iter().all(|&c| (0.0..=1.0).contains(&c)));
    let crushed = compaction.iter().zip(material).filter(|&(&c, &m)| m == 1.0 && c > 0.0).count();
    assert!(crushed > 0, "no pore crushed next to the pistons");
    assert!(compaction.iter().zip(material).all(|(&c, &m)| m == 1.0 || c == 0.0), "a solid particle compacted");
    // Pores and damage both: the state pairs the two.
    assert!(last.column("damage").is_some());
}

#[test]
fn porosity_is_checked_where_it_is_read() {
    let err = |text: &str| Scene::parse(text).err().map(|e| e.to_string()).unwrap_or_default();
    // Constructor checks under the file's key.
    let e = err(&porous_bar().replace("solid_pressure = 1e8", "solid_pressure = 1e5"));
    assert!(e.contains("materials[1].porosity") && e.contains("solid_pressure"), "{e}");
    let e = err(&porous_bar().replace("elastic_pressure = 1e6, ", ""));
    assert!(e.contains("elastic_pressure"), "{e}");
    // No family for pores with crack volumes; a fluid has no pores.
    let e = err(&porous_bar().replace("\"benz_asphaug\"", "\"crack_volume\""));
    assert!(e.contains("materials[1].porosity") && e.contains("crack_volume"), "{e}");
    // The compaction column exists only with pores.
    let bar = shipped("rock_bar.toml")
        .replace("formats = [\"vtu\", \"csv\"]", "formats = [\"csv\"]\nfields = [\"compaction\"]");
    let e = err(&bar);
    assert!(e.contains("output.fields") && e.contains("porosity"), "{e}");
    assert!(
        Scene::parse(
            &porous_bar()
                .replace("formats = [\"vtu\", \"csv\"]", "formats = [\"csv\"]\nfields = [\"compaction\", \"damage\"]")
        )
        .is_ok()
    );
}
