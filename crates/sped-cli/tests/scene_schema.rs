//! The scene file's schema is the models' parameter sets: the family of
//! rheology types follows from the materials, every model is reachable
//! (presets and their overrides included), and the errors name the file's
//! keys.

use sped::prelude::*;
use sped_cli::SceneError;
use sped_cli::family::{MaterialFracture, RheologyFamily};
use sped_cli::scene_file::Scene;

const ROCK_BAR: &str = include_str!("../../../examples/scenes/rock_bar.toml");
const SAND: &str = include_str!("../../../examples/scenes/sand_column.toml");
const ROCK_FRACTURE: &str = "fracture = { model = \"benz_asphaug\", weibull_k = 4e35, weibull_m = 9.0, seed = 7 }";

fn key_of(text: &str) -> String {
    match Scene::parse(text) {
        Err(SceneError::Value { key, .. }) => key,
        other => panic!("expected a value error, got {other:?}"),
    }
}

#[test]
fn the_family_follows_the_materials() {
    assert_eq!(Scene::parse(ROCK_BAR).unwrap().family, RheologyFamily::BenzAsphaug);
    assert_eq!(Scene::parse(SAND).unwrap().family, RheologyFamily::Solid);
    let unbroken = ROCK_BAR.replace(ROCK_FRACTURE, "");
    assert_eq!(Scene::parse(&unbroken).unwrap().family, RheologyFamily::Solid);
    let cracks = ROCK_BAR.replace("\"benz_asphaug\"", "\"crack_volume\"");
    let scene = Scene::parse(&cracks).unwrap();
    assert_eq!(scene.family, RheologyFamily::CrackVolume);
    assert!(matches!(scene.materials[0].rheology.fracture(), MaterialFracture::CrackVolume(..)));
    let water = SAND
        .replace("shear_modulus = 1.2e7\n", "rheology = \"fluid\"\n")
        .replace("strength = { model = \"friction\", coefficient = 0.382 }\n", "");
    assert_eq!(Scene::parse(&water).unwrap().family, RheologyFamily::Fluid);
    // A fluid beside a solid is a solid without shear stiffness.
    let both = format!(
        "{SAND}\n[[materials]]\nname = \"water\"\nrheology = \"fluid\"\n\
         eos = {{ model = \"linear\", density = 1000.0, bulk_modulus = 2.2e9 }}\n"
    );
    let scene = Scene::parse(&both).unwrap();
    assert_eq!(scene.family, RheologyFamily::Solid);
    let m = scene.materials::<AnyEos, Solid<AnyYield, NoFracture>>().unwrap();
    assert_eq!(m[1].rheology.shear_modulus(), 0.0);
    assert!(scene.materials::<AnyEos, Fluid>().is_err());
}

#[test]
fn one_fracture_model_per_scene() {
    let second = format!(
        "{ROCK_BAR}\n[[materials]]\nname = \"other\"\neos = {{ model = \"tillotson\", preset = \"granite\" }}\n\
         shear_modulus = 2e10\nfracture = {{ model = \"crack_volume\", weibull_k = 1e30, weibull_m = 8.0 }}\n"
    );
    let e = Scene::parse(&second).unwrap_err().to_string();
    assert!(e.contains("materials[1].fracture.model") && e.contains("benz_asphaug"), "{e}");
}

#[test]
fn errors_name_the_files_keys() {
    let basalt = "eos = { model = \"tillotson\", preset = \"basalt\" }";
    for (edit, key) in [
        (
            ROCK_BAR.replace(basalt, "eos = { model = \"tillotson\", preset = \"basalt\", a = -1.0 }"),
            "materials[0].eos.a",
        ),
        (
            ROCK_BAR.replace(basalt, "eos = { model = \"tillotson\", preset = \"basalt\", e_cv = 1.0 }"),
            "materials[0].eos.e_cv",
        ),
        (
            ROCK_BAR.replace(basalt, "eos = { model = \"tillotson\", a_modulus = 1e9 }"),
            "materials[0].eos.reference_density",
        ),
        (ROCK_BAR.replace(basalt, "eos = { model = \"tillotson\", preset = \"marble\" }"), "materials[0].eos.preset"),
        (
            ROCK_BAR.replace(basalt, "eos = { model = \"linear\", density = -1.0, bulk_modulus = 1e9 }"),
            "materials[0].eos.density",
        ),
        (ROCK_BAR.replace(basalt, "eos = { model = \"linear\", density = 1.0 }"), "materials[0].eos"),
        (ROCK_BAR.replace("preset = \"sugiura_basalt\"", "preset = \"sugiura\""), "materials[0].strength.preset"),
        (ROCK_BAR.replace("preset = \"sugiura_basalt\"", "cohesion = 1e6"), "materials[0].strength"),
        (ROCK_BAR.replace("weibull_m = 9.0", "weibull_m = -9.0"), "materials[0].fracture.weibull_m"),
        (
            ROCK_BAR
                .replace(ROCK_FRACTURE, "fracture = { model = \"crack_volume\", weibull_k = 0.0, weibull_m = 9.0 }"),
            "materials[0].fracture.weibull_k",
        ),
        (ROCK_BAR.replace("shear_modulus = 22.7e9", "shear_modulus = 0.0"), "materials[0].shear_modulus"),
        (ROCK_BAR.replace("shear_modulus = 22.7e9\n", ""), "materials[0].shear_modulus"),
        (
            ROCK_BAR.replace("shear_modulus = 22.7e9", "rheology = \"fluid\"\nshear_modulus = 22.7e9"),
            "materials[0].shear_modulus",
        ),
        (SAND.replace("shear_modulus = 1.2e7", "rheology = \"fluid\""), "materials[0].strength"),
        (SAND.replace("acceleration = [0.0, -9.81, 0.0]", "acceleration = [0.0, nan, 0.0]"), "gravity.acceleration"),
        (
            SAND.replace(
                "model = \"uniform\"\nacceleration = [0.0, -9.81, 0.0]",
                "model = \"direct\"\nconstant = -1.0",
            ),
            "gravity.constant",
        ),
        (
            SAND.replace("model = \"uniform\"\nacceleration = [0.0, -9.81, 0.0]", "model = \"tree\"\nmax_reuse = 3"),
            "gravity.max_reuse",
        ),
        (SAND.replace("formats = [\"vtu\"]", "formats = [\"vtu\"]\nfields = [\"damage\"]"), "output.fields"),
    ] {
        assert_eq!(key_of(&edit), key, "{edit}");
    }
    let e = Scene::parse(&ROCK_BAR.replace(basalt, "eos = { model = \"tillotson\", preset = \"basalt\", a = -1.0 }"));
    let e = e.unwrap_err().to_string();
    assert!(e.contains("-1") && e.contains("finite and >= 0") && e.contains("Tillotson"), "{e}");
    let e = Scene::parse(&SAND.replace("formats = [\"vtu\"]", "formats = [\"vtu\"]\nfields = [\"damage\"]"));
    assert!(e.unwrap_err().to_string().contains("need a material with fracture"));
}

#[test]
fn presets_and_their_overrides_reach_the_model() {
    let text = ROCK_BAR.replace(
        "eos = { model = \"tillotson\", preset = \"basalt\" }",
        "eos = { model = \"tillotson\", preset = \"basalt\", reference_density = 2800.0 }",
    );
    assert_eq!(Scene::parse(&text).unwrap().materials[0].eos.reference_density(), 2800.0);
    let full = "eos = { model = \"tillotson\", reference_density = 917.0, a_modulus = 9.47e9, b_modulus = 9.47e9, \
                e0 = 10e6, e_iv = 0.773e6, e_cv = 3.04e6, a = 0.3, b = 0.1, alpha = 10.0, beta = 5.0 }";
    let text = ROCK_BAR.replace("eos = { model = \"tillotson\", preset = \"basalt\" }", full);
    let ice = Scene::parse(&text).unwrap().materials[0].eos.clone();
    let preset = AnyEos::Tillotson(Tillotson::ice());
    assert_eq!(format!("{ice:?}"), format!("{preset:?}"));
}

#[test]
fn the_signal_speed_is_the_files() {
    assert_eq!(Scene::parse(ROCK_BAR).unwrap().config.signal_speed, SignalSpeed::Longitudinal);
    let bulk = ROCK_BAR.replace("[sph]\n", "[sph]\nsignal_speed = \"bulk\"\n");
    assert_eq!(Scene::parse(&bulk).unwrap().config.signal_speed, SignalSpeed::Bulk);
    let e = Scene::parse(&ROCK_BAR.replace("[sph]\n", "[sph]\nsignal_speed = \"shear\"\n")).unwrap_err().to_string();
    assert!(e.contains("signal_speed") || e.contains("longitudinal"), "{e}");
}
