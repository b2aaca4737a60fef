//! What `sped run` checks before its first step: the memory estimate made
//! before any particle is placed, against what a run really holds.

use std::path::{Path, PathBuf};
use std::process::Command;

fn scaled(name: &str, from: &str, to: &str, dir: &Path) -> PathBuf {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes").join(name);
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{name}: no `{from}`");
    let out = dir.join(name);
    std::fs::write(&out, text.replace(from, to)).unwrap();
    out
}

/// `sped run --check` builds the scene (placing, sorting, the first
/// evaluation with the neighbour lists and the gravity tree: the peak of a
/// run's memory) and reports its peak resident memory; the estimate made
/// from the particle count alone (`sped::core::memory::estimated_bytes`)
/// must lie between that peak and twice it, so that a scene refused for
/// memory would not have fitted, and one accepted does. The scenes are the
/// shipped ones, refined to 2 × 10⁴ – 7 × 10⁴ particles so that the program's
/// own fixed memory does not dominate; one per kind the estimate
/// distinguishes (3D, 3D with a tree, 2D).
#[test]
fn memory_estimate_bounds_peak_memory() {
    if sped::core::memory::peak_bytes().is_none() {
        eprintln!("no /proc/self/status here: the peak cannot be measured");
        return;
    }
    let dir = std::env::temp_dir().join(format!("sped-preflight-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for scene in [
        scaled("rock_bar.toml", "spacing = 0.1", "spacing = 0.025", &dir),
        scaled("planetesimal.toml", "spacing = 10.0e3", "spacing = 3.0e3", &dir),
        scaled("sand_column.toml", "spacing = 0.01", "spacing = 0.001", &dir),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_sped"))
            .args(["run", "--check"])
            .arg(&scene)
            .arg("--output")
            .arg(dir.join("out"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        let number = |key: &str| -> f64 {
            let rest = err.split(key).nth(1).unwrap_or_else(|| panic!("no `{key}` in: {err}"));
            let mut it = rest.split_whitespace();
            let v: f64 = it.next().unwrap().parse().unwrap();
            v * match it.next().unwrap().trim_end_matches([',', ')', ';']) {
                "kB" => 1e3,
                "MB" => 1e6,
                "GB" => 1e9,
                u => panic!("unit {u}"),
            }
        };
        let (peak, estimate) = (number("peak memory "), number("(estimated "));
        eprintln!("{}: peak {peak:.3e} B, estimate {estimate:.3e} B", scene.display());
        assert!(peak <= estimate && estimate <= 2.0 * peak, "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
