//! HDF5 snapshots with an XDMF time-series index (feature `hdf5`).
//!
//! Each frame is one HDF5 file `PREFIX_NNNNN.h5` holding `/position` and
//! `/velocity` (N × 3, f64), one N-vector per scalar field (the names of
//! [`FieldSet`]) and the deviatoric stress as six N-vectors `s_xx … s_yz`,
//! with the simulated time as the root attribute `time`. `PREFIX.xmf`
//! (XDMF 3, a temporal collection of polyvertex grids) indexes the frames,
//! so ParaView or VisIt open the run as one animation; it is rewritten
//! atomically after each frame, and each `.h5` is written under a
//! temporary name and renamed.

use crate::snapshot::{FieldSet, write_atomic};
use sped_rheology::RheologyState;
use sped_sph::particles::Particles;
use std::path::Path;

/// The datasets of one frame: name and components per particle.
pub type Layout = Vec<(String, usize)>;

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

/// Write the XDMF index of `frames` (time, file name, particles, layout).
pub fn write_xdmf(path: &Path, frames: &[(f64, String, usize, Layout)]) -> std::io::Result<()> {
    write_atomic(path, |w| {
        writeln!(w, r#"<?xml version="1.0" ?>"#)?;
        writeln!(w, r#"<Xdmf Version="3.0">"#)?;
        writeln!(w, "  <Domain>")?;
        writeln!(w, r#"    <Grid Name="series" GridType="Collection" CollectionType="Temporal">"#)?;
        for (t, file, n, layout) in frames {
            writeln!(w, r#"      <Grid Name="frame" GridType="Uniform">"#)?;
            writeln!(w, r#"        <Time Value="{t:e}"/>"#)?;
            writeln!(w, r#"        <Topology TopologyType="Polyvertex" NumberOfElements="{n}" NodesPerElement="1"/>"#)?;
            writeln!(w, r#"        <Geometry GeometryType="XYZ">"#)?;
            writeln!(
                w,
                r#"          <DataItem Dimensions="{n} 3" NumberType="Float" Precision="8" Format="HDF">{file}:/position</DataItem>"#
            )?;
            writeln!(w, "        </Geometry>")?;
            for (name, comps) in layout.iter().filter(|(name, _)| name != "position") {
                let (kind, dims) = if *comps == 3 { ("Vector", format!("{n} 3")) } else { ("Scalar", n.to_string()) };
                writeln!(w, r#"        <Attribute Name="{name}" AttributeType="{kind}" Center="Node">"#)?;
                writeln!(
                    w,
                    r#"          <DataItem Dimensions="{dims}" NumberType="Float" Precision="8" Format="HDF">{file}:/{name}</DataItem>"#
                )?;
                writeln!(w, "        </Attribute>")?;
            }
            writeln!(w, "      </Grid>")?;
        }
        writeln!(w, "    </Grid>")?;
        writeln!(w, "  </Domain>")?;
        writeln!(w, "</Xdmf>")
    })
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
        write_xdmf(&dir.join("f.xmf"), &[(1.25, "f_00000.h5".into(), 4, layout)]).unwrap();
        let xmf = std::fs::read_to_string(dir.join("f.xmf")).unwrap();
        assert!(xmf.contains("f_00000.h5:/position") && xmf.contains(r#"Name="density""#));
        assert!(xmf.contains(r#"CollectionType="Temporal""#));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
