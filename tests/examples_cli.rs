//! The examples parse their flags with clap: `--help` exits 0 and names
//! the flags, an unknown flag or a bad value exits 2 before any work.

use std::path::PathBuf;
use std::process::Command;

/// The example binary beside this test's own binary: `cargo test` builds
/// every example before it runs a test (a run of this test alone needs
/// `cargo build --examples` first, or it reads stale binaries).
fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().parent().unwrap().join("examples");
    dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX))
}

fn code(name: &str, args: &[&str]) -> (i32, String) {
    let out = Command::new(example(name)).args(args).output().unwrap_or_else(|e| panic!("{name}: {e}"));
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned())
}

#[test]
fn examples_reject_unknown_flags_and_bad_values() {
    // (example, a flag its --help names, a bad value of one of its flags)
    let cases: [(&str, &str, &[&str]); 16] = [
        ("bench", "--particles", &["--particles", "abc"]),
        ("blast_wave", "--side", &["--side", "3"]),
        ("cliff_collapse", "--aspects", &["--aspects", "1,-2"]),
        ("collision_sweep", "--grid", &["--grid", "huge"]),
        ("collision_work_precision", "--signal", &["--cases", "400-5"]),
        ("collision_work_precision", "--gravity-reuse", &["--signal", "shear"]),
        ("evrard_collapse", "--particles", &["--particles", "-3"]),
        ("gravity_accuracy", "--quick", &["--quick=maybe"]),
        ("hydrostatic_sphere", "--always", &["--always=3"]),
        ("oscillating_plate", "--formulation", &["--h", "-1"]),
        ("planetesimal_collision", "--theta", &["--v", "abc"]),
        ("scaling_law", "--integrity", &["--ratios", "0.5,-1"]),
        ("stability", "--quick", &["--quick=3"]),
        ("tensile_bar", "--rates", &["--rates", "1e3,-5"]),
        ("tensile_bar", "--crack-volume", &["--particles", "2"]),
        ("work_precision", "--from-csv", &["--plate=yes"]),
    ];
    for (name, flag, bad) in cases {
        let (c, help) = code(name, &["--help"]);
        assert_eq!(c, 0, "{name} --help");
        assert!(help.contains(flag), "{name} --help does not name {flag}:\n{help}");
        assert_eq!(code(name, &["--partcles", "100"]).0, 2, "{name}: unknown flag accepted");
        assert_eq!(code(name, bad).0, 2, "{name}: {bad:?} accepted");
    }
    // Examples without options still answer --help and refuse any flag
    // instead of running their default.
    for name in ["angle_of_repose", "conservation", "elastic_wave", "kepler_orbit", "rubber_rings"] {
        assert_eq!(code(name, &["--help"]).0, 0, "{name} --help");
        assert_eq!(code(name, &["--quick"]).0, 2, "{name}: unknown flag accepted");
    }
    // An index beyond the grid is an error, not a run of nothing.
    assert_eq!(code("collision_sweep", &["--index", "999"]).0, 2);
}
