//! A resumable sweep over impact speed and angle.
//!
//! Cases are numbered row-major over (speed, angle), so a cluster job array
//! or GNU parallel can run case `i` alone. Each finished case is appended to
//! one CSV as a single `write` under the file's exclusive lock ([`append`]),
//! so concurrent runners neither interleave nor write the header twice; a
//! case already in the CSV is skipped, so an interrupted sweep resumes where
//! it stopped without repeating or losing a case.
//!
//! [`run`] takes the function that runs one case, so the caller chooses
//! the parameters (typically [`CollisionParams::new`](super::CollisionParams::new)
//! and [`collision::run`](super::run())) and [`line()`] turns its result into the
//! CSV line. The maps drawn from the CSV are
//! `sped::plot::sweep_report` (cargo feature `plot`).

use super::CollisionResult;
use std::fs::OpenOptions;
use std::io::Write;
use std::path::Path;

/// The grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Impact speeds (m/s).
    pub speeds: Vec<f64>,
    /// Impact angles (degrees).
    pub angles: Vec<f64>,
}

impl Grid {
    /// The full grid: 50, 100, …, 400 m/s × 5, 10, …, 45°.
    pub fn full() -> Self {
        Self { speeds: (1..=8).map(|k| 50.0 * k as f64).collect(), angles: (1..=9).map(|k| 5.0 * k as f64).collect() }
    }
    /// The documented subset: {50, 100, 200, 300, 400} × {5, 15, 30, 45}.
    pub fn small() -> Self {
        Self { speeds: vec![50.0, 100.0, 200.0, 300.0, 400.0], angles: vec![5.0, 15.0, 30.0, 45.0] }
    }
    /// Number of cases.
    pub fn len(&self) -> usize {
        self.speeds.len() * self.angles.len()
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Case `i`: (speed, angle).
    pub fn case(&self, i: usize) -> Option<(f64, f64)> {
        (i < self.len()).then(|| (self.speeds[i / self.angles.len()], self.angles[i % self.angles.len()]))
    }
}

/// Header of the results CSV.
pub const HEADER: &str = "v,theta,particles_per_body,mass_fraction,body_fraction,a_caliper,b_caliper,c_caliper,a_inertia,b_inertia,c_inertia,class,stop,end_time,steps,wall_s,spin_period_h,energy_error,angular_momentum_error";

/// Cases already in the CSV, as (speed, angle, particles per body) keys:
/// a case at another resolution is another case.
pub fn done(csv: &Path) -> Vec<(f64, f64, usize)> {
    let Ok(text) = std::fs::read_to_string(csv) else { return Vec::new() };
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let mut it = l.split(',');
            Some((it.next()?.parse().ok()?, it.next()?.parse().ok()?, it.next()?.parse().ok()?))
        })
        .collect()
}

/// Append one line (with the header first if the file is new), in one
/// write, holding the file's exclusive lock: runners that finish at once
/// (a job array, GNU parallel) take turns, so the header is written once
/// and no line is lost or interleaved. A file that starts with another
/// header (an older sweep's columns, or not a sweep at all) is refused,
/// never extended.
pub fn append(csv: &Path, line: &str) -> std::io::Result<()> {
    if let Some(d) = csv.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d)?;
    }
    let mut f = OpenOptions::new().create(true).append(true).open(csv)?;
    // (An advisory lock: every sped runner takes it; released on drop.)
    f.lock()?;
    check_header(csv)?;
    let text = if f.metadata()?.len() == 0 { format!("{HEADER}\n{line}\n") } else { format!("{line}\n") };
    f.write_all(text.as_bytes())?;
    f.sync_data()
}

/// `Ok` for a missing or empty file or one with this sweep's header.
pub fn check_header(csv: &Path) -> std::io::Result<()> {
    use std::io::BufRead;
    match std::fs::File::open(csv) {
        Ok(f) => match std::io::BufReader::new(f).lines().next().transpose()? {
            None => Ok(()),
            Some(first) if first == HEADER => Ok(()),
            Some(_) => Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "{}: its first line is not this sweep's header (another format): choose another --csv",
                    csv.display()
                ),
            )),
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
    }
}

/// Run every case of `grid` (or only `only`) at `particles` per body not
/// yet in `csv`, appending the line `run(v, θ)` returns. Stops at the first
/// error, leaving the finished cases in place. The CSV's header is checked
/// before the first case runs.
pub fn run<E>(
    csv: &Path,
    grid: &Grid,
    particles: usize,
    only: Option<usize>,
    mut run: impl FnMut(f64, f64) -> Result<String, E>,
) -> Result<usize, E>
where
    E: From<std::io::Error>,
{
    check_header(csv)?;
    // Appendable before the first case, not after it.
    if csv.exists() {
        OpenOptions::new()
            .append(true)
            .open(csv)
            .map_err(|e| std::io::Error::new(e.kind(), format!("{}: cannot be appended to ({e})", csv.display())))?;
    }
    let finished = done(csv);
    let mut count = 0;
    for i in 0..grid.len() {
        if only.is_some_and(|o| o != i) {
            continue;
        }
        let Some((v, th)) = grid.case(i) else { continue };
        if finished.iter().any(|&(a, b, n)| a == v && b == th && n == particles) {
            continue;
        }
        let line = run(v, th)?;
        // A failed append keeps the result: it is in the error.
        append(csv, &line).map_err(|e| {
            std::io::Error::new(
                e.kind(),
                format!("{}: appending the case failed ({e}); its line was:\n{HEADER}\n{line}", csv.display()),
            )
        })?;
        count += 1;
    }
    Ok(count)
}

/// The CSV line of one finished case (the columns of [`HEADER`]).
pub fn line(v: f64, theta: f64, particles: usize, r: &CollisionResult) -> String {
    format!(
        "{v},{theta},{particles},{:.5},{:.5},{:.1},{:.1},{:.1},{:.1},{:.1},{:.1},{},{},{:.1},{},{:.1},{:.3},{:.2e},{:.2e}",
        r.mass_fraction,
        r.body_fraction,
        r.calipers.a,
        r.calipers.b,
        r.calipers.c,
        r.inertia.a,
        r.inertia.b,
        r.inertia.c,
        r.class.name(),
        if r.settled { "settled" } else { "end_time" },
        r.end_time,
        r.steps,
        r.wall_s,
        r.spin_period / 3600.0,
        r.energy_error,
        r.orbital_angular_momentum_error
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interrupted_sweep_resumes_without_repeating_or_losing_a_case() {
        let dir = std::env::temp_dir().join(format!("sped-sweep-{}", std::process::id()));
        let csv = dir.join("sweep.csv");
        let _ = std::fs::remove_file(&csv);
        let grid = Grid::small();
        let line = |v: f64, th: f64| format!("{v},{th},1,0,0,0,0,0,0,0,0,x,end_time,0,0,0");
        // First sitting: interrupted after 7 cases.
        let mut calls = 0;
        let r = run(&csv, &grid, 1, None, |v, th| {
            calls += 1;
            if calls > 7 { Err(std::io::Error::other("killed")) } else { Ok(line(v, th)) }
        });
        assert!(r.is_err());
        assert_eq!(done(&csv).len(), 7);
        // One case by index, as a job array would.
        assert_eq!(run(&csv, &grid, 1, Some(12), |v, th| Ok::<_, std::io::Error>(line(v, th))).unwrap(), 1);
        // Second sitting finishes the rest, running each remaining case once.
        let mut seen = Vec::new();
        let n = run(&csv, &grid, 1, None, |v, th| {
            seen.push((v, th));
            Ok::<_, std::io::Error>(line(v, th))
        })
        .unwrap();
        assert_eq!(n, grid.len() - 8);
        let mut all = done(&csv);
        assert_eq!(all.len(), grid.len());
        all.sort_by(|a, b| a.partial_cmp(b).unwrap());
        all.dedup();
        assert_eq!(all.len(), grid.len(), "a case was repeated");
        assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().next().unwrap(), HEADER);
        // Another resolution into the same file: every case is new (it was
        // skipped as done before the key had the resolution).
        let line2 = |v: f64, th: f64| format!("{v},{th},2,0,0,0,0,0,0,0,0,x,end_time,0,0,0");
        let n = run(&csv, &grid, 2, None, |v, th| Ok::<_, std::io::Error>(line2(v, th))).unwrap();
        assert_eq!(n, grid.len());
        assert_eq!(run(&csv, &grid, 2, None, |v, th| Ok::<_, std::io::Error>(line2(v, th))).unwrap(), 0);
        // A file with another header is refused before any case runs.
        let other = dir.join("other.csv");
        std::fs::write(&other, "time,x,y\n1,2,3\n").unwrap();
        let mut ran = false;
        let r = run(&other, &grid, 1, None, |v, th| {
            ran = true;
            Ok::<_, std::io::Error>(line(v, th))
        });
        assert!(r.is_err() && !ran);
        assert_eq!(std::fs::read_to_string(&other).unwrap(), "time,x,y\n1,2,3\n", "the file is unchanged");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
