//! `sped collide` and `sped sweep`: any two bodies, their scene files,
//! refusals before the run, resumes, and sweeps keyed on the bodies.

use super::*;

/// Collision and analysis parameters are checked where they enter, before
/// any work, with the flag's own name (issue 17): a NaN, negative or zero
/// settle time (which removed the end time, or stopped at contact with a
/// "bi-lobe" of two targets), too few particles per body, an angle outside
/// [0, 90), a linking length or target mass that is not positive.
#[test]
fn collision_and_analysis_parameters_exit_2_naming_the_flag() {
    let dir = tmp("params");
    let bad: [&[&str]; 24] = [
        &["collide", "--settle", "NaN"],
        &["collide", "--viscosity-alpha-min", "1.5"],
        &["collide", "--viscosity-alpha-min", "-0.1"],
        &["collide", "--landing-limit", "0"],
        &["collide", "--landing-limit", "50", "--settle", "100"],
        // (Below the default end time, eight free-fall times: 18 850 s.)
        &["collide", "--landing-limit", "1000"],
        &["collide", "--landing-limit", "5e4", "--run-to-end"],
        &["collide", "--courant", "0"],
        &["collide", "--courant", "1.5"],
        &["collide", "--signal-speed", "sound"],
        &["collide", "--gravity-reuse", "-0.1"],
        &["collide", "--opening-angle", "NaN"],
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
    let a = json(&o);
    assert_eq!(a["measured"], j["measured"], "the final snapshot is the state measured");
    // And its axes: the calipers allow one particle diameter for the
    // surface, the run its lattice spacing, the analysis the median
    // particle's volume (the same to the lattice's count and the rock's
    // compression, a few per cent of it); the inertia axes allow nothing.
    let per_body = j["resolution"]["per_body"].as_f64().unwrap();
    let radius = j["bodies"]["target"]["radius_m"].as_f64().unwrap();
    let dx = radius * (4.0 / 3.0 * std::f64::consts::PI / per_body).cbrt();
    for axis in ["a_caliper_m", "b_caliper_m", "c_caliper_m"] {
        let (run, read) = (j[axis].as_f64().unwrap(), a[axis].as_f64().unwrap());
        assert!((run - read).abs() < 0.05 * dx, "{axis}: run {run}, analyze {read}, spacing {dx}");
    }
    for axis in ["a_inertia_m", "b_inertia_m", "c_inertia_m", "short_axis_offset"] {
        let (run, read) = (j[axis].as_f64().unwrap(), a[axis].as_f64().unwrap());
        assert!((run - read).abs() <= 1e-9 * run, "{axis}: run {run}, analyze {read}");
    }
    let energy = std::fs::read_to_string(dir.join("energy_v200_theta15.csv")).unwrap();
    assert!(energy.starts_with("time_s,kinetic_J,") && energy.lines().count() > 2, "{energy}");
    // The budget: the impact's kinetic energy goes, and the viscosity's
    // heat and the friction's work (the deviatoric stress's, yielding
    // takes it) are each a share of the internal energy's rise.
    let b = &j["energy_budget_J"];
    let part = |k: &str| b[k].as_f64().unwrap_or_else(|| panic!("energy_budget_J.{k}: {b}"));
    assert!(part("kinetic_start") > part("kinetic_end"), "{b}");
    for k in ["viscous", "deviatoric"] {
        assert!(part(k) > 0.0 && part(k) < part("internal_change"), "{k}: {b}");
    }
    assert_eq!(j["bodies"]["target"]["integrity"], "intact");
    // The viscosity that ran: the constant α = 1 unless switched.
    assert_eq!(
        (j["solver"]["viscosity_alpha_min"].as_f64(), j["solver"]["viscosity_alpha_max"].as_f64()),
        (Some(1.0), Some(1.0))
    );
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
        "--courant",
        "0.4",
        "--signal-speed",
        "bulk",
        "--gravity-reuse",
        "0.1",
        "--viscosity-alpha-min",
        "0.2",
    ];
    let run_dir = dir.join("flags");
    let o = sped().args(["-q", "collide"]).args(flags).arg("--output").arg(&run_dir).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let line = json(&o);
    assert_eq!(line["bodies"]["impactor"]["material"], "ice");
    assert_eq!(line["bodies"]["target"]["radius_m"], 50e3);
    // The set-up as placed: whole shells near the counts asked for, each
    // body's mass its sphere's, and the mass ratio of those masses.
    let (t, i) = (&line["bodies"]["target"], &line["bodies"]["impactor"]);
    assert_eq!((t["particles_requested"].as_u64(), i["particles_requested"].as_u64()), (Some(60), Some(50)));
    for b in [t, i] {
        let (asked, placed) = (b["particles_requested"].as_f64().unwrap(), b["particles"].as_f64().unwrap());
        assert!((placed / asked - 1.0).abs() < 0.2, "{b}");
        let radius = b["radius_m"].as_f64().unwrap();
        assert!((b["radius_of_mass_m"].as_f64().unwrap() / radius - 1.0).abs() < 1e-9, "{b}");
    }
    let ratio = i["mass_kg"].as_f64().unwrap() / t["mass_kg"].as_f64().unwrap();
    assert!((line["setup"]["mass_ratio"].as_f64().unwrap() / ratio - 1.0).abs() < 1e-12, "{line}");
    let q = line["setup"]["q_r_over_q_star_rd"]["c_star_5"].as_f64().unwrap();
    assert!(q > 0.0 && q.is_finite(), "{line}");
    // The solver's settings: the flags', the rest the defaults.
    let solver = &line["solver"];
    assert_eq!((solver["courant"].as_f64(), solver["signal_speed"].as_str()), (Some(0.4), Some("bulk")), "{line}");
    assert_eq!((solver["gravity_reuse"].as_f64(), solver["opening_angle"].as_f64()), (Some(0.1), Some(0.4)));
    assert_eq!(
        (solver["viscosity_alpha_min"].as_f64(), solver["viscosity_alpha_max"].as_f64()),
        (Some(0.2), Some(1.0))
    );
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
    assert!(text.contains("[solver]") && text.contains("signal_speed = \"bulk\""), "{text}");
    assert!(text.contains("viscosity_alpha_min = 0.2"), "{text}");
    let o = sped().args(["-q", "run"]).arg(&file).arg("--output").arg(dir.join("file")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let from_file = json(&o);
    for key in
        ["measured", "steps", "energy_error", "b_caliper_m", "solver", "gravity_evaluations", "neighbour_rebuilds"]
    {
        assert_eq!(from_file[key], line[key], "{key}");
    }
    // The lists are built at the start and rebuilt at most once per step.
    let rebuilds = line["neighbour_rebuilds"].as_u64().unwrap();
    assert!((1..=steps + 1).contains(&rebuilds), "{rebuilds} rebuilds in {steps} steps");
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
    // Resumed after contact, the sitting took no step of the intact
    // bodies: the summary says so (it printed "NaN" before).
    let text = stderr(&o);
    assert!(resumed["step_ratio"].is_null(), "resumed before contact: {text}");
    assert!(text.contains("not seen") && !text.contains("NaN"), "{text}");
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
        // The result is measured against the target: the larger body.
        (
            vec!["--target-radius", "25000", "--impactor-radius", "50000"],
            "--impactor-radius: 50000 m makes the impactor",
        ),
        // Refused for memory, naming what the user typed.
        (vec!["--spacing", "100"], "--spacing 100 ("),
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
    // A radius typed in km runs, after a warning that names the key.
    let p = write(&dir, "km.toml", &good.replace("radius = 50e3", "radius = 50.0"));
    let o = sped().args(["-q", "run", "--check"]).arg(&p).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("collision.target.radius: 50 m, under 1 km"), "{}", stderr(&o));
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
    // It ends with its JSON line, naming the maps (SVG and PNG of each).
    let line = json(&o);
    assert_eq!((line["case"].as_str(), line["quantity"].as_str()), (Some("sweep_report"), Some("cases drawn")));
    assert!(line["maps"].as_array().is_some_and(|m| m.len() >= 4), "{line}");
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
    let mut run = sped();
    run.args(&args).arg(&killed);
    kill_after_first_checkpoint(run, &ck);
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

/// SIGTERM, as a batch system sends at the end of a job's time, stops a
/// collision at the end of a step: exit 143, a checkpoint there, a message
/// naming `sped resume`, and the histories written up to it as the run
/// went (the straight run's first lines). Resumed, it ends as the straight
/// run: the same result, and its histories line for line, no line twice.
#[test]
fn a_terminated_collision_checkpoints_and_resumes_to_the_straight_run() {
    let dir = tmp("collide-sigterm");
    let args = ["-q", "collide", "--particles", "60", "--v", "300", "--theta", "30", "--settle", "2000"];
    let args = [&args[..], &["--remnant-every", "10", "--output"]].concat();
    let o = sped().args(&args).arg(dir.join("straight")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let straight = json(&o);
    assert!(!dir.join("straight/checkpoint.sped").exists(), "a finished run keeps no checkpoint it was not asked for");
    assert!(stderr(&o).contains("remnant_history_v300_theta30.csv"), "it names the files it wrote: {}", stderr(&o));
    let read = |d: &str, what: &str| std::fs::read_to_string(dir.join(d).join(format!("{what}_v300_theta30.csv")));
    let signalled = dir.join("signalled");
    // Three remnant samples on disk while it runs, then the signal.
    let mut run = sped();
    run.args(&args).arg(&signalled);
    let samples = || read("signalled", "remnant_history").map_or(0, |t| t.lines().count());
    let out = signal_when(run, || samples() >= 4, "-TERM");
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(143), "{err}");
    let ck = signalled.join("checkpoint.sped");
    assert!(err.contains("SIGTERM") && err.contains(&format!("sped resume {}", ck.display())), "{err}");
    let ck_step = sped::prelude::Checkpoint::read(&ck).unwrap().header.step;
    // What the killed run left: the straight run's lines up to its stop.
    let (full_remnant, full_energy) =
        (read("straight", "remnant_history").unwrap(), read("straight", "energy").unwrap());
    let left = read("signalled", "remnant_history").unwrap();
    assert!(left.lines().count() >= 4 && full_remnant.starts_with(&left), "{left}");
    let left = read("signalled", "energy").unwrap();
    // (Its last line is the sample at the step it stopped in.)
    let before_stop: String = left.lines().take(left.lines().count() - 1).map(|l| format!("{l}\n")).collect();
    assert!(full_energy.starts_with(&before_stop), "{left}");
    let o = sped().args(["-q", "resume"]).arg(&ck).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let resumed = json(&o);
    for key in ["measured", "steps", "stop", "settle_time_s", "outcome", "class", "b_inertia_m"] {
        assert_eq!(resumed[key], straight[key], "{key} (resumed from step {ck_step})");
    }
    assert_eq!(read("signalled", "remnant_history").unwrap(), full_remnant);
    assert_eq!(read("signalled", "energy").unwrap(), full_energy);
    let _ = std::fs::remove_dir_all(&dir);
}
