//! The `sped` command end to end: scene files, exit codes, and a run
//! killed with SIGKILL and resumed from its checkpoint.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sped() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sped"))
}

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes").join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sped-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(o: &Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&o.stdout);
    let line =
        text.lines().last().unwrap_or_else(|| panic!("no output; stderr: {}", String::from_utf8_lossy(&o.stderr)));
    serde_json::from_str(line).unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The shipped rock bar made cheap for the tests of the command's
/// behaviour (outputs, restarts, exit codes), where the physics is not
/// what is checked: a 0.4 × 0.4 m cross-section (288 particles, not 1152)
/// to 6e-4 s (four snapshots, ≈ 130 steps). The command is compiled
/// unoptimised in a test build, where the full bar took 5–10 s a run.
fn short_bar(test: &str) -> PathBuf {
    let text = std::fs::read_to_string(scene("rock_bar.toml"))
        .unwrap()
        .replace("end_time = 2.0e-3", "end_time = 6.0e-4")
        .replace("max = [0.6, 0.6,", "max = [0.4, 0.4,");
    write(&tmp(&format!("{test}-scene")), "short_bar.toml", &text)
}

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

#[test]
fn killed_run_resumes_to_the_same_state() {
    let bar = short_bar("killed");
    let straight_dir = tmp("straight");
    let o = sped().args(["-q", "run"]).arg(&bar).arg("--output").arg(&straight_dir).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let straight = json(&o);

    // The same run, killed after its first checkpoints, then resumed.
    let dir = tmp("killed");
    let ck = dir.join("checkpoint.sped");
    let mut child = sped()
        .args(["-q", "run"])
        .arg(&bar)
        .arg("--output")
        .arg(&dir)
        .args(["--checkpoint-every", "40"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while !ck.exists() {
        assert!(start.elapsed().as_secs() < 60, "no checkpoint written");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    std::thread::sleep(std::time::Duration::from_millis(30));
    child.kill().unwrap();
    let killed = child.wait().unwrap();
    let o = sped().args(["-q", "resume"]).arg(&ck).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let resumed = json(&o);
    if killed.success() {
        eprintln!("note: the run finished before the kill; the resume started from its last checkpoint");
    }
    assert_eq!(resumed["state_digest"], straight["state_digest"]);
    assert_eq!(resumed["steps"], straight["steps"]);
    // The ParaView series goes on without gaps or repeats.
    let pvd = std::fs::read_to_string(dir.join("snapshot.pvd")).unwrap();
    let times: Vec<f64> = pvd
        .lines()
        .filter_map(|l| l.split("timestep=\"").nth(1))
        .map(|t| t.split('"').next().unwrap().parse().unwrap())
        .collect();
    let straight_pvd = std::fs::read_to_string(straight_dir.join("snapshot.pvd")).unwrap();
    assert_eq!(times.len(), straight_pvd.matches("<DataSet").count(), "{pvd}");
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");

    // A damaged checkpoint is refused with exit code 4.
    let mut bytes = std::fs::read(&ck).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 1;
    std::fs::write(&ck, &bytes).unwrap();
    let o = sped().args(["-q", "resume"]).arg(&ck).output().unwrap();
    assert_eq!(o.status.code(), Some(4), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&straight_dir);
}

#[test]
fn analyze_measures_a_snapshot() {
    let dir = tmp("analyze");
    // Its first snapshot is all it reads: the full bar for one step.
    let text = std::fs::read_to_string(scene("rock_bar.toml"))
        .unwrap()
        .replace("end_time = 2.0e-3", "end_time = 2.0e-3\nmax_steps = 1");
    let bar = write(&tmp("analyze-scene"), "bar.toml", &text);
    let o = sped().args(["-q", "run"]).arg(&bar).arg("--output").arg(&dir).output().unwrap();
    assert!(o.status.success());
    let o = sped().arg("analyze").arg(dir.join("snapshot_00000.csv")).arg("--write").arg(&dir).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j = json(&o);
    // At t = 0 the bar and its two clamps touch: one box of particle
    // centres 0.5 × 0.5 × 1.7 m. Fujiwara's c is its least width, 0.5, a the
    // largest width perpendicular to c (the diagonal of the 0.5 × 1.7
    // face, 1.772) and b the width across that (0.5·1.7·2/1.772 = 0.959),
    // each plus one particle diameter (0.1 m). The calipers search 4000
    // directions and refine: to 1e-3 relative here.
    let a = j["a_caliper_m"].as_f64().unwrap();
    let b = j["b_caliper_m"].as_f64().unwrap();
    let c = j["c_caliper_m"].as_f64().unwrap();
    let diag = (0.5f64.powi(2) + 1.7f64.powi(2)).sqrt();
    assert!((a - (diag + 0.1)).abs() < 2e-3, "{j}");
    assert!((b - (2.0 * 0.5 * 1.7 / diag + 0.1)).abs() < 2e-3, "{j}");
    assert!((c - 0.6).abs() < 2e-3, "{j}");
    assert_eq!(j["class"], "elongated");
    // The clump ids written back: one touching body at t = 0, all clump 0.
    let clumps = std::fs::read_to_string(dir.join("snapshot_00000_clumps.csv")).unwrap();
    let header: Vec<&str> = clumps.lines().next().unwrap().split(',').collect();
    let k = header.iter().position(|c| *c == "clump").unwrap();
    // (Written as integers: a count.)
    assert!(clumps.lines().skip(1).all(|l| l.split(',').nth(k).unwrap() == "0"));
    assert!(dir.join("snapshot_00000_clumps.vtu").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Collision and analysis parameters are checked where they enter, before
/// any work, with the flag's own name (issue 17): a NaN, negative or zero
/// settle time (which removed the end time, or stopped at contact with a
/// "bi-lobe" of two targets), too few particles per body, an angle outside
/// [0, 90), a linking length or target mass that is not positive.
#[test]
fn collision_and_analysis_parameters_exit_2_naming_the_flag() {
    let dir = tmp("params");
    let bad: [&[&str]; 13] = [
        &["collide", "--settle", "NaN"],
        &["collide", "--settle", "-1"],
        &["collide", "--settle", "0"],
        &["collide", "--particles", "0"],
        &["collide", "--particles", "2"],
        &["collide", "--v", "-200"],
        &["collide", "--theta", "90"],
        &["collide", "--theta", "nan"],
        &["sweep", "--particles", "10"],
        &["analyze", "x.csv", "--linking", "0"],
        &["analyze", "x.csv", "--linking", "-1"],
        &["analyze", "x.csv", "--linking", "NaN"],
        &["analyze", "x.csv", "--target-mass", "0"],
    ];
    for args in bad {
        let o = sped().args(args).current_dir(&dir).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        let flag = args.iter().find(|a| a.starts_with("--")).unwrap();
        assert!(err.contains(flag), "{args:?} does not name {flag}: {err}");
    }
    // Nothing was written.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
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

/// A hash of every file under `dir` (names and contents): equal before and
/// after, nothing there changed.
fn folder_hash(dir: &Path) -> u64 {
    use std::hash::{Hash, Hasher};
    fn walk(d: &Path, base: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        let Ok(entries) = std::fs::read_dir(d) else { return };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, base, out);
            } else {
                out.push((p.strip_prefix(base).unwrap().display().to_string(), std::fs::read(&p).unwrap()));
            }
        }
    }
    let mut files = Vec::new();
    walk(dir, dir, &mut files);
    files.sort();
    let mut h = std::collections::hash_map::DefaultHasher::new();
    files.hash(&mut h);
    h.finish()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The rock bar scene with a given spacing for its bar, as `dir/name`.
fn rock_bar_with(dir: &Path, name: &str, spacing: &str) -> PathBuf {
    let text = std::fs::read_to_string(scene("rock_bar.toml")).unwrap();
    write(dir, name, &text.replacen("spacing = 0.1", &format!("spacing = {spacing}"), 1))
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

/// No silent overwrite (issue 17): a second run into a folder with a run's
/// output is refused (exit 3, the folder named, nothing changed);
/// `--output-new` writes into `DIR-2` and leaves `DIR` as it was; `--force`
/// replaces the earlier run's files (a stale frame beyond the new series is
/// gone) and keeps the user's own.
#[test]
fn runs_never_overwrite_a_run_silently() {
    let dir = tmp("overwrite");
    let out = dir.join("bar");
    let bar = short_bar("overwrite");
    let run =
        |extra: &[&str]| sped().args(["-q", "run"]).arg(&bar).arg("--output").arg(&out).args(extra).output().unwrap();
    let first = run(&[]);
    assert!(first.status.success(), "{}", stderr(&first));
    write(&out, "notes.txt", "mine");
    write(&out, "snapshot_00099.vtu", "a stale frame");
    let before = folder_hash(&out);

    let o = run(&[]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains(&out.display().to_string()) && stderr(&o).contains("--force"), "{}", stderr(&o));
    assert!(o.stdout.is_empty());
    assert_eq!(folder_hash(&out), before);

    let o = run(&["--output-new"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let fresh = dir.join("bar-2");
    assert_eq!(json(&o)["output"], fresh.display().to_string());
    assert!(fresh.join("snapshot.pvd").exists());
    assert_eq!(folder_hash(&out), before);

    let o = run(&["--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join("snapshot_00099.vtu").exists(), "a stale frame stayed beside the new series");
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    assert_eq!(json(&o)["state_digest"], json(&first)["state_digest"]);

    // The collision: its picture of the same case is not overwritten either.
    let c = dir.join("collide");
    std::fs::create_dir_all(&c).unwrap();
    write(&c, "remnant_v200_theta15.svg", "an earlier picture");
    let before = folder_hash(&c);
    let o = sped().args(["-q", "collide", "--particles", "50", "--settle", "1", "--output"]).arg(&c).output().unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert_eq!(folder_hash(&c), before);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `sped resume` writes where the run wrote (the checkpoint's folder),
/// whatever folder it is started from; `--output` redirects it, and a
/// redirect into another run's folder is refused like any run (issue 17).
#[test]
fn resume_writes_where_the_run_wrote() {
    let dir = tmp("resume-where");
    let run = dir.join("run");
    let o = sped()
        .args(["-q", "run"])
        .arg(short_bar("resume-where"))
        .args(["--output", "run", "--checkpoint-every", "100"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let elsewhere = tmp("resume-cwd");
    let o = sped().args(["-q", "resume"]).arg(run.join("checkpoint.sped")).current_dir(&elsewhere).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&o)["output"], run.display().to_string());
    assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0, "the resume wrote into the folder it ran from");

    let moved = dir.join("moved");
    let o =
        sped().args(["-q", "resume"]).arg(run.join("checkpoint.sped")).arg("--output").arg(&moved).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(moved.join("checkpoint.sped").exists());
    let before = folder_hash(&run);
    let o =
        sped().args(["-q", "resume"]).arg(moved.join("checkpoint.sped")).arg("--output").arg(&run).output().unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert_eq!(folder_hash(&run), before);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&elsewhere);
}

/// Drawing never costs the result (issue 17): without a font
/// (`SPED_FONT=none`) `sped collide` warns before the run, prints its JSON
/// line and exits 0, and draws nothing.
#[test]
fn collide_without_a_font_keeps_its_result() {
    let dir = tmp("nofont");
    let o = sped()
        .args(["-q", "collide", "--particles", "50", "--settle", "1", "--output"])
        .arg(&dir)
        .env("SPED_FONT", "none")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.find("no TrueType font").unwrap() < err.find("M_lr/M_target").unwrap(), "warned after the run: {err}");
    let j = json(&o);
    assert_eq!(j["case"], "planetesimal_collision");
    // Nothing drawn; the data are written all the same: the energy history
    // and the final state, which `sped analyze` reads again.
    let mut files: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    files.sort();
    assert_eq!(
        files,
        [
            "energy_v200_theta15.csv",
            "final_v200_theta15.csv",
            "final_v200_theta15.json",
            "remnant_history_v200_theta15.csv"
        ],
        "{err}"
    );
    let o = sped().args(["-q", "analyze"]).arg(dir.join("final_v200_theta15.csv")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&o)["measured"], j["measured"], "the final snapshot is the state measured");
    let energy = std::fs::read_to_string(dir.join("energy_v200_theta15.csv")).unwrap();
    assert!(energy.starts_with("time_s,kinetic_J,") && energy.lines().count() > 2, "{energy}");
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

/// Run `cmd`, killing it after `secs`: a command that hangs fails the test
/// instead of stalling it.
fn within(mut cmd: Command, secs: u64) -> Output {
    let mut child = cmd.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed().as_secs() > secs {
            child.kill().unwrap();
            panic!("{cmd:?} did not finish within {secs} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// Outputs that fail late keep the result (issue 17): a stdout that takes
/// nothing (`/dev/full`) is exit 3 with the result line in the message, not
/// a panic; `sweep --report` on a CSV with no case (empty, header only,
/// another program's) is refused at once (it spun forever); `analyze
/// --write` does not replace an earlier analysis without `--force`.
#[test]
fn late_failures_keep_the_result_and_nothing_is_replaced() {
    let dir = tmp("late");
    if let Ok(full) = std::fs::File::create("/dev/full") {
        let o = sped()
            .args(["-q", "run"])
            .arg(short_bar("late"))
            .arg("--output")
            .arg(dir.join("full"))
            .stdout(full)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        assert!(stderr(&o).contains("\"case\":\"run\""), "the result is lost: {}", stderr(&o));
    }
    for (name, text) in [("empty.csv", ""), ("header.csv", sped::collision::sweep::HEADER), ("other.csv", "hi\n")] {
        let csv = write(&dir, name, text);
        let mut cmd = sped();
        cmd.args(["-q", "sweep", "--report", "--csv"]).arg(&csv);
        let o = within(cmd, 20);
        assert!(matches!(o.status.code(), Some(2..=4)), "{name}: {:?} {}", o.status, stderr(&o));
        assert!(stderr(&o).contains(name), "{name}: {}", stderr(&o));
    }
    let run = dir.join("run");
    assert!(sped().args(["-q", "run"]).arg(short_bar("late")).arg("--output").arg(&run).status().unwrap().success());
    let snapshot = run.join("snapshot_00003.csv");
    let out = dir.join("clumps");
    let analyze =
        |extra: &[&str]| sped().arg("analyze").arg(&snapshot).arg("--write").arg(&out).args(extra).output().unwrap();
    assert!(analyze(&["--linking", "1.5"]).status.success());
    let before = folder_hash(&out);
    let o = analyze(&["--linking", "3"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(folder_hash(&out), before);
    let earlier = out.join("snapshot_00003_clumps.csv");
    std::fs::write(&earlier, "an earlier analysis").unwrap();
    assert!(analyze(&["--linking", "3", "--force"]).status.success());
    assert_ne!(std::fs::read_to_string(&earlier).unwrap(), "an earlier analysis");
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

/// A batch job's log (stderr not a terminal): a line at the first
/// observation, one per interval, and a closing one, each with the
/// simulated time, the step, dt and its criterion, and the ETA.
#[test]
fn a_batch_log_shows_progress() {
    let dir = tmp("batch");
    let text = std::fs::read_to_string(short_bar("batch"))
        .unwrap()
        .replace("end_time = 6.0e-4", "end_time = 2.0e-3\nmax_steps = 120")
        .replace("formats = [\"vtu\", \"csv\"]", "formats = [\"csv\"]");
    let p = write(&dir, "scene.toml", &text);
    // Every observation a line (interval 0), stderr a pipe.
    let o = sped()
        .env("SPED_PROGRESS_SECONDS", "0")
        .env_remove("SPED_QUIET")
        .arg("run")
        .arg(&p)
        .arg("--output")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("sped run: ")).collect();
    // Observed every 50 steps: steps 50 and 100 (and the first), then the end.
    assert!(lines.len() >= 3, "{err}");
    for l in &lines[..lines.len() - 1] {
        assert!(l.contains(" step ") && l.contains(" dt=") && l.contains(" eta ") && l.contains(" s ("), "{l}");
    }
    let last = lines.last().unwrap();
    assert!(last.contains("done") && last.contains("step 120"), "{last}");
    // With a long interval a run logs its first and last lines only.
    let o = sped()
        .env("SPED_PROGRESS_SECONDS", "1e6")
        .env_remove("SPED_QUIET")
        .arg("run")
        .arg(&p)
        .arg("--output")
        .arg(dir.join("out2"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().filter(|l| l.starts_with("sped run: ")).count(), 2, "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Any two bodies (issue 18): unequal radii, rocks and resolutions, a
/// spinning impactor, snapshots and the remnant's time series while it
/// runs; the flags written as a collision scene file that `sped run` runs
/// to the same result, and a checkpoint of it that resumes to that result.
#[test]
fn collide_any_two_bodies_with_snapshots_and_a_scene_file() {
    let dir = tmp("bodies");
    let flags = [
        "--particles",
        "60",
        "--impactor-radius",
        "25e3",
        "--impactor-particles",
        "50",
        "--impactor-material",
        "ice",
        "--impactor-spin-period",
        "8",
        "--impactor-spin-axis",
        "1,0,1",
        "--v",
        "300",
        "--impact-parameter",
        "0.5",
        "--settle",
        "200",
        "--snapshot-every",
        "40",
        "--snapshot-format",
        "vtu,csv",
        "--remnant-every",
        "40",
    ];
    let run_dir = dir.join("flags");
    let o = sped().args(["-q", "collide"]).args(flags).arg("--output").arg(&run_dir).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let line = json(&o);
    assert_eq!(line["bodies"]["impactor"]["material"], "ice");
    assert_eq!(line["bodies"]["impactor"]["particles"], 50);
    assert_eq!(line["bodies"]["target"]["radius_m"], 50e3);
    // b = 0.5 is θ = 30° (asin rounded to 1e-10°, so that file names read 30).
    assert_eq!(line["theta"].as_f64().unwrap(), 30.0, "{line}");
    // The impactor spins with an 8 h period about (1, 0, 1)/√2.
    let w = line["bodies"]["impactor"]["spin_rad_s"].as_array().unwrap();
    let w: Vec<f64> = w.iter().map(|x| x.as_f64().unwrap()).collect();
    let rate = 2.0 * std::f64::consts::PI / (8.0 * 3600.0);
    assert!((w[0] - rate / 2f64.sqrt()).abs() < 1e-15 && w[1] == 0.0 && (w[2] - w[0]).abs() < 1e-18, "{w:?}");
    // Snapshots: a ParaView series and CSVs, one frame at the start.
    let pvd = std::fs::read_to_string(run_dir.join("snapshot.pvd")).unwrap();
    let frames = pvd.matches("<DataSet").count();
    let steps = line["steps"].as_u64().unwrap();
    assert!(frames as u64 >= steps / 40, "{frames} frames for {steps} steps");
    assert!(run_dir.join("snapshot_00000.csv").exists() && run_dir.join("snapshot_00000.vtu").exists());
    // The remnant's time series: a sample every 40 steps and the end.
    let text = std::fs::read_to_string(run_dir.join("remnant_history_v300_theta30.csv")).unwrap();
    let mut rows = text.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let names = ["time_s", "mass_fraction", "body_fraction", "second_fraction", "satellite_fraction", "outcome"];
    assert_eq!(header[..6], names);
    // The JSON line names the outcome, as the last sample does.
    assert_eq!(rows.clone().last().unwrap().split(',').nth(5), line["outcome"].as_str(), "{line}");
    let rows: Vec<Vec<&str>> = rows.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() as u64 >= steps / 40, "{} samples for {steps} steps", rows.len());
    let last = rows.last().unwrap();
    // The last sample is the result (to 1 ulp: serde_json's default float
    // parser may round the last digit; the text agrees exactly).
    let (sample, measured) = (last[1].parse::<f64>().unwrap(), line["measured"].as_f64().unwrap());
    assert!((sample - measured).abs() <= 2.0 * f64::EPSILON * measured, "{sample} against {measured}");
    // The same collision as a scene file: written, refused a second time
    // without --force, and run by `sped run` to the same result.
    let file = dir.join("collision.toml");
    let o = sped().args(["collide"]).args(flags).arg("--write-scene").arg(&file).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let o = sped().args(["collide"]).args(flags).arg("--write-scene").arg(&file).output().unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.contains("[collision.impactor]") && text.contains("material = \"ice\""), "{text}");
    let o = sped().args(["-q", "run"]).arg(&file).arg("--output").arg(dir.join("file")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let from_file = json(&o);
    for key in ["measured", "steps", "energy_error", "b_caliper_m"] {
        assert_eq!(from_file[key], line[key], "{key}");
    }
    // Checkpointed, and resumed from its last checkpoint: the same end.
    let ck_dir = dir.join("ck");
    let o = sped()
        .args(["-q", "run"])
        .arg(&file)
        .args(["--checkpoint-every", "100", "--output"])
        .arg(&ck_dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let o = sped().args(["-q", "resume"]).arg(ck_dir.join("checkpoint.sped")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let resumed = json(&o);
    assert_eq!(resumed["measured"], line["measured"]);
    assert_eq!(resumed["steps"], line["steps"]);
}

/// Bodies that do not fit the regime are refused before anything is built,
/// with exit 2 and a message that says why.
#[test]
fn collide_refuses_bodies_outside_the_regime() {
    let dir = tmp("regime");
    for (args, must_say) in [
        (vec!["--target-material", "marble"], "marble"),
        // Head-on at 20 m/s two 50 km basalt bodies are bound with an
        // apocentre inside the starting separation.
        (vec!["--v", "20", "--theta", "0"], "bound"),
        (vec!["--impactor-particles", "10"], "--impactor-particles"),
        // Basalt's breakup period is 2.0 h.
        (vec!["--target-spin-period", "1.5"], "breakup"),
        (vec!["--theta", "10", "--impact-parameter", "0.2"], "--impact-parameter"),
        (vec!["--impact-parameter", "1"], "--impact-parameter"),
        (vec!["--target-spin-axis", "0,0,0", "--target-spin-period", "5"], "--target-spin-axis"),
        // A small impactor at the target's spacing has too few particles.
        (vec!["--particles", "60", "--impactor-radius", "10e3"], "--impactor-particles"),
        (vec!["--snapshot-format", "png"], "--snapshot-format"),
    ] {
        let o = sped().args(["-q", "collide"]).args(&args).arg("--output").arg(dir.join("x")).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(must_say), "{args:?}: expected `{must_say}` in {err}");
        assert!(!dir.join("x").exists(), "{args:?}: wrote before refusing");
    }
    // A scene file: unknown keys and contradictions name the key.
    let good = "[collision]\nspeed = 200.0\nangle = 15.0\n[collision.target]\nradius = 50e3\nparticles = 100\n\
                [collision.impactor]\nradius = 50e3\n";
    for (edit, must_say) in [
        (good.replace("angle = 15.0", "angle = 15.0\nimpact_parameter = 0.3"), "not both"),
        (good.replace("particles = 100", "particles = 100\nparticle = 3"), "particle"),
        (good.replace("radius = 50e3\nparticles", "radius = -5.0\nparticles"), "collision.target.radius"),
        (good.replacen("radius = 50e3\n", "radius = 50e3\nmaterial = \"granit\"\n", 2), "granit"),
        (format!("{good}[output]\nsnapshot_every = 0\n"), "output.snapshot_every"),
    ] {
        let p = write(&dir, "c.toml", &edit);
        let o = sped().args(["-q", "run"]).arg(&p).arg("--output").arg(dir.join("y")).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{must_say}: {err}");
        assert!(err.contains(must_say), "expected `{must_say}` in {err}");
    }
    let p = write(&dir, "c.toml", good);
    let o = sped().args(["-q", "run", "--check"]).arg(&p).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `sped analyze` reads VTU as it reads CSV (the same remnant to the bit),
/// and a whole series (`.pvd`): one time-series line per frame, the last
/// one the last frame's analysis.
#[test]
fn analyze_reads_vtu_and_a_series() {
    let dir = tmp("analyze-series");
    let run = dir.join("run");
    let o = sped()
        .args(["-q", "collide", "--particles", "60", "--settle", "100", "--snapshot-every", "100"])
        .args(["--snapshot-format", "vtu,csv", "--output"])
        .arg(&run)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let analyse = |file: &str| {
        let o = sped().args(["-q", "analyze"]).arg(run.join(file)).output().unwrap();
        assert!(o.status.success(), "{file}: {}", stderr(&o));
        json(&o)
    };
    let (csv, vtu) = (analyse("snapshot_00003.csv"), analyse("snapshot_00003.vtu"));
    for key in ["measured", "body_fraction", "a_caliper_m", "c_inertia_m", "clumps", "class", "time"] {
        assert_eq!(csv[key], vtu[key], "{key}");
    }
    let series = analyse("snapshot.pvd");
    let frames = series["frames"].as_u64().unwrap();
    let history = std::fs::read_to_string(run.join("snapshot_remnant_history.csv")).unwrap();
    assert_eq!(history.lines().count() as u64, frames + 1, "{history}");
    let pvd = std::fs::read_to_string(run.join("snapshot.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count() as u64, frames);
    let last = pvd.lines().rfind(|l| l.contains("<DataSet")).unwrap();
    let file = last.split("file=\"").nth(1).unwrap().split('"').next().unwrap();
    assert_eq!(series["measured"], analyse(file)["measured"]);
    // Not replaced without --force.
    let o = sped().args(["-q", "analyze"]).arg(run.join("snapshot.pvd")).output().unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    // An HDF5 snapshot in a build without HDF5 says so.
    #[cfg(not(feature = "hdf5"))]
    {
        let h5 = write(&dir, "a.h5", "");
        let o = sped().args(["-q", "analyze"]).arg(&h5).output().unwrap();
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        assert!(stderr(&o).contains("`hdf5` feature"), "{}", stderr(&o));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `sped analyze` on HDF5 (feature `hdf5`): a frame measures as its CSV
/// does, and the XDMF series gives the PVD series' remnant history, byte
/// for byte.
#[cfg(feature = "hdf5")]
#[test]
fn analyze_reads_hdf5_and_an_xdmf_series() {
    let dir = tmp("analyze-hdf5");
    let run = dir.join("run");
    let o = sped()
        .args(["-q", "collide", "--particles", "60", "--settle", "100", "--snapshot-every", "100"])
        .args(["--snapshot-format", "vtu,csv,hdf5", "--output"])
        .arg(&run)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let analyse = |file: &Path, write: &Path| {
        let o = sped().args(["-q", "analyze"]).arg(file).arg("--write").arg(write).output().unwrap();
        assert!(o.status.success(), "{}: {}", file.display(), stderr(&o));
        json(&o)
    };
    let csv = analyse(&run.join("snapshot_00003.csv"), &dir.join("csv"));
    let h5 = analyse(&run.join("snapshot_00003.h5"), &dir.join("h5"));
    for key in ["measured", "body_fraction", "a_caliper_m", "b_caliper_m", "c_inertia_m", "clumps", "class", "time"] {
        assert_eq!(csv[key], h5[key], "{key}");
    }
    let pvd = analyse(&run.join("snapshot.pvd"), &dir.join("pvd"));
    let xmf = analyse(&run.join("snapshot.xmf"), &dir.join("xmf"));
    assert_eq!(pvd["frames"], xmf["frames"]);
    assert!(xmf["frames"].as_u64().unwrap() >= 4, "{xmf}");
    let history = |sub: &str| std::fs::read_to_string(dir.join(sub).join("snapshot_remnant_history.csv")).unwrap();
    assert_eq!(history("pvd"), history("xmf"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A sweep of any two bodies (issue 18): `sweep --scene FILE` runs the
/// file's bodies over the grid, keyed on them, so the seed's bodies at the
/// same resolution into the same CSV are other cases, and a second sitting
/// skips what is done; the report draws one pair of maps per key.
#[test]
fn a_sweep_of_a_scene_files_bodies_is_keyed_on_them() {
    let dir = tmp("sweep-scene");
    let scene = write(
        &dir,
        "pair.toml",
        "[collision]\nspeed = 300.0\nangle = 30.0\nsettle = 100.0\n\
         [collision.target]\nradius = 50e3\nparticles = 60\n\
         [collision.impactor]\nradius = 30e3\nmaterial = \"ice\"\nparticles = 50\nspin_period_h = 10.0\n",
    );
    let csv = dir.join("sweep.csv");
    let sweep = |extra: &[&str]| {
        let mut cmd = sped();
        cmd.args(["-q", "sweep", "--speeds", "300", "--angles", "30,45", "--csv"]).arg(&csv).args(extra);
        let o = cmd.output().unwrap();
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        json(&o)
    };
    let s = scene.display().to_string();
    let first = sweep(&["--scene", &s, "--index", "1"]);
    assert_eq!(first["measured"], 1);
    assert_eq!(first["bodies"]["impactor"].as_str().unwrap().split(' ').next(), Some("ice"));
    assert_eq!(sweep(&["--scene", &s])["measured"], 1, "the done case ran again");
    assert_eq!(sweep(&["--scene", &s])["measured"], 0);
    // The seed's bodies at the target's resolution: other cases.
    let seed = sweep(&["--particles", "60"]);
    assert_eq!(seed["measured"], 2);
    assert_ne!(seed["bodies"]["scene"], first["bodies"]["scene"]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4, "{text}");
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let ice = rows.iter().filter(|r| r[col("impactor")].starts_with("ice R=30000.0 N=")).count();
    assert_eq!(ice, 2, "{text}");
    assert!(rows.iter().all(|r| r[col("target")] == "basalt R=50000.0 N=60"), "{text}");
    // --scene and --particles are one or the other.
    let o = sped().args(["-q", "sweep", "--scene", &s, "--particles", "60"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // Two keys, two pairs of maps.
    let o = sped().args(["-q", "sweep", "--report", "--csv"]).arg(&csv).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    for key in [&first, &seed].map(|j| j["bodies"]["scene"].as_str().unwrap().to_string()) {
        assert!(dir.join(format!("mass_fraction_{key}.svg")).exists(), "{key}");
        assert!(dir.join(format!("shape_class_{key}.svg")).exists(), "{key}");
    }
    // A sweep from before the bodies were in the key (the one in docs/)
    // still draws, and takes no new case.
    let old = dir.join("old/sweep.csv");
    std::fs::create_dir_all(old.parent().unwrap()).unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/figures/collision_sweep_1000_issue19.csv"),
        &old,
    )
    .unwrap();
    let o = sped().args(["-q", "sweep", "--report", "--csv"]).arg(&old).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("old/mass_fraction.svg").exists() && dir.join("old/shape_class.png").exists());
    let before = std::fs::read_to_string(&old).unwrap();
    let o = sped().args(["-q", "sweep", "--particles", "60", "--csv"]).arg(&old).output().unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("another --csv"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&old).unwrap(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The shipped self-gravitating planetesimal writes the fields
/// `sped analyze` needs: its first snapshot, after one step, analyses as
/// one spinning body holding all the mass.
#[test]
fn the_shipped_planetesimal_snapshots_analyse() {
    let dir = tmp("planetesimal");
    let text = std::fs::read_to_string(scene("planetesimal.toml")).unwrap().replace("[run]", "[run]\nmax_steps = 1");
    let p = write(&dir, "p.toml", &text);
    let o = sped().args(["-q", "run"]).arg(&p).arg("--output").arg(dir.join("out")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let frame = std::fs::read_dir(dir.join("out"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("snapshot_00000.")))
        .expect("a first snapshot");
    let o = sped().args(["-q", "analyze"]).arg(&frame).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let j = json(&o);
    // (The same masses summed in another order: to round-off.)
    assert!((j["measured"].as_f64().unwrap() - 1.0).abs() < 1e-12, "{j}");
    // Its 10 h spin (ω = 1.745e-4 rad/s), read back from the snapshot.
    let period = j["spin_period_h"].as_f64().unwrap();
    assert!((period - 2.0 * std::f64::consts::PI / 1.745e-4 / 3600.0).abs() < 1e-3 * period, "{j}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A collision killed mid-run and resumed (issue 16): its checkpoint
/// carries the remnant's time series, so the resumed run's series is the
/// straight run's, sample for sample, and the settle rule, which reads it,
/// sees what the straight run saw; the result is the same.
#[test]
fn a_killed_collision_resumes_with_its_remnant_history() {
    let dir = tmp("collide-killed");
    let args = ["-q", "collide", "--particles", "60", "--v", "300", "--theta", "30", "--settle", "2000"];
    let args = [&args[..], &["--remnant-every", "10", "--checkpoint-every", "30", "--output"]].concat();
    let o = sped().args(&args).arg(dir.join("straight")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let straight = json(&o);
    let killed = dir.join("killed");
    let ck = killed.join("checkpoint.sped");
    let mut child = sped()
        .args(&args)
        .arg(&killed)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while !ck.exists() {
        assert!(start.elapsed().as_secs() < 60, "no checkpoint written");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    std::thread::sleep(std::time::Duration::from_millis(20));
    child.kill().unwrap();
    if child.wait().unwrap().success() {
        eprintln!("note: the run finished before the kill; the resume started from its last checkpoint");
    }
    let o = sped().args(["-q", "resume"]).arg(&ck).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let resumed = json(&o);
    for key in ["measured", "steps", "stop", "settle_time_s", "outcome", "class", "b_inertia_m"] {
        assert_eq!(resumed[key], straight[key], "{key}");
    }
    let history = |d: &str| std::fs::read_to_string(dir.join(d).join("remnant_history_v300_theta30.csv")).unwrap();
    assert_eq!(history("killed"), history("straight"));
    let _ = std::fs::remove_dir_all(&dir);
}
