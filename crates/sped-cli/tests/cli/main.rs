//! The `sped` command end to end, one binary: scene files and exit codes,
//! runs and restarts, collisions and sweeps, analysis (a module each); the
//! helpers they share are here.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod analyze;
mod collide;
mod runs;
mod scenes;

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

/// Start `cmd` (a run that writes checkpoints to `ck`) and kill it with
/// SIGKILL just after its first checkpoint. True when it had finished
/// before the kill (the resume then starts from its last checkpoint; said
/// on stderr, the test still holds).
/// Run `cmd`, send it `signal` (`-INT`, `-TERM`) once `ready()` holds
/// (within two minutes), and return what it printed and its status.
fn signal_when(mut cmd: Command, ready: impl Fn() -> bool, signal: &str) -> Output {
    let child = cmd.stdout(std::process::Stdio::null()).stderr(std::process::Stdio::piped()).spawn().unwrap();
    let start = std::time::Instant::now();
    while !ready() {
        assert!(start.elapsed().as_secs() < 120, "not ready to be signalled within 120 s");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    assert!(Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap().success());
    child.wait_with_output().unwrap()
}

fn kill_after_first_checkpoint(mut cmd: Command, ck: &Path) -> bool {
    let mut child = cmd.stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).spawn().unwrap();
    let start = std::time::Instant::now();
    while !ck.exists() {
        assert!(start.elapsed().as_secs() < 60, "no checkpoint written");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    std::thread::sleep(std::time::Duration::from_millis(20));
    child.kill().unwrap();
    let finished = child.wait().unwrap().success();
    if finished {
        eprintln!("note: the run finished before the kill; the resume started from its last checkpoint");
    }
    finished
}
