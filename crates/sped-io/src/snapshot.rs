//! Snapshots of every particle field as CSV and VTU (ParaView), written
//! atomically: to a temporary file in the same directory, then renamed.

use sped_math::{DVec3, SymTensor};
use sped_rheology::RheologyState;
use sped_sph::particles::Particles;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Write `contents` to `path` atomically: readers see the old file or the
/// complete new one, never a partial write.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> std::io::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    fs::create_dir_all(dir)?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    {
        let file = fs::File::create(&tmp)?;
        let mut w = BufWriter::new(file);
        write(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
    }
    fs::rename(&tmp, path)
}

/// Which fields a snapshot holds. Positions are always written (the x, y, z
/// columns of a CSV, the points of a VTU); the others by name: `velocity`,
/// `stress` (the deviatoric stress), `id`, `material`, `kind`, `mass`,
/// `density`, `energy`, `pressure`, `sound_speed`, `smoothing_length`, and
/// the rheology's state fields (`damage`, …, [`RheologyState::field_name`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FieldSet {
    names: Option<Vec<String>>,
}

impl FieldSet {
    /// Every field.
    pub fn all() -> Self {
        Self { names: None }
    }

    /// Only `names` (and positions), checked against the fields a particle
    /// store with rheology state `S` has: an unknown name is an error that
    /// lists the known ones.
    pub fn only<S: RheologyState>(names: &[&str]) -> Result<Self, sped_sph::SpedError> {
        let known: Vec<&str> = sped_sph::particles::FIELDS
            .iter()
            .map(|f| f.snapshot)
            .chain((0..S::FIELD_COUNT).map(S::field_name))
            .collect();
        for n in names {
            if !known.contains(n) {
                return Err(sped_sph::SpedError::Configuration(format!(
                    "snapshot field `{n}` is unknown; expected one of: {}",
                    known.join(", ")
                )));
            }
        }
        Ok(Self { names: Some(names.iter().map(|s| s.to_string()).collect()) })
    }

    /// True when `name` is written.
    pub fn includes(&self, name: &str) -> bool {
        self.names.as_ref().is_none_or(|v| v.iter().any(|n| n == name))
    }
}

fn push_extra(cols: &mut Vec<(String, Vec<f64>)>, extra: &[(&str, &[f64])], n: usize) -> std::io::Result<()> {
    for (name, values) in extra {
        if values.len() != n {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("column `{name}` has {} values for {n} particles", values.len()),
            ));
        }
        cols.push((name.to_string(), values.to_vec()));
    }
    Ok(())
}

/// A snapshot's file format.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Format {
    /// CSV: a header naming every column, one row per particle (what
    /// `pandas.read_csv` and `numpy.genfromtxt(names=True)` read as it is),
    /// counts and ids as integers; the time and the columns' units in a
    /// sidecar JSON beside it ([`metadata_path`]).
    Csv,
    /// An unstructured-grid VTU (ASCII) of vertex cells with every field as
    /// point data; ParaView opens it directly.
    Vtu,
}

impl Format {
    /// The format a path's extension names (`.csv`, `.vtu`).
    pub fn of(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()? {
            "csv" => Some(Self::Csv),
            "vtu" => Some(Self::Vtu),
            _ => None,
        }
    }
}

/// What a snapshot holds besides the positions.
#[derive(Clone, Copy, Debug, Default)]
pub struct SnapshotOptions<'a> {
    /// The store's fields to write (all by default).
    pub fields: Option<&'a FieldSet>,
    /// Further per-particle columns computed outside the store (e.g. the
    /// clump id of a remnant analysis), each with one value per particle.
    pub extra: &'a [(&'a str, &'a [f64])],
}

/// Write a snapshot of `p` at `time` to `path` in `format`, atomically (a
/// temporary file renamed into place), one row per particle in the order of
/// their ids ([`id_order`]).
pub fn write_snapshot<S: RheologyState>(
    path: &Path,
    format: Format,
    p: &Particles<S>,
    time: f64,
    options: &SnapshotOptions<'_>,
) -> std::io::Result<()> {
    let all = FieldSet::all();
    let fields = options.fields.unwrap_or(&all);
    if let Some(order) = id_order(p) {
        // The rows in the order of the ids, as the extra columns with them.
        let mut extra = Vec::with_capacity(options.extra.len());
        for (name, values) in options.extra {
            if values.len() != p.len() {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    format!("column `{name}` has {} values for {} particles", values.len(), p.len()),
                ));
            }
            extra.push((*name, order.iter().map(|&k| values[k]).collect::<Vec<f64>>()));
        }
        let extra: Vec<(&str, &[f64])> = extra.iter().map(|(n, v)| (*n, v.as_slice())).collect();
        let mut sorted = p.clone();
        sorted.permute(&order);
        return write_rows(path, format, &sorted, time, fields, &extra);
    }
    write_rows(path, format, p, time, fields, options.extra)
}

fn write_rows<S: RheologyState>(
    path: &Path,
    format: Format,
    p: &Particles<S>,
    time: f64,
    fields: &FieldSet,
    extra: &[(&str, &[f64])],
) -> std::io::Result<()> {
    match format {
        Format::Csv => write_csv(path, p, time, fields, extra),
        Format::Vtu => write_vtu(path, p, time, fields, extra),
    }
}

/// The order of the particles' ids, where the store holds them in another
/// (the solver sorts them along a Z-order curve, and may renumber them so
/// during a run); `None` where they are in that order already. A snapshot
/// writes its rows in this order, so a row is the same particle in every
/// frame of a run.
pub fn id_order<S: RheologyState>(p: &Particles<S>) -> Option<Vec<usize>> {
    if p.id.windows(2).all(|w| w[0] <= w[1]) {
        return None;
    }
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_unstable_by_key(|&i| (p.id[i], i));
    Some(order)
}

fn write_csv<S: RheologyState>(
    path: &Path,
    p: &Particles<S>,
    time: f64,
    fields: &FieldSet,
    extra: &[(&str, &[f64])],
) -> std::io::Result<()> {
    // The positions, then every selected field's components in the
    // store's order, then the extra columns.
    let selected = p.snapshot_fields(|name| fields.includes(name));
    let mut cols: Vec<(String, &[f64])> = Vec::new();
    for f in &selected {
        for (name, values) in f.columns.iter().zip(&f.components) {
            cols.push((name.to_string(), values));
        }
    }
    let mut extras = Vec::new();
    push_extra(&mut extras, extra, p.len())?;
    // An extra column of whole numbers (a clump id) is a count.
    let whole = |v: &[f64]| v.iter().all(|x| is_whole(*x));
    let mut meta: Vec<Column> = vec![Column::float("x", "m"), Column::float("y", "m"), Column::float("z", "m")];
    for f in &selected {
        meta.extend(f.columns.iter().map(|name| Column {
            name: name.to_string(),
            unit: f.info.unit,
            integer: f.integer,
        }));
    }
    meta.extend(extras.iter().map(|(name, v)| Column { name: name.clone(), unit: "", integer: whole(v) }));
    cols.extend(extras.iter().map(|(name, values)| (name.clone(), values.as_slice())));
    let integer: Vec<bool> = meta[3..].iter().map(|c| c.integer).collect();
    // The CSV, then its sidecar: a failed write leaves no new time beside
    // old data.
    write_atomic(path, |w| {
        write!(w, "x,y,z")?;
        for (name, _) in &cols {
            write!(w, ",{name}")?;
        }
        writeln!(w)?;
        for i in 0..p.len() {
            let x = p.position[i];
            write!(w, "{:e},{:e},{:e}", x.x, x.y, x.z)?;
            for ((_, c), &int) in cols.iter().zip(&integer) {
                w.write_all(b",")?;
                write_number(w, c[i], int)?;
            }
            writeln!(w)?;
        }
        Ok(())
    })?;
    write_metadata(path, time, &meta)
}

/// The sidecar of a CSV snapshot: `snapshot_00010.csv` → `snapshot_00010.json`,
/// with the simulated time, the format's name and version and each column's
/// name, unit (SI; `1` for a dimensionless one, empty where unknown) and
/// type (`float` or `integer`).
pub fn metadata_path(csv: &Path) -> PathBuf {
    csv.with_extension("json")
}

/// One column of a CSV snapshot, as its sidecar describes it.
struct Column {
    name: String,
    unit: &'static str,
    integer: bool,
}

impl Column {
    fn float(name: &str, unit: &'static str) -> Self {
        Self { name: name.to_string(), unit, integer: false }
    }
}

/// A finite whole number that an `i64` holds exactly.
fn is_whole(x: f64) -> bool {
    x.is_finite() && x.fract() == 0.0 && x.abs() < 9.007_199_254_740_992e15
}

/// `x` as an integer where the column is one (and `x` is whole), else in
/// the shortest form that reads back to the same bits.
fn write_number(w: &mut dyn Write, x: f64, integer: bool) -> std::io::Result<()> {
    if integer && is_whole(x) { write!(w, "{}", x as i64) } else { write!(w, "{x:e}") }
}

/// A JSON string (the column names are the store's and the user's).
fn json_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn write_metadata(csv: &Path, time: f64, columns: &[Column]) -> std::io::Result<()> {
    write_atomic(&metadata_path(csv), |w| {
        let time = if time.is_finite() { format!("{time:e}") } else { "null".into() };
        writeln!(w, "{{\"format\": \"sped-snapshot-csv\", \"version\": 2, \"time_s\": {time}, \"columns\": [")?;
        for (k, c) in columns.iter().enumerate() {
            let sep = if k + 1 < columns.len() { "," } else { "" };
            let kind = if c.integer { "integer" } else { "float" };
            writeln!(
                w,
                "  {{\"name\": {}, \"unit\": {}, \"type\": \"{kind}\"}}{sep}",
                json_string(&c.name),
                json_string(c.unit)
            )?;
        }
        writeln!(w, "]}}")
    })
}

fn write_vtu<S: RheologyState>(
    path: &Path,
    p: &Particles<S>,
    time: f64,
    fields: &FieldSet,
    extra: &[(&str, &[f64])],
) -> std::io::Result<()> {
    // Every selected field as its kind of array (in the store's order), then
    // the extra columns.
    let selected = p.snapshot_fields(|name| fields.includes(name));
    let mut extras = Vec::new();
    push_extra(&mut extras, extra, p.len())?;
    let (mut scalars, mut vectors, mut tensors) = (Vec::new(), Vec::new(), Vec::new());
    for f in &selected {
        match (f.vectors, f.tensors) {
            (Some(v), _) => vectors.push((f.info.name, v)),
            (_, Some(t)) => tensors.push((f.info.name, t)),
            _ => scalars.push((f.columns[0], f.components[0].as_slice())),
        }
    }
    scalars.extend(extras.iter().map(|(name, values)| (name.as_str(), values.as_slice())));
    write_vtu_points(path, time, &p.position, &PointData { scalars, vectors, tensors })
}

/// Named per-point arrays of a VTU snapshot, each with one entry per point.
#[derive(Clone, Debug, Default)]
pub struct PointData<'a> {
    /// Scalar fields.
    pub scalars: Vec<(&'a str, &'a [f64])>,
    /// Vector fields.
    pub vectors: Vec<(&'a str, &'a [DVec3])>,
    /// Symmetric-tensor fields.
    pub tensors: Vec<(&'a str, &'a [SymTensor])>,
}

/// Write points and their data as an unstructured-grid VTU (ASCII, vertex
/// cells), atomically; the writer behind [`write_snapshot`], for solvers with
/// their own stores (e.g. the solid of `sped-total-lagrangian`).
pub fn write_vtu_points(path: &Path, time: f64, points: &[DVec3], data: &PointData<'_>) -> std::io::Result<()> {
    let n = points.len();
    check_lengths(n, data)?;
    write_atomic(path, |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
        )?;
        writeln!(w, "<UnstructuredGrid>")?;
        writeln!(
            w,
            r#"<FieldData><DataArray type="Float64" Name="TimeValue" NumberOfTuples="1">{time:e}</DataArray></FieldData>"#
        )?;
        writeln!(w, r#"<Piece NumberOfPoints="{n}" NumberOfCells="{n}">"#)?;
        writeln!(w, "<PointData>")?;
        for (name, c) in &data.scalars {
            writeln!(w, r#"<DataArray type="Float64" Name="{name}" format="ascii">"#)?;
            for x in c.iter() {
                write!(w, "{x:e} ")?;
            }
            writeln!(w, "\n</DataArray>")?;
        }
        for (name, c) in &data.vectors {
            writeln!(w, r#"<DataArray type="Float64" Name="{name}" NumberOfComponents="3" format="ascii">"#)?;
            for v in c.iter() {
                write!(w, "{:e} {:e} {:e} ", v.x, v.y, v.z)?;
            }
            writeln!(w, "\n</DataArray>")?;
        }
        for (name, c) in &data.tensors {
            writeln!(w, r#"<DataArray type="Float64" Name="{name}" NumberOfComponents="6" format="ascii">"#)?;
            for s in c.iter() {
                // ParaView's symmetric-tensor order: xx yy zz xy yz xz.
                write!(w, "{:e} {:e} {:e} {:e} {:e} {:e} ", s.xx, s.yy, s.zz, s.xy, s.yz, s.xz)?;
            }
            writeln!(w, "\n</DataArray>")?;
        }
        writeln!(w, "</PointData>")?;
        writeln!(w, r#"<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">"#)?;
        for x in points {
            write!(w, "{:e} {:e} {:e} ", x.x, x.y, x.z)?;
        }
        writeln!(w, "\n</DataArray></Points>")?;
        writeln!(w, "<Cells>")?;
        writeln!(w, r#"<DataArray type="Int64" Name="connectivity" format="ascii">"#)?;
        for i in 0..n {
            write!(w, "{i} ")?;
        }
        writeln!(w, "\n</DataArray>")?;
        writeln!(w, r#"<DataArray type="Int64" Name="offsets" format="ascii">"#)?;
        for i in 1..=n {
            write!(w, "{i} ")?;
        }
        writeln!(w, "\n</DataArray>")?;
        writeln!(w, r#"<DataArray type="UInt8" Name="types" format="ascii">"#)?;
        for _ in 0..n {
            write!(w, "1 ")?;
        }
        writeln!(w, "\n</DataArray>")?;
        writeln!(w, "</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>")?;
        Ok(())
    })
}

/// Write points and their data as CSV, atomically: columns `x,y,z`, then
/// each scalar, `NAME_x,NAME_y,NAME_z` per vector and
/// `NAME_xx,NAME_yy,NAME_zz,NAME_xy,NAME_xz,NAME_yz` per tensor (the CSV
/// companion of [`write_vtu_points`]).
pub fn write_csv_points(path: &Path, time: f64, points: &[DVec3], data: &PointData<'_>) -> std::io::Result<()> {
    check_lengths(points.len(), data)?;
    let mut meta: Vec<Column> = vec![Column::float("x", "m"), Column::float("y", "m"), Column::float("z", "m")];
    let names = |name: &str, parts: &[&str]| parts.iter().map(|p| format!("{name}_{p}")).collect::<Vec<_>>();
    meta.extend(data.scalars.iter().map(|(name, _)| Column { name: name.to_string(), unit: "", integer: false }));
    for (name, _) in &data.vectors {
        meta.extend(names(name, &["x", "y", "z"]).into_iter().map(|n| Column { name: n, unit: "", integer: false }));
    }
    for (name, _) in &data.tensors {
        let parts = ["xx", "yy", "zz", "xy", "xz", "yz"];
        meta.extend(names(name, &parts).into_iter().map(|n| Column { name: n, unit: "", integer: false }));
    }
    write_atomic(path, |w| {
        write!(w, "x,y,z")?;
        for (name, _) in &data.scalars {
            write!(w, ",{name}")?;
        }
        for (name, _) in &data.vectors {
            write!(w, ",{name}_x,{name}_y,{name}_z")?;
        }
        for (name, _) in &data.tensors {
            write!(w, ",{name}_xx,{name}_yy,{name}_zz,{name}_xy,{name}_xz,{name}_yz")?;
        }
        writeln!(w)?;
        for (i, x) in points.iter().enumerate() {
            write!(w, "{:e},{:e},{:e}", x.x, x.y, x.z)?;
            for (_, c) in &data.scalars {
                write!(w, ",{:e}", c[i])?;
            }
            for (_, c) in &data.vectors {
                write!(w, ",{:e},{:e},{:e}", c[i].x, c[i].y, c[i].z)?;
            }
            for (_, c) in &data.tensors {
                for v in c[i].to_array() {
                    write!(w, ",{v:e}")?;
                }
            }
            writeln!(w)?;
        }
        Ok(())
    })?;
    write_metadata(path, time, &meta)
}

/// Every field of `data` must have one value per point.
fn check_lengths(n: usize, data: &PointData<'_>) -> std::io::Result<()> {
    let lengths = data.scalars.iter().map(|(k, c)| (*k, c.len()));
    let lengths = lengths.chain(data.vectors.iter().map(|(k, c)| (*k, c.len())));
    for (name, len) in lengths.chain(data.tensors.iter().map(|(k, c)| (*k, c.len()))) {
        if len != n {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("field {name} has {len} values for {n} points"),
            ));
        }
    }
    Ok(())
}

/// A snapshot read back (CSV, VTU or HDF5): its time and named columns.
#[derive(Clone, Debug, Default)]
pub struct SnapshotTable {
    /// Simulated time of the snapshot (s), from its sidecar ([`metadata_path`]);
    /// `None` where the sidecar is missing.
    pub time: Option<f64>,
    /// Column names.
    pub names: Vec<String>,
    /// Columns (one `Vec` per name, one entry per particle).
    pub columns: Vec<Vec<f64>>,
}

/// The time in a sidecar, `None` without one; a sidecar that lists other
/// columns than the CSV's header `names` belongs to another file.
fn read_time(meta: &Path, names: &[String]) -> Result<Option<f64>, String> {
    let text = match fs::read_to_string(meta) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("{}: {e}", meta.display())),
    };
    let listed: Vec<&str> = text.split("\"name\": \"").skip(1).filter_map(|r| r.split('"').next()).collect();
    if listed.len() != names.len() || listed.iter().zip(names).any(|(a, b)| a != b) {
        return Err(format!(
            "{}: its columns are not those of the snapshot beside it (a sidecar of another file)",
            meta.display()
        ));
    }
    let bad = || format!("{}: no `\"time_s\": <number>` in the snapshot's metadata", meta.display());
    let rest = text.split_once("\"time_s\":").ok_or_else(bad)?.1.trim_start();
    let end = rest.find([',', '}', '\n']).unwrap_or(rest.len());
    match rest[..end].trim() {
        "null" => Ok(None),
        t => t.parse::<f64>().map(Some).map_err(|_| bad()),
    }
}

impl SnapshotTable {
    /// Read a CSV snapshot written by [`write_snapshot`] (or by an earlier
    /// sped, whose first line is `# time = …`).
    pub fn read_csv(path: &Path) -> Result<Self, String> {
        let text = fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text.lines().enumerate().peekable();
        let old = lines.peek().and_then(|(_, l)| l.strip_prefix("# time = ")).map(|t| t.trim().parse::<f64>());
        let is_old = old.is_some();
        let time = match old {
            Some(t) => {
                lines.next();
                Some(t.map_err(|_| format!("{}: line 1 is not `# time = <number>`", path.display()))?)
            }
            None => None,
        };
        let (_, header) = lines.next().ok_or_else(|| format!("{}: no header line", path.display()))?;
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        let time = if is_old { time } else { read_time(&metadata_path(path), &names)? };
        if names.len() < 3 || names[..3] != ["x", "y", "z"] {
            return Err(format!("{}: the header does not start with x,y,z: not a sped snapshot", path.display()));
        }
        let mut columns = vec![Vec::new(); names.len()];
        for (k, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let mut n = 0;
            for (c, v) in line.split(',').enumerate() {
                let x = v.trim().parse::<f64>().map_err(|_| {
                    format!("{}: line {}, column {}: `{v}` is not a number", path.display(), k + 1, c + 1)
                })?;
                if c < columns.len() {
                    columns[c].push(x);
                }
                n += 1;
            }
            if n != names.len() {
                return Err(format!("{}: line {} has {n} values for {} columns", path.display(), k + 1, names.len()));
            }
        }
        Ok(Self { time, names, columns })
    }

    /// Read a VTU snapshot written by [`write_snapshot`] (ASCII arrays):
    /// the points as `x, y, z`, scalars by name, vectors and tensors under
    /// the CSV's column names (`vx, vy, vz`; `s_xx … s_yz`; others
    /// `name_x …`), the time from its `TimeValue`.
    pub fn read_vtu(path: &Path) -> Result<Self, String> {
        let text = fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let bad = |what: &str| format!("{}: {what} (not a VTU snapshot written by sped)", path.display());
        if !text.contains(r#"<VTKFile type="UnstructuredGrid""#) {
            return Err(bad("no unstructured grid"));
        }
        let numbers = |body: &str| -> Result<Vec<f64>, String> {
            body.split_ascii_whitespace()
                .map(|v| v.parse::<f64>().map_err(|_| bad(&format!("`{v}` is not a number"))))
                .collect()
        };
        let (mut time, mut points, mut arrays) = (None, None, Vec::new());
        let mut section = "";
        let starts: Vec<usize> = text.match_indices("<DataArray").map(|(k, _)| k + "<DataArray".len()).collect();
        for &start in &starts {
            let chunk = &text[start..];
            let (head, rest) = chunk.split_once('>').ok_or_else(|| bad("an unclosed DataArray tag"))?;
            let body = rest.split_once("</DataArray>").ok_or_else(|| bad("an unclosed DataArray"))?.0;
            let name = xml_attr(head, "Name");
            let components: usize = xml_attr(head, "NumberOfComponents")
                .map_or(Ok(1), |c| c.parse().map_err(|_| bad("a bad component count")))?;
            // Which element the array is in: the tags since the previous array.
            let context = &text[text[..start].rfind("</DataArray>").unwrap_or(0)..start];
            for tag in ["<FieldData>", "<PointData>", "<Points>", "<Cells>"] {
                if context.contains(tag) {
                    section = tag;
                }
            }
            match (section, name.as_deref()) {
                ("<FieldData>", Some("TimeValue")) => time = numbers(body)?.first().copied(),
                ("<Points>", _) => points = Some(numbers(body)?),
                ("<PointData>", Some(name)) => arrays.push((name.to_string(), components, numbers(body)?)),
                _ => {}
            }
        }
        let points = points.ok_or_else(|| bad("no points"))?;
        if points.len() % 3 != 0 {
            return Err(bad("a point array whose length is not a multiple of 3"));
        }
        let n = points.len() / 3;
        let mut table = Self { time, names: Vec::new(), columns: Vec::new() };
        for (k, c) in ["x", "y", "z"].into_iter().enumerate() {
            table.names.push(c.into());
            table.columns.push(points.iter().skip(k).step_by(3).copied().collect());
        }
        for (name, components, values) in arrays {
            if values.len() != n * components {
                return Err(bad(&format!("array {name} has {} values for {n} points", values.len())));
            }
            let parts: Vec<String> = match components {
                1 => vec![name.clone()],
                3 if name == "velocity" => ["vx", "vy", "vz"].map(String::from).to_vec(),
                3 => ["x", "y", "z"].map(|c| format!("{name}_{c}")).to_vec(),
                // ParaView's order, as written: xx yy zz xy yz xz.
                6 => {
                    let prefix = if name == "deviatoric_stress" { "s" } else { name.as_str() };
                    ["xx", "yy", "zz", "xy", "yz", "xz"].map(|c| format!("{prefix}_{c}")).to_vec()
                }
                k => return Err(bad(&format!("array {name} has {k} components"))),
            };
            for (k, part) in parts.into_iter().enumerate() {
                table.names.push(part);
                table.columns.push(values.iter().skip(k).step_by(components).copied().collect());
            }
        }
        Ok(table)
    }

    /// Read a snapshot by its extension: `.csv` ([`SnapshotTable::read_csv`]),
    /// `.vtu` ([`SnapshotTable::read_vtu`]) or, with the feature `hdf5`,
    /// `.h5` (`hdf5_output::read_hdf5`).
    pub fn read(path: &Path) -> Result<Self, String> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("csv") => Self::read_csv(path),
            Some("vtu") => Self::read_vtu(path),
            #[cfg(feature = "hdf5")]
            Some("h5") => crate::hdf5_output::read_hdf5(path),
            #[cfg(not(feature = "hdf5"))]
            Some("h5") => Err(format!(
                "{}: an HDF5 snapshot, and this build has no HDF5 support (build with the `hdf5` feature)",
                path.display()
            )),
            _ => Err(format!("{}: not a .csv, .vtu or .h5 snapshot", path.display())),
        }
    }

    /// The column `name`, if present.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names.iter().position(|n| n == name).map(|k| self.columns[k].as_slice())
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The value of attribute `key` on one line of XML (`key="value"`).
// Used by sped-core's observers (resuming a series).
#[doc(hidden)]
pub fn xml_attr(line: &str, key: &str) -> Option<String> {
    let key = format!("{key}=\"");
    let start = line.find(&key)? + key.len();
    let len = line[start..].find('"')?;
    Some(line[start..start + len].to_string())
}

/// A ParaView time-series index (`.pvd`) of `(time, file)` entries, files
/// relative to the index's folder; written atomically.
pub fn write_pvd(path: &Path, series: &[(f64, String)]) -> std::io::Result<()> {
    write_atomic(path, |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(w, r#"<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">"#)?;
        writeln!(w, "  <Collection>")?;
        for (t, f) in series {
            writeln!(w, r#"    <DataSet timestep="{t:e}" group="" part="0" file="{f}"/>"#)?;
        }
        writeln!(w, "  </Collection>")?;
        writeln!(w, "</VTKFile>")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped_math::DVec3;
    use sped_sph::particles::ParticleInit;

    #[test]
    fn csv_and_vtu_are_complete() {
        let mut p: Particles<()> = Particles::new();
        for k in 0..3 {
            p.push(ParticleInit::new(DVec3::new(k as f64, 0.0, 0.0), 1.0, 2.0, 0.5, 0));
        }
        let dir = std::env::temp_dir().join(format!("sped-snap-{}", std::process::id()));
        let all = SnapshotOptions::default();
        write_snapshot(&dir.join("a.csv"), Format::Csv, &p, 1.5, &all).unwrap();
        write_snapshot(&dir.join("a.vtu"), Format::Vtu, &p, 1.5, &all).unwrap();
        assert_eq!(Format::of(&dir.join("a.vtu")), Some(Format::Vtu));
        assert_eq!(Format::of(Path::new("a.txt")), None);
        let csv = fs::read_to_string(dir.join("a.csv")).unwrap();
        // The header first (what pandas reads as it is), one row per particle.
        assert_eq!(csv.lines().count(), 1 + 3);
        // Every field's columns in the store's order (`particles::FIELDS`).
        let header = "x,y,z,vx,vy,vz,mass,density,energy,smoothing_length,s_xx,s_yy,s_zz,s_xy,s_xz,s_yz,\
                      material,kind,id,pressure,sound_speed";
        assert_eq!(csv.lines().next().unwrap(), header);
        // Material, kind and id are integers, the rest floats that read back
        // to their bits.
        let row: Vec<&str> = csv.lines().nth(3).unwrap().split(',').collect();
        let at = |name: &str| row[header.split(',').position(|c| c == name).unwrap()];
        assert_eq!((at("material"), at("kind"), at("id")), ("0", "0", "2"));
        assert_eq!((at("x"), at("density"), at("smoothing_length")), ("2e0", "2e0", "5e-1"));
        // The sidecar: time, units and types, as JSON.
        let meta = fs::read_to_string(metadata_path(&dir.join("a.csv"))).unwrap();
        assert!(meta.contains(r#""time_s": 1.5e0"#), "{meta}");
        assert!(meta.contains(r#"{"name": "density", "unit": "kg/m^3", "type": "float"}"#), "{meta}");
        assert!(meta.contains(r#"{"name": "id", "unit": "1", "type": "integer"}"#), "{meta}");
        assert_eq!(meta.matches(r#""name""#).count(), header.split(',').count());
        let vtu = fs::read_to_string(dir.join("a.vtu")).unwrap();
        assert!(vtu.contains(r#"NumberOfPoints="3""#) && vtu.trim_end().ends_with("</VTKFile>"));
        // No temporary file is left behind.
        let leftovers = fs::read_dir(&dir)
            .unwrap()
            .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().ends_with(".tmp"))
            .count();
        assert_eq!(leftovers, 0);
        // A selection keeps positions and the chosen fields only.
        let sel = FieldSet::only::<()>(&["density", "velocity"]).unwrap();
        write_snapshot(&dir.join("b.csv"), Format::Csv, &p, 1.5, &SnapshotOptions { fields: Some(&sel), extra: &[] })
            .unwrap();
        let csv = fs::read_to_string(dir.join("b.csv")).unwrap();
        assert_eq!(csv.lines().next().unwrap(), "x,y,z,vx,vy,vz,density");
        let pressure = FieldSet::only::<()>(&["pressure"]).unwrap();
        let options = SnapshotOptions { fields: Some(&pressure), extra: &[] };
        write_snapshot(&dir.join("b.vtu"), Format::Vtu, &p, 1.5, &options).unwrap();
        let vtu = fs::read_to_string(dir.join("b.vtu")).unwrap();
        assert!(vtu.contains(r#"Name="pressure""#) && !vtu.contains(r#"Name="velocity""#));
        let table = SnapshotTable::read_csv(&dir.join("a.csv")).unwrap();
        assert_eq!((table.time, table.len()), (Some(1.5), 3));
        assert_eq!(table.column("x").unwrap(), &[0.0, 1.0, 2.0]);
        assert_eq!(table.column("density").unwrap(), &[2.0, 2.0, 2.0]);
        assert!(table.column("damage").is_none());
        // A CSV without its sidecar reads without a time; one of an earlier
        // sped (a `# time` line first) still reads.
        fs::remove_file(metadata_path(&dir.join("a.csv"))).unwrap();
        assert_eq!(SnapshotTable::read_csv(&dir.join("a.csv")).unwrap().time, None);
        fs::write(dir.join("old.csv"), "# time = 2.5e0\nx,y,z,density\n1e0,0e0,0e0,3e0\n").unwrap();
        let old = SnapshotTable::read_csv(&dir.join("old.csv")).unwrap();
        assert_eq!((old.time, old.column("density").unwrap()), (Some(2.5), &[3.0][..]));
        // A sidecar of another file is refused, not read.
        fs::copy(metadata_path(&dir.join("b.csv")), metadata_path(&dir.join("a.csv"))).unwrap();
        assert!(SnapshotTable::read_csv(&dir.join("a.csv")).unwrap_err().contains("another file"));
        fs::write(dir.join("other.csv"), "time,x\n0,1\n").unwrap();
        assert!(SnapshotTable::read_csv(&dir.join("other.csv")).unwrap_err().contains("not a sped snapshot"));
        let err = FieldSet::only::<()>(&["damage"]).unwrap_err().to_string();
        assert!(err.contains("`damage`") && err.contains("density"), "{err}");
        fs::remove_dir_all(&dir).unwrap();
    }

    /// Rows go in the order of the ids whatever the store's order, with
    /// the extra columns beside their particles; ids that repeat (a store
    /// built by hand: the solver refuses them) keep the store's order among
    /// themselves and do not send the writer round again.
    #[test]
    fn rows_follow_the_ids() {
        let mut p: Particles<()> = Particles::new();
        for k in 0..4 {
            p.push(ParticleInit::new(DVec3::new(k as f64, 0.0, 0.0), 1.0, 2.0, 0.5, 0));
        }
        let dir = std::env::temp_dir().join(format!("sped-snap-ids-{}", std::process::id()));
        let tag = [10.0, 11.0, 12.0, 13.0];
        let extra = [("tag", &tag[..])];
        let options = SnapshotOptions { fields: None, extra: &extra };
        for (ids, xs, tags) in [
            ([2, 0, 3, 1], [1.0, 3.0, 0.0, 2.0], [11.0, 13.0, 10.0, 12.0]),
            ([1, 0, 0, 2], [1.0, 2.0, 0.0, 3.0], [11.0, 12.0, 10.0, 13.0]),
        ] {
            p.id = ids.to_vec();
            let path = dir.join("ids.csv");
            write_snapshot(&path, Format::Csv, &p, 0.0, &options).unwrap();
            let table = SnapshotTable::read_csv(&path).unwrap();
            assert_eq!(table.column("x").unwrap(), &xs, "{ids:?}");
            assert_eq!(table.column("tag").unwrap(), &tags, "{ids:?}");
        }
        fs::remove_dir_all(&dir).unwrap();
    }

    /// A VTU reads back as the CSV of the same state does: every column
    /// under the CSV's names, bit for bit, and the time.
    #[test]
    fn vtu_reads_back_as_its_csv() {
        let mut p: Particles<()> = Particles::new();
        for k in 0..4 {
            let mut init = ParticleInit::new(DVec3::new(k as f64 * 0.1, 0.3, -1e-3 * k as f64), 1.25, 2.5, 0.5, k % 2);
            init.velocity = DVec3::new(1.0 / 3.0, -2.0, k as f64);
            init.deviatoric_stress = sped_math::SymTensor { xx: 1.0, yy: 2.0, zz: -3.0, xy: 4.0, xz: 5.0, yz: 6.0 };
            p.push(init);
        }
        let dir = std::env::temp_dir().join(format!("sped-vtu-{}", std::process::id()));
        let all = SnapshotOptions::default();
        write_snapshot(&dir.join("a.csv"), Format::Csv, &p, 0.75, &all).unwrap();
        write_snapshot(&dir.join("a.vtu"), Format::Vtu, &p, 0.75, &all).unwrap();
        let csv = SnapshotTable::read(&dir.join("a.csv")).unwrap();
        let vtu = SnapshotTable::read(&dir.join("a.vtu")).unwrap();
        assert_eq!(vtu.time, Some(0.75));
        let mut names = vtu.names.clone();
        names.sort();
        let mut expected = csv.names.clone();
        expected.sort();
        assert_eq!(names, expected);
        for name in &csv.names {
            let (a, b) = (csv.column(name).unwrap(), vtu.column(name).unwrap());
            assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()), "{name}: {a:?} against {b:?}");
        }
        assert!(SnapshotTable::read(&dir.join("a.json")).unwrap_err().contains("not a .csv, .vtu or .h5"));
        fs::write(dir.join("x.vtu"), "<VTKFile type=\"PolyData\">").unwrap();
        assert!(SnapshotTable::read_vtu(&dir.join("x.vtu")).unwrap_err().contains("not a VTU snapshot"));
        fs::remove_dir_all(&dir).unwrap();
    }
}
