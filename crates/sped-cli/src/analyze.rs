//! `sped analyze`: the largest remnant of a snapshot (CSV, VTU, or HDF5
//! with the feature `hdf5`), or of every frame of a series (`.pvd`, or an
//! HDF5 series' `.xmf`) as its time series.

use crate::error::CliError;
use serde_json::json;
use sped::analysis::{find_clumps, merge_bound};
use sped::collision::{RemnantSample, measure_remnant, remnant_csv};
use sped::core::SnapshotTable;
use sped::core::snapshot::xml_attr;
use sped::core::snapshot::{Format, SnapshotOptions, write_snapshot};
use sped::prelude::*;
use std::path::Path;

/// Options of the analysis.
#[derive(Clone, Debug)]
pub struct AnalyzeOptions {
    /// Friends-of-friends linking length over the mean smoothing length.
    pub linking: f64,
    /// Target mass (default: the mass of material 0, or all of it without
    /// a material column).
    pub target_mass: Option<f64>,
    /// Gravitational constant for the boundness test.
    pub gravitational_constant: f64,
    /// Write the snapshot again here (CSV and VTU) with a `clump` column
    /// (0 for the largest remnant with its bound clumps, then by mass) and
    /// a `remnant_body` column (1 for the connected body measured).
    pub write: Option<std::path::PathBuf>,
    /// Replace files an earlier `--write` left (else they are refused).
    pub force: bool,
}

impl Default for AnalyzeOptions {
    fn default() -> Self {
        Self {
            linking: 1.5,
            target_mass: None,
            gravitational_constant: GRAVITATIONAL_CONSTANT,
            write: None,
            force: false,
        }
    }
}

/// Find the largest remnant of the snapshot at `path`, measure it and
/// classify it; the result as the JSON summary line.
pub fn analyze(path: &Path, o: &AnalyzeOptions) -> Result<serde_json::Value, CliError> {
    if is_series(path) {
        return analyze_series(path, o);
    }
    // Where `--write` goes, checked before the analysis: a folder that can
    // be written, and no earlier output replaced without `--force`.
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "snapshot".into());
    let targets = o
        .write
        .as_ref()
        .map(|dir| (dir.clone(), dir.join(format!("{stem}_clumps.csv")), dir.join(format!("{stem}_clumps.vtu"))));
    if let Some((dir, csv, vtu)) = &targets {
        if dir.exists() && !dir.is_dir() {
            return Err(CliError::Io(format!("--write {}: is a file, not a folder", dir.display())));
        }
        if !o.force
            && let Some(f) = [csv, &sped::core::snapshot::metadata_path(csv), vtu].into_iter().find(|f| f.exists())
        {
            return Err(CliError::Io(format!(
                "--write {}: {} exists (an earlier analysis); nothing was changed. Use --force to replace it",
                dir.display(),
                f.display()
            )));
        }
        crate::runner::writable_dir(dir, "--write", true)?;
    }
    let t = SnapshotTable::read(path).map_err(CliError::Io)?;
    let p = particles_of(&t, path)?;
    let n = p.len();
    let target = o.target_mass.unwrap_or_else(|| target_mass_of(&p));
    let dx = particle_diameter(&p);
    let (sample, body) =
        measure_remnant(&p, t.time.unwrap_or(f64::NAN), o.linking, o.gravitational_constant, target, dx);
    let members = &body.members;
    let mut written = serde_json::Value::Null;
    if let Some(dir) = &o.write {
        let hbar = p.smoothing_length.iter().sum::<f64>() / n as f64;
        let clumps = find_clumps(&p.position, &p.velocity, &p.mass, o.linking * hbar);
        let mut merged = merge_bound(clumps, o.gravitational_constant);
        // (By mass, as the census orders them: 0 is the largest remnant.)
        merged.sort_by(|a, b| b.mass.total_cmp(&a.mass));
        let mut clump = vec![f64::NAN; n];
        for (k, c) in merged.iter().enumerate() {
            for &i in &c.members {
                clump[i] = k as f64;
            }
        }
        let mut body = vec![0.0; n];
        for &i in members {
            body[i] = 1.0;
        }
        let extra: [(&str, &[f64]); 2] = [("clump", &clump), ("remnant_body", &body)];
        let all = sped::core::FieldSet::all();
        let (_, csv, vtu) = targets.clone().unwrap_or_default();
        let options = SnapshotOptions { fields: Some(&all), extra: &extra };
        // (A snapshot whose sidecar is gone has no time: `null` in the
        // analysis's sidecar, 0 in its VTU.)
        let time = t.time.unwrap_or(f64::NAN);
        write_snapshot(&csv, Format::Csv, &p, time, &options)
            .and_then(|_| write_snapshot(&vtu, Format::Vtu, &p, t.time.unwrap_or(0.0), &options))
            .map_err(|e| CliError::Io(format!("{}: {e}", dir.display())))?;
        let meta = sped::core::snapshot::metadata_path(&csv);
        written = json!([csv.display().to_string(), meta.display().to_string(), vtu.display().to_string()]);
    }
    let mut line = sample_json(&sample, n, members.len());
    line["time"] = json!(t.time);
    line["snapshot"] = path.display().to_string().into();
    line["clumps_written"] = written;
    Ok(line)
}

/// The JSON line of one measured remnant.
fn sample_json(s: &RemnantSample, particles: usize, remnant_particles: usize) -> serde_json::Value {
    json!({
        "case": "analyze", "resolution": {"particles": particles, "remnant_particles": remnant_particles},
        "measured": s.mass_fraction, "reference": null, "rel_err": null, "quantity": "M_lr / M_target",
        "wall_s": 0.0, "steps": 0, "time": s.time,
        "body_fraction": s.body_fraction, "second_fraction": s.second_fraction,
        "satellite_fraction": s.satellite_fraction, "class": s.class.name(),
        "short_axis_offset": s.short_axis_offset,
        "outcome": s.outcome.name(), "clumps": s.clumps,
        "a_caliper_m": s.calipers.a, "b_caliper_m": s.calipers.b, "c_caliper_m": s.calipers.c,
        "a_inertia_m": s.inertia.a, "b_inertia_m": s.inertia.b, "c_inertia_m": s.inertia.c,
        "spin_period_h": if s.spin_period.is_finite() { json!(s.spin_period / 3600.0) } else { json!(null) },
    })
}

/// The particles of a snapshot table (positions, velocities, masses,
/// densities, smoothing lengths and materials: what the analysis reads).
fn particles_of(t: &SnapshotTable, path: &Path) -> Result<Particles<DamageState>, CliError> {
    let col = |name: &str| {
        t.column(name).ok_or_else(|| {
            CliError::Usage(format!(
                "{}: no `{name}` column (the analysis needs x, y, z, vx, vy, vz, mass, density and \
                 smoothing_length; write snapshots with those fields)",
                path.display()
            ))
        })
    };
    let (x, y, z) = (col("x")?, col("y")?, col("z")?);
    let (vx, vy, vz) = (col("vx")?, col("vy")?, col("vz")?);
    let (m, rho, h) = (col("mass")?, col("density")?, col("smoothing_length")?);
    let material = t.column("material");
    let n = t.len();
    if n == 0 {
        return Err(CliError::Usage(format!("{}: no particles", path.display())));
    }
    let mut p: Particles<DamageState> = Particles::new();
    for i in 0..n {
        let mut init = ParticleInit::new(DVec3::new(x[i], y[i], z[i]), m[i], rho[i], h[i], 0);
        init.velocity = DVec3::new(vx[i], vy[i], vz[i]);
        init.material = material.map_or(0, |c| c[i] as u32);
        p.push(init);
    }
    p.validate().map_err(|e| CliError::Usage(format!("{}: {e}", path.display())))?;
    Ok(p)
}

/// The mass of material 0 (the target), or of all particles without one.
fn target_mass_of(p: &Particles<DamageState>) -> f64 {
    let m0: f64 = (0..p.len()).filter(|&i| p.material[i] == 0).map(|i| p.mass[i]).sum();
    if m0 > 0.0 { m0 } else { p.total_mass() }
}

/// A particle's diameter (the calipers' surface allowance): the cube root
/// of the median volume `m/ρ` of the target's particles (material 0; all
/// of them where it has none). The collision allows its initial spacing,
/// `(m/ρ0)^(1/3)` of its lattice; in a late state the median particle is
/// still rock near `ρ0`, while a mean is drawn up by the few expanded
/// debris particles (at the end of 350 m/s, 45° at 16 000 per body the
/// mean gave 7.9 km against the run's 3.2, and every caliper 4.7 km wider
/// than the run's own).
// Public for the CLI's tests (the library's own tests are those).
#[doc(hidden)]
pub fn particle_diameter(p: &Particles<DamageState>) -> f64 {
    let volume = |i: usize| p.mass[i] / p.density[i];
    let ok = |v: &f64| v.is_finite() && *v > 0.0;
    let mut volumes: Vec<f64> = (0..p.len()).filter(|&i| p.material[i] == 0).map(volume).filter(ok).collect();
    if volumes.is_empty() {
        volumes = (0..p.len()).map(volume).filter(ok).collect();
    }
    if volumes.is_empty() {
        return 0.0;
    }
    let mid = volumes.len() / 2;
    let (_, median, _) = volumes.select_nth_unstable_by(mid, f64::total_cmp);
    median.cbrt()
}

/// A series index: ParaView's `.pvd` or an HDF5 series' XDMF (`.xmf`,
/// `.xdmf`).
fn is_series(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| ["pvd", "xmf", "xdmf"].iter().any(|s| e.eq_ignore_ascii_case(s)))
}

/// The frames of a series (`.pvd` or `.xmf`): (time, path), in its order.
fn series_frames(index: &Path) -> Result<Vec<(f64, std::path::PathBuf)>, CliError> {
    if !index.extension().is_some_and(|e| e.eq_ignore_ascii_case("pvd")) {
        return sped::core::xdmf::xdmf_frames(index)
            .map_err(|e| if index.exists() { CliError::Usage(e) } else { CliError::Io(e) });
    }
    let pvd = index;
    let text = std::fs::read_to_string(pvd).map_err(|e| CliError::Io(format!("{}: {e}", pvd.display())))?;
    let dir = pvd.parent().unwrap_or(Path::new("."));
    let mut frames = Vec::new();
    for line in text.lines() {
        let (Some(t), Some(file)) = (xml_attr(line, "timestep"), xml_attr(line, "file")) else { continue };
        let t = t
            .parse::<f64>()
            .map_err(|_| CliError::Usage(format!("{}: timestep `{t}` is not a number", pvd.display())))?;
        frames.push((t, dir.join(file)));
    }
    if frames.is_empty() {
        return Err(CliError::Usage(format!("{}: no frames (not a ParaView series written by sped)", pvd.display())));
    }
    Ok(frames)
}

/// `sped analyze SERIES.pvd` (or `SERIES.xmf`): the largest remnant of
/// every frame, written
/// as its time series (`STEM_remnant_history.csv`, the columns of a
/// collision's `remnant_history_*.csv`) into `--write DIR` or beside the
/// series; the JSON line is the last frame's, with the frame count and the
/// file.
pub fn analyze_series(pvd: &Path, o: &AnalyzeOptions) -> Result<serde_json::Value, CliError> {
    let frames = series_frames(pvd)?;
    let stem = pvd.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "series".into());
    let dir = o.write.clone().unwrap_or_else(|| pvd.parent().unwrap_or(Path::new(".")).to_path_buf());
    let out = dir.join(format!("{stem}_remnant_history.csv"));
    if out.exists() && !o.force {
        return Err(CliError::Io(format!(
            "{}: exists (an earlier analysis); nothing was changed. Use --force to replace it",
            out.display()
        )));
    }
    crate::runner::writable_dir(&dir, "--write", true)?;
    let mut samples = Vec::with_capacity(frames.len());
    let mut target = o.target_mass;
    let mut last = serde_json::Value::Null;
    for (time, file) in &frames {
        let t = SnapshotTable::read(file).map_err(CliError::Io)?;
        let p = particles_of(&t, file)?;
        let target = *target.get_or_insert_with(|| target_mass_of(&p));
        let (sample, body) =
            measure_remnant(&p, *time, o.linking, o.gravitational_constant, target, particle_diameter(&p));
        last = sample_json(&sample, p.len(), body.members.len());
        samples.push(sample);
    }
    sped::plot::write_text(&out, &remnant_csv(&samples))
        .map_err(|e| CliError::Io(format!("{}: {e}", out.display())))?;
    last["case"] = "analyze_series".into();
    last["series"] = pvd.display().to_string().into();
    last["frames"] = frames.len().into();
    last["history"] = out.display().to_string().into();
    Ok(last)
}
