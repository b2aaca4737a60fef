//! The XDMF 3 index of an HDF5 series (`PREFIX.xmf`): a temporal
//! collection of polyvertex grids, one per frame, whose data items point
//! into the frame's `.h5` file. ParaView and VisIt open the index as one
//! animation. Writing and reading the index are plain text and need no
//! HDF5 library; the frames themselves are in `hdf5_output`
//! (feature `hdf5`).

use crate::snapshot::{write_atomic, xml_attr};
use std::path::{Path, PathBuf};

/// The datasets of one frame: name and components per particle (3 for
/// an N × 3 vector dataset, 1 for an N-vector).
pub type Layout = Vec<(String, usize)>;

/// One frame of the index.
#[derive(Clone, Debug, PartialEq)]
pub struct XdmfFrame {
    /// Simulated time (s).
    pub time: f64,
    /// The frame's HDF5 file, relative to the index's folder.
    pub file: String,
    /// Number of particles.
    pub particles: usize,
    /// Its datasets, `position` first.
    pub layout: Layout,
}

/// Write the index of `frames` atomically.
pub fn write_xdmf(path: &Path, frames: &[XdmfFrame]) -> std::io::Result<()> {
    write_atomic(path, |w| {
        writeln!(w, r#"<?xml version="1.0" ?>"#)?;
        writeln!(w, r#"<Xdmf Version="3.0">"#)?;
        writeln!(w, "  <Domain>")?;
        writeln!(w, r#"    <Grid Name="series" GridType="Collection" CollectionType="Temporal">"#)?;
        for XdmfFrame { time: t, file, particles: n, layout } in frames {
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

/// The frames of an index [`write_xdmf`] wrote, in its order. A frame
/// without a time or a `position` item is not one of sped's.
pub fn parse_xdmf(text: &str) -> Vec<XdmfFrame> {
    let mut frames = Vec::new();
    let mut current: Option<XdmfFrame> = None;
    let mut name = String::new();
    for line in text.lines().map(str::trim) {
        if let Some(t) = xml_attr(line, "Value").filter(|_| line.starts_with("<Time")) {
            current =
                t.parse().ok().map(|time| XdmfFrame { time, file: String::new(), particles: 0, layout: Vec::new() });
        } else if line.starts_with("<Topology") {
            if let (Some(c), Some(n)) = (current.as_mut(), xml_attr(line, "NumberOfElements")) {
                c.particles = n.parse().unwrap_or(0);
            }
        } else if line.starts_with("<Attribute") {
            name = xml_attr(line, "Name").unwrap_or_default();
        } else if line.starts_with("<DataItem") {
            let Some(c) = current.as_mut() else { continue };
            let Some(body) = line.split('>').nth(1).and_then(|b| b.split('<').next()) else { continue };
            let Some((file, dataset)) = body.rsplit_once(":/") else { continue };
            let comps = if xml_attr(line, "Dimensions").is_some_and(|d| d.ends_with(" 3")) { 3 } else { 1 };
            if dataset == "position" {
                c.file = file.to_string();
                c.layout.push(("position".into(), 3));
            } else if dataset == name {
                c.layout.push((name.clone(), comps));
            }
        } else if line.starts_with("</Grid>")
            && let Some(c) = current.take()
            && !c.file.is_empty()
        {
            frames.push(c);
        }
    }
    frames
}

/// The frames of the index at `path` as (time, path of the `.h5` file);
/// an error names the file where it cannot be read or holds no frame.
pub fn xdmf_frames(path: &Path) -> Result<Vec<(f64, PathBuf)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let frames = parse_xdmf(&text);
    if frames.is_empty() {
        return Err(format!("{}: no frames (not an XDMF series written by sped)", path.display()));
    }
    Ok(frames.into_iter().map(|f| (f.time, dir.join(f.file))).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_index_reads_back_as_written() {
        let layout: Layout = vec![("position".into(), 3), ("velocity".into(), 3), ("density".into(), 1)];
        let frames = vec![
            XdmfFrame { time: 0.0, file: "s_00000.h5".into(), particles: 7, layout: layout.clone() },
            XdmfFrame { time: 2.5e-4, file: "s_00001.h5".into(), particles: 7, layout },
        ];
        let dir = std::env::temp_dir().join(format!("sped-xdmf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("s.xmf");
        write_xdmf(&path, &frames).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("s_00001.h5:/density") && text.contains(r#"CollectionType="Temporal""#));
        assert_eq!(parse_xdmf(&text), frames);
        let listed = xdmf_frames(&path).unwrap();
        assert_eq!(listed, vec![(0.0, dir.join("s_00000.h5")), (2.5e-4, dir.join("s_00001.h5"))]);
        std::fs::write(&path, "<Xdmf/>").unwrap();
        assert!(xdmf_frames(&path).unwrap_err().contains("no frames"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
