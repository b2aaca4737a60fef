//! HDF5 snapshots with an XDMF time-series index (feature `hdf5`).
//!
//! Each frame is one HDF5 file `PREFIX_NNNNN.h5` holding `/position` and
//! `/velocity` (N × 3, f64), one N-vector per scalar field (the names of
//! [`FieldSet`]) and the deviatoric stress as six N-vectors `s_xx … s_yz`,
//! with the simulated time as the root attribute `time`. `PREFIX.xmf`
//! ([`crate::xdmf`]) indexes the frames, so ParaView or VisIt open the run
//! as one animation; it is rewritten atomically after each frame, and each
//! `.h5` is written under a temporary name and renamed. [`read_hdf5`] reads
//! a frame back under the CSV's column names, for `sped analyze`.

use crate::snapshot::{FieldSet, SnapshotTable};
use sped_rheology::RheologyState;
use sped_sph::particles::Particles;
use std::path::Path;

pub use crate::xdmf::{Layout, XdmfFrame, write_xdmf};

/// Write one frame; returns the datasets written (for the XDMF index).
pub fn write_hdf5_fields<S: RheologyState>(
    path: &Path,
    p: &Particles<S>,
    time: f64,
    fields: &FieldSet,
) -> Result<Layout, String> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    // (The rows in the order of the ids, as the other formats'.)
    let sorted = crate::snapshot::id_order(p).map(|order| {
        let mut q = p.clone();
        q.permute(&order);
        q
    });
    let p = sorted.as_ref().unwrap_or(p);
    let layout = write_frame(&tmp, p, time, fields).map_err(|e| format!("{}: {e}", path.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(layout)
}

fn write_frame<S: RheologyState>(path: &Path, p: &Particles<S>, time: f64, fields: &FieldSet) -> hdf5::Result<Layout> {
    let n = p.len();
    let file = hdf5::File::create(path)?;
    file.new_attr::<f64>().create("time")?.write_scalar(&time)?;
    let mut layout = Vec::new();
    let vector = |layout: &mut Layout, name: &str, v: &[sped_math::DVec3]| -> hdf5::Result<()> {
        let flat: Vec<f64> = v.iter().flat_map(|x| [x.x, x.y, x.z]).collect();
        file.new_dataset::<f64>().shape([n, 3]).create(name)?.write_raw(flat.as_slice())?;
        layout.push((name.to_string(), 3));
        Ok(())
    };
    vector(&mut layout, "position", &p.position)?;
    // Every selected field in the store's order: vectors as one n × 3
    // dataset, scalars and tensors as one dataset per component.
    for f in p.snapshot_fields(|name| fields.includes(name)) {
        if let Some(v) = f.vectors {
            vector(&mut layout, f.info.name, v)?;
            continue;
        }
        for (name, col) in f.columns.iter().zip(&f.components) {
            file.new_dataset::<f64>().shape([n]).create(*name)?.write_raw(col.as_slice())?;
            layout.push((name.to_string(), 1));
        }
    }
    file.close()?;
    Ok(layout)
}

/// Read a frame written by [`write_hdf5_fields`]: `x, y, z` from
/// `/position`, each N × 3 dataset as three columns (`vx, vy, vz` for the
/// velocity, `NAME_x …` for the others), each N-vector under its name, and
/// the time from the root attribute. The columns are the CSV's, in the
/// file's (alphabetical) order after `x, y, z`.
pub fn read_hdf5(path: &Path) -> Result<SnapshotTable, String> {
    read_frame(path).map_err(|e| format!("{}: {e} (not an HDF5 snapshot written by sped)", path.display()))
}

fn read_frame(path: &Path) -> hdf5::Result<SnapshotTable> {
    let file = hdf5::File::open(path)?;
    let time = file.attr("time").ok().map(|a| a.read_scalar::<f64>()).transpose()?;
    let position = file.dataset("position")?;
    let n = match position.shape().as_slice() {
        [n, 3] => *n,
        s => return Err(format!("/position has shape {s:?}, not N × 3").into()),
    };
    let mut table = SnapshotTable { time, names: Vec::new(), columns: Vec::new() };
    let push = |table: &mut SnapshotTable, name: &str, parts: Vec<String>, values: Vec<f64>| {
        let k = parts.len();
        if values.len() != n * k {
            return Err(hdf5::Error::from(format!("/{name} has {} values for {n} particles", values.len())));
        }
        for (c, part) in parts.into_iter().enumerate() {
            table.names.push(part);
            table.columns.push(values.iter().skip(c).step_by(k).copied().collect());
        }
        Ok(())
    };
    push(&mut table, "position", ["x", "y", "z"].map(String::from).to_vec(), position.read_raw()?)?;
    for name in file.member_names()? {
        if name == "position" {
            continue;
        }
        let ds = file.dataset(&name)?;
        let parts = match ds.shape().as_slice() {
            [m] if *m == n => vec![name.clone()],
            [m, 3] if *m == n && name == "velocity" => ["vx", "vy", "vz"].map(String::from).to_vec(),
            [m, 3] if *m == n => ["x", "y", "z"].map(|c| format!("{name}_{c}")).to_vec(),
            s => return Err(format!("/{name} has shape {s:?} for {n} particles").into()),
        };
        push(&mut table, &name, parts, ds.read_raw()?)?;
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped_math::DVec3;
    use sped_sph::particles::ParticleInit;

    #[test]
    fn frames_read_back_and_are_indexed() {
        let mut p: Particles<()> = Particles::new();
        for k in 0..4 {
            let mut init = ParticleInit::new(DVec3::new(k as f64, 2.0 * k as f64, 0.5), 1.0, 2.0 + k as f64, 0.5, 0);
            init.velocity = DVec3::new(0.0, -1.0, k as f64);
            p.push(init);
        }
        let dir = std::env::temp_dir().join(format!("sped-h5-{}", std::process::id()));
        let path = dir.join("f_00000.h5");
        let layout = write_hdf5_fields(&path, &p, 1.25, &FieldSet::all()).unwrap();
        let f = hdf5::File::open(&path).unwrap();
        assert_eq!(f.attr("time").unwrap().read_scalar::<f64>().unwrap(), 1.25);
        let x: Vec<f64> = f.dataset("position").unwrap().read_raw().unwrap();
        assert_eq!(&x[..6], &[0.0, 0.0, 0.5, 1.0, 2.0, 0.5]);
        assert_eq!(f.dataset("position").unwrap().shape(), vec![4, 3]);
        let rho: Vec<f64> = f.dataset("density").unwrap().read_raw().unwrap();
        assert_eq!(rho, vec![2.0, 3.0, 4.0, 5.0]);
        let v: Vec<f64> = f.dataset("velocity").unwrap().read_raw().unwrap();
        assert_eq!(v[11], 3.0);
        assert!(layout.iter().any(|(n, c)| n == "s_xy" && *c == 1));
        let frame = XdmfFrame { time: 1.25, file: "f_00000.h5".into(), particles: 4, layout };
        write_xdmf(&dir.join("f.xmf"), &[frame]).unwrap();
        let xmf = std::fs::read_to_string(dir.join("f.xmf")).unwrap();
        assert!(xmf.contains("f_00000.h5:/position") && xmf.contains(r#"Name="density""#));
        assert!(xmf.contains(r#"CollectionType="Temporal""#));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_frame_reads_back_as_its_csv() {
        use crate::snapshot::{Format, SnapshotOptions, write_snapshot};
        let mut p: Particles<()> = Particles::new();
        for k in 0..5 {
            let x = DVec3::new(0.1 * k as f64, (k as f64).sqrt(), -1.0 / (1.0 + k as f64));
            let mut init = ParticleInit::new(x, 0.3 + k as f64, 2700.0 + k as f64, 0.25, k % 2);
            init.velocity = DVec3::new(1.0 / 3.0, -2.0 * k as f64, 0.7);
            p.push(init);
        }
        let dir = std::env::temp_dir().join(format!("sped-h5-read-{}", std::process::id()));
        let opts = SnapshotOptions::default();
        write_snapshot(&dir.join("a.csv"), Format::Csv, &p, 0.125, &opts).unwrap();
        write_hdf5_fields(&dir.join("a.h5"), &p, 0.125, &FieldSet::all()).unwrap();
        let csv = SnapshotTable::read(&dir.join("a.csv")).unwrap();
        let h5 = SnapshotTable::read(&dir.join("a.h5")).unwrap();
        // Every column of the CSV, bit for bit (the CSV writes shortest
        // round-trip decimals), and no other.
        assert_eq!(h5.time, Some(0.125));
        assert_eq!(h5.names[..3], ["x", "y", "z"]);
        let mut names = h5.names.clone();
        let mut expected = csv.names.clone();
        names.sort();
        expected.sort();
        assert_eq!(names, expected);
        for name in &csv.names {
            assert_eq!(h5.column(name), csv.column(name), "{name}");
        }
        std::fs::write(dir.join("b.h5"), "not hdf5").unwrap();
        assert!(SnapshotTable::read(&dir.join("b.h5")).unwrap_err().contains("not an HDF5 snapshot"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
