//! `sped analyze`: the largest remnant of a CSV snapshot.

use crate::error::CliError;
use serde_json::json;
use sped::analysis::{ShapeRules, caliper_axes, classify, find_clumps, inertia_axes, merge_bound};
use sped::collision::largest_remnant;
use sped::core::SnapshotTable;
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
    let t = SnapshotTable::read_csv(path).map_err(CliError::Io)?;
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
    p.validate()?;
    let target = o.target_mass.unwrap_or_else(|| {
        let m0: f64 = (0..n).filter(|&i| p.material[i] == 0).map(|i| p.mass[i]).sum();
        if m0 > 0.0 { m0 } else { p.total_mass() }
    });
    let (members, m_lr) = largest_remnant(&p, o.linking, o.gravitational_constant);
    let pos: Vec<DVec3> = members.iter().map(|&i| p.position[i]).collect();
    let mass: Vec<f64> = members.iter().map(|&i| p.mass[i]).collect();
    let m_body: f64 = mass.iter().sum();
    let com = pos.iter().zip(&mass).map(|(x, m)| *x * *m).sum::<DVec3>() / m_body;
    let rel: Vec<DVec3> = pos.iter().map(|x| *x - com).collect();
    // Particle diameter from its volume, for the calipers' surface allowance.
    let volume: f64 = members.iter().map(|&i| p.mass[i] / p.density[i]).sum::<f64>() / members.len() as f64;
    let dx = volume.cbrt();
    let calipers = caliper_axes(&rel, dx);
    let inertia = inertia_axes(&rel, &mass);
    let fraction = m_lr / target;
    let class = classify(&rel, &mass, &calipers, fraction, &ShapeRules::default());
    let mut written = serde_json::Value::Null;
    if let Some(dir) = &o.write {
        let hbar = p.smoothing_length.iter().sum::<f64>() / n as f64;
        let clumps = find_clumps(&p.position, &p.velocity, &p.mass, o.linking * hbar);
        let merged = merge_bound(clumps, o.gravitational_constant);
        let mut clump = vec![f64::NAN; n];
        for (k, c) in merged.iter().enumerate() {
            for &i in &c.members {
                clump[i] = k as f64;
            }
        }
        let mut body = vec![0.0; n];
        for &i in &members {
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
    Ok(json!({
        "case": "analyze", "resolution": {"particles": n, "remnant_particles": members.len()},
        "measured": fraction, "reference": null, "rel_err": null, "quantity": "M_lr / M_target",
        "wall_s": 0.0, "steps": 0, "time": t.time, "snapshot": path.display().to_string(),
        "body_fraction": m_body / target, "class": class.name(),
        "a_caliper_m": calipers.a, "b_caliper_m": calipers.b, "c_caliper_m": calipers.c,
        "a_inertia_m": inertia.a, "b_inertia_m": inertia.b, "c_inertia_m": inertia.c,
        "clumps_written": written,
    }))
}
