//! `sped analyze`: a snapshot (CSV, VTU, HDF5) and a whole series.

use super::*;

/// A small collision (60 particles per body, 100 s after contact) with a
/// snapshot every 100 steps in `formats`, into `run`.
fn collide_with_snapshots(run: &Path, formats: &str) {
    let o = sped()
        .args(["-q", "collide", "--particles", "60", "--settle", "100", "--snapshot-every", "100"])
        .args(["--snapshot-format", formats, "--output"])
        .arg(run)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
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

/// `sped analyze` reads VTU as it reads CSV (the same remnant to the bit),
/// and a whole series (`.pvd`): one time-series line per frame, the last
/// one the last frame's analysis.
#[test]
fn analyze_reads_vtu_and_a_series() {
    let dir = tmp("analyze-series");
    let run = dir.join("run");
    collide_with_snapshots(&run, "vtu,csv");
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
    collide_with_snapshots(&run, "vtu,csv,hdf5");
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

/// The calipers' allowance is the target's median particle, whatever
/// the few expanded debris particles or another body's finer spacing:
/// rock of 2 700 kg/m³ in 1 000 m cubes, 5 of 101 particles expanded a
/// thousandfold (a mean of their volumes would give 3.7 km), and an
/// impactor of 500 m cubes that does not count.
#[test]
fn the_particle_diameter_is_the_targets_median() {
    use sped::prelude::*;
    let mut p: Particles<DamageState> = Particles::new();
    let rho = 2700.0;
    for k in 0..101 {
        let density = if k % 20 == 3 { rho / 1000.0 } else { rho };
        p.push(ParticleInit::new(DVec3::new(k as f64, 0.0, 0.0), rho * 1e9, density, 1.3e3, 0));
    }
    for k in 0..300 {
        p.push(ParticleInit::new(DVec3::new(k as f64, 1.0, 0.0), rho * 1.25e8, rho, 0.65e3, 1));
    }
    let d = sped_cli::analyze::particle_diameter(&p);
    assert!((d / 1000.0 - 1.0).abs() < 1e-12, "{d}");
    // Without a material 0, every particle's median: here the impactor's.
    p.material.iter_mut().for_each(|m| *m = 1);
    assert!((sped_cli::analyze::particle_diameter(&p) / 500.0 - 1.0).abs() < 1e-12);
}
