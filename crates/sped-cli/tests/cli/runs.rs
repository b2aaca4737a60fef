//! Runs and their outputs: a run killed with SIGKILL resumes to the same
//! state, nothing is overwritten silently, late failures keep the result,
//! a batch log shows progress.

use super::*;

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
    let mut run = sped();
    run.args(["-q", "run"]).arg(&bar).arg("--output").arg(&dir).args(["--checkpoint-every", "40"]);
    kill_after_first_checkpoint(run, &ck);
    let o = sped().args(["-q", "resume"]).arg(&ck).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let resumed = json(&o);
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

/// Ctrl-C (SIGINT) stops a scene run at the end of a step with exit 130,
/// its checkpoint written there though none was asked for, and the command
/// to resume it; resumed, it ends in the straight run's state. A run that
/// finishes without asking for checkpoints keeps none.
#[test]
fn an_interrupted_run_resumes_to_the_same_state() {
    // (The shipped bar asks for checkpoints: this one does not; it runs
    // to half the end time, ≈ 10 s unoptimised, long enough to be signalled
    // after its first frame.)
    let text = std::fs::read_to_string(scene("rock_bar.toml")).unwrap();
    assert!(text.contains("checkpoint_every_steps = 200\n") && text.contains("end_time = 2.0e-3\n"));
    let text = text.replace("checkpoint_every_steps = 200\n", "").replace("end_time = 2.0e-3\n", "end_time = 1.0e-3\n");
    let bar = write(&tmp("sigint-scene"), "bar.toml", &text);
    let straight_dir = tmp("sigint-straight");
    let o = sped().args(["-q", "run"]).arg(&bar).arg("--output").arg(&straight_dir).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let straight = json(&o);
    assert!(straight["checkpoint"].is_null() && !straight_dir.join("checkpoint.sped").exists());
    let dir = tmp("sigint");
    // Signalled after its first frame.
    let mut run = sped();
    run.args(["-q", "run"]).arg(&bar).arg("--output").arg(&dir);
    let out = signal_when(run, || dir.join("snapshot_00001.vtu").exists(), "-INT");
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(130), "{err}");
    let ck = dir.join("checkpoint.sped");
    assert!(err.contains("SIGINT") && err.contains(&format!("sped resume {}", ck.display())), "{err}");
    let o = sped().args(["-q", "resume"]).arg(&ck).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let resumed = json(&o);
    assert_eq!(resumed["state_digest"], straight["state_digest"]);
    assert_eq!(resumed["steps"], straight["steps"]);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&straight_dir);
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
