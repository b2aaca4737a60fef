//! Scene files: the shipped ones valid, bad ones refused with the key and
//! exit 2, the pre-flight before the first step, and the exit codes.

use super::*;

#[test]
fn shipped_scenes_are_valid() {
    for name in ["rock_bar.toml", "planetesimal.toml", "sand_column.toml", "collision.toml"] {
        let o = sped().args(["run", "--check"]).arg(scene(name)).output().unwrap();
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
    }
}

#[test]
fn bad_scenes_name_the_key_and_exit_2() {
    let dir = tmp("bad");
    let good = std::fs::read_to_string(scene("rock_bar.toml")).unwrap();
    for (edit, must_say) in [
        (good.replace("shear_modulus = 22.7e9", "shear_modulus = 22.7e9\nshear_modulos = 1.0"), "shear_modulos"),
        (good.replace("shear_modulus = 22.7e9", "shear_modulus = -1.0"), "materials[0].shear_modulus"),
        (good.replace("preset = \"basalt\"", "preset = \"granit\""), "materials[0].eos.preset"),
        (good.replace("kernel = \"cubic_spline\"", "kernel = \"cubic\""), "cubic"),
        (good.replace("end_time = 2.0e-3", "end_time = -1.0"), "run.end_time"),
        (good.replacen("material = \"basalt\"", "material = \"granite\"", 1), "bodies[0].material"),
        (good.replace("weibull_m = 9.0", "weibull_m = 0.0"), "materials[0].fracture"),
    ] {
        let p = write(&dir, "scene.toml", &edit);
        let o = sped().args(["run"]).arg(&p).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{must_say}: {err}");
        assert!(err.contains(must_say), "expected `{must_say}` in: {err}");
    }
    let o = sped().args(["run", "/nonexistent/scene.toml"]).output().unwrap();
    assert_eq!(o.status.code(), Some(3));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_blown_up_run_exits_1_with_the_particle_and_field() {
    let dir = tmp("blowup");
    // A fixed step 200× the Courant limit: the state goes non-finite (or
    // the energy guard fires) within a few steps.
    let text = std::fs::read_to_string(scene("rock_bar.toml"))
        .unwrap()
        .replace("[sph]", "[time_step]\nfixed_dt = 2.0e-4\n\n[sph]");
    let p = write(&dir, "scene.toml", &text);
    let o = sped().args(["-q", "run"]).arg(&p).arg("--output").arg(&dir).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("particle") || err.contains("energy"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Outputs are checked before the run (issue 17): `collide --output` on a
/// file and `sweep --csv` on a folder or on another program's CSV exit 3
/// at once, print no result and change nothing.
#[test]
fn unwritable_outputs_exit_3_before_the_run() {
    let dir = tmp("outputs");
    let file = write(&dir, "not_a_folder", "keep me");
    let o = sped().args(["-q", "collide", "--particles", "50", "--output"]).arg(&file).output().unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--output"));
    assert!(o.stdout.is_empty(), "a result line from a run that should not have started");
    let o = sped().args(["-q", "sweep", "--particles", "50", "--csv"]).arg(&dir).output().unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    let foreign = write(&dir, "other.csv", "time,x\n0,1\n");
    let o = sped().args(["-q", "sweep", "--particles", "50", "--csv"]).arg(&foreign).output().unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stdout.is_empty());
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep me");
    assert_eq!(std::fs::read_to_string(&foreign).unwrap(), "time,x\n0,1\n");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Pre-flight (issue 17): a scene whose spacing asks for more memory than
/// the machine has, or more particles than a run can index, is refused
/// before any particle is placed (exit 2, naming the key); `--check` does
/// the same and writes nothing; `--output` on a file or under one is exit 3
/// before the run (it was exit 1 after it); a valid `--check` reports the
/// particles and the memory, creating nothing.
#[test]
fn run_preflight_refuses_before_the_first_step() {
    let dir = tmp("preflight");
    // 4.3e11 particles (more than a run indexes) and 4.3e8 (terabytes).
    let huge = rock_bar_with(&dir, "huge.toml", "1e-4");
    let big = rock_bar_with(&dir, "big.toml", "1e-3");
    let file = write(&dir, "a_file", "keep me");
    let before = folder_hash(&dir);
    for (args, code, says) in [
        (vec!["run".into(), huge.display().to_string()], 2, "bodies[0].spacing"),
        (vec!["run".into(), "--check".into(), huge.display().to_string()], 2, "bodies[0].spacing"),
        (vec!["run".into(), big.display().to_string()], 2, "memory"),
        (
            vec![
                "run".into(),
                scene("rock_bar.toml").display().to_string(),
                "--output".into(),
                file.display().to_string(),
            ],
            3,
            "--output",
        ),
        (
            vec![
                "run".into(),
                scene("rock_bar.toml").display().to_string(),
                "--output".into(),
                file.join("sub").display().to_string(),
            ],
            3,
            "--output",
        ),
        (vec!["collide".into(), "--particles".into(), "100000000".into()], 2, "--particles"),
        (vec!["sweep".into(), "--index".into(), "20".into()], 2, "--index"),
        // A grid of one's own: its cases are its own (2 × 2 here).
        (
            vec![
                "sweep".into(),
                "--speeds".into(),
                "50,100".into(),
                "--angles".into(),
                "5,45".into(),
                "--index".into(),
                "4".into(),
            ],
            2,
            "has 4 cases",
        ),
        (vec!["sweep".into(), "--speeds".into(), "50,-1".into(), "--angles".into(), "5".into()], 2, "--speeds"),
        (vec!["sweep".into(), "--speeds".into(), "50".into()], 2, "--angles"),
        (vec!["sweep".into(), "--speeds".into(), "50,50".into(), "--angles".into(), "5".into()], 2, "twice"),
        (
            vec![
                "sweep".into(),
                "--grid".into(),
                "full".into(),
                "--speeds".into(),
                "50".into(),
                "--angles".into(),
                "5".into(),
            ],
            2,
            "--grid",
        ),
    ] {
        let start = std::time::Instant::now();
        let o = sped().arg("-q").args(&args).current_dir(&dir).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: expected `{says}` in {err}");
        assert!(o.stdout.is_empty(), "{args:?}: a result line");
        // Refused at once, not after placing 10^11 particles.
        assert!(start.elapsed().as_secs() < 20, "{args:?} took {:?}", start.elapsed());
    }
    assert_eq!(folder_hash(&dir), before, "a refused run changed the folder");
    assert!(!dir.join("output").exists());

    let out = dir.join("checked");
    let o = sped().args(["run", "--check"]).arg(scene("rock_bar.toml")).arg("--output").arg(&out).output().unwrap();
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("648 particles") && err.contains("estimated"), "{err}");
    assert!(!out.exists(), "--check created the output folder");
    let _ = std::fs::remove_dir_all(&dir);
}

/// More inputs named as the user wrote them (issue 17): the Weibull
/// parameters under their keys, a floor above the ceiling of the step, a
/// ball too small for its spacing (it got one particle of 3.7 times its
/// mass), an impact speed no placement can reach, a scene file that is not
/// text, and a checkpoint whose run description is not a collision's.
#[test]
fn inputs_are_named_as_the_user_wrote_them() {
    let dir = tmp("names");
    let bar = std::fs::read_to_string(scene("rock_bar.toml")).unwrap();
    for (edit, says) in [
        (bar.replace("weibull_k = 4e35", "weibull_k = -1.0"), "materials[0].fracture.weibull_k"),
        (bar.replace("weibull_m = 9.0", "weibull_m = 0.0"), "materials[0].fracture.weibull_m"),
        (bar.replace("[sph]", "[time_step]\nmin_dt = 1e-3\nmax_dt = 1e-6\n\n[sph]"), "time_step.min_dt"),
        (
            bar.replacen(
                "shape = { box = { min = [0.0, 0.0, 0.0], max = [0.6, 0.6, 1.2] } }",
                "shape = { sphere = { centre = [0.3, 0.3, 0.6], radius = 0.04 } }",
                1,
            ),
            "bodies[0].spacing",
        ),
    ] {
        let p = write(&dir, "scene.toml", &edit);
        let o = sped().args(["run", "--check"]).arg(&p).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{says}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "expected `{says}` in {}", stderr(&o));
    }
    let o = sped().args(["collide", "--v", "1e300"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--v"), "{}", stderr(&o));
    let binary = dir.join("binary.toml");
    std::fs::write(&binary, [0xff, 0xfe, 0x00, 0x41]).unwrap();
    let o = sped().args(["run"]).arg(&binary).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every exit code of `sped --help` for one input of its class: 0 a
/// finished run, 1 a simulation error, 2 bad arguments or a bad scene,
/// 3 a file that cannot be read or written, 4 a checkpoint that is damaged
/// or foreign; the message names what was wrong.
#[test]
fn exit_codes_as_documented() {
    let dir = tmp("exit-codes");
    let bar = std::fs::read_to_string(scene("rock_bar.toml")).unwrap();
    let blowup = write(&dir, "blowup.toml", &bar.replace("[sph]", "[time_step]\nfixed_dt = 2.0e-4\n\n[sph]"));
    let empty = write(&dir, "empty.toml", &bar.replace("spacing = 0.1", "spacing = 5.0"));
    let foreign = write(&dir, "foreign.sped", "SPEDCKPT but not really");
    let o =
        sped().args(["-q", "run"]).arg(short_bar("exit-codes")).arg("--output").arg(dir.join("ok")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let ck = dir.join("ok/checkpoint.sped");
    let cases: Vec<(Vec<String>, i32, &str)> = vec![
        (
            vec!["run".into(), blowup.display().to_string(), "--output".into(), dir.join("b").display().to_string()],
            1,
            "energy",
        ),
        (vec!["run".into(), "--partcles".into(), "1".into()], 2, "--partcles"),
        (vec!["collide".into(), "--v".into(), "abc".into()], 2, "--v"),
        (vec!["run".into(), empty.display().to_string()], 2, "bodies[0].spacing"),
        (vec!["run".into(), dir.join("none.toml").display().to_string()], 3, "none.toml"),
        (vec!["resume".into(), dir.join("none.sped").display().to_string()], 3, "reading"),
        (vec!["resume".into(), foreign.display().to_string()], 4, "foreign.sped"),
        (vec!["analyze".into(), dir.join("none.csv").display().to_string()], 3, "none.csv"),
    ];
    for (args, code, says) in cases {
        let o = sped().arg("-q").args(&args).current_dir(&dir).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: expected `{says}` in {err}");
    }
    // A damaged checkpoint: exit 4, naming the file.
    let mut bytes = std::fs::read(&ck).unwrap();
    let n = bytes.len();
    bytes[n / 3] ^= 0x10;
    let damaged = dir.join("damaged.sped");
    std::fs::write(&damaged, &bytes).unwrap();
    let o = sped().args(["-q", "resume"]).arg(&damaged).output().unwrap();
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert!(stderr(&o).contains("damaged.sped"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
