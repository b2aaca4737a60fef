//! A resumable sweep over impact speed and angle.
//!
//! Cases are numbered row-major over (speed, angle), so a cluster job array
//! or GNU parallel can run case `i` alone. A case is keyed on its speed,
//! its angle and everything else that changes its outcome ([`CaseKey`]:
//! the two bodies, their resolution, rocks and spins, the seed and the
//! solver's settings), so sweeps of other bodies or resolutions share one
//! CSV without one skipping the other's cases. Each finished case is appended to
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

use super::{CollisionBody, CollisionParams, CollisionResult};
use crate::core::terms::MorrisMonaghan;
use crate::prelude::{SignalSpeed, TimeStepControl};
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
pub const HEADER: &str = "v,theta,particles_per_body,target,impactor,scene,mass_fraction,body_fraction,second_fraction,a_caliper,b_caliper,c_caliper,a_inertia,b_inertia,c_inertia,class,outcome,stop,settle_time,end_time,steps,wall_s,spin_period_h,energy_error,angular_momentum_error";

/// The header of sweeps from before the bodies were in the key (the
/// seed's bodies only, keyed on v, θ and particles per body). Their maps
/// still draw (`sped::plot::sweep_report`); new cases go into another CSV.
pub const HEADER_BEFORE_BODIES: &str = "v,theta,particles_per_body,mass_fraction,body_fraction,a_caliper,b_caliper,c_caliper,a_inertia,b_inertia,c_inertia,class,stop,end_time,steps,wall_s,spin_period_h,energy_error,angular_momentum_error";

/// What a case is beside its speed and angle: the bodies as text a reader
/// can use (rock, radius, particles, spin) and a digest of every setting
/// that changes the outcome.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CaseKey {
    /// The target's particles (the column `particles_per_body`).
    pub particles_per_body: usize,
    /// The target: `ROCK R=RADIUS N=PARTICLES` (m), with ` spin=(x y z)`
    /// (rad/s) when it spins; numbers exact (shortest round-trip).
    pub target: String,
    /// The impactor, as the target.
    pub impactor: String,
    /// 16 hex digits: FNV-1a of both bodies, the scene's seed, separation,
    /// smoothing and gravitational constant, and every setting of
    /// [`CollisionParams`] that changes the outcome (settle rule, linking,
    /// kernel correction, integrator, gravity's opening angle and update
    /// policy, density floor, Courant factor, remnant sampling), each
    /// written exactly.
    pub scene: String,
}

impl CaseKey {
    /// The key of a case run with `p` (its speed and angle left out).
    pub fn of(p: &CollisionParams) -> Self {
        let s = &p.scene;
        let (target, impactor) = (describe(&s.target), describe(&s.impactor));
        // `{:?}` of an f64 is its shortest round-trip decimal: exact.
        let settings = format!(
            "{target}|{impactor}|seed={}|separation={:?}|h_over_dx={:?}|G={:?}|settle={:?}|settle_rule={:?}|\
             linking={:?}|kernel_correction={:?}|integrator={:?}|gravity_update={:?}|opening_angle={:?}|\
             density_floor={:?}|courant={:?}|remnant_every={}",
            s.seed,
            s.separation_factor,
            s.h_over_dx,
            s.gravitational_constant,
            p.settle_time,
            p.settle,
            p.linking,
            p.kernel_correction,
            p.integrator,
            p.gravity_update,
            p.opening_angle,
            p.density_floor,
            p.courant,
            p.remnant_every
        );
        // (Settings added later enter only away from their default, so the
        // keys of the cases run before them stay; the bodies' lattice, which
        // changed every case when it came to hold each sphere's mass, is
        // named in every key since.)
        let mut settings = settings + "|lattice=mass_of_sphere";
        if p.signal_speed != SignalSpeed::Longitudinal {
            settings += &format!("|signal_speed={:?}", p.signal_speed);
        }
        if p.relative_change != TimeStepControl::default().relative_change {
            settings += &format!("|relative_change={:?}", p.relative_change);
        }
        if p.viscosity != MorrisMonaghan::constant(super::COLLISION_VISCOSITY) {
            settings += &format!("|viscosity={:?}", p.viscosity);
        }
        // The stop that waits for landings and the settle rule's trend test
        // change every run the rule watches: they are part of the key.
        if p.settle.is_some() {
            settings += &format!("|stop=landing,trend|landing_limit={:?}", p.landing_time());
        }
        let scene = format!("{:016x}", sped_math::bytes::fnv1a(settings.as_bytes()));
        Self { particles_per_body: s.target.particles, target, impactor, scene }
    }
}

/// A body as a sweep's CSV names it (no commas: one CSV field).
fn describe(b: &CollisionBody) -> String {
    let mut d = format!("{} R={:?} N={}", b.material.name(), b.radius, b.particles);
    if b.integrity != super::Integrity::Intact {
        d.push_str(&format!(" {}", b.integrity.name()));
    }
    if b.spin != sped_math::DVec3::ZERO {
        d.push_str(&format!(" spin=({:?} {:?} {:?})", b.spin.x, b.spin.y, b.spin.z));
    }
    d
}

/// Cases already in the CSV, as (speed, angle, [`CaseKey::scene`]) keys:
/// a case of other bodies, at another resolution or with other settings
/// is another case.
pub fn done(csv: &Path) -> Vec<(f64, f64, String)> {
    let Ok(text) = std::fs::read_to_string(csv) else { return Vec::new() };
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let mut it = l.split(',');
            let (v, theta) = (it.next()?.parse().ok()?, it.next()?.parse().ok()?);
            Some((v, theta, it.nth(3)?.to_string()))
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
            Some(first) if first == HEADER_BEFORE_BODIES => Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "{}: a sweep from before the bodies were in its key (older columns): `--report` still draws \
                     it; run new cases into another --csv",
                    csv.display()
                ),
            )),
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

/// Run every case of `grid` (or only `only`) of the bodies and settings
/// `key` names not yet in `csv`, appending the line `run(v, θ)` returns.
/// Stops at the first error, leaving the finished cases in place. The
/// CSV's header is checked before the first case runs.
pub fn run<E>(
    csv: &Path,
    grid: &Grid,
    key: &CaseKey,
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
        if finished.iter().any(|(a, b, scene)| *a == v && *b == th && *scene == key.scene) {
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
pub fn line(v: f64, theta: f64, key: &CaseKey, r: &CollisionResult) -> String {
    format!(
        "{v},{theta},{},{},{},{},{:.5},{:.5},{:.5},{:.1},{:.1},{:.1},{:.1},{:.1},{:.1},{},{},{},{},{:.1},{},{:.1},{:.3},{:.2e},{:.2e}",
        key.particles_per_body,
        key.target,
        key.impactor,
        key.scene,
        r.mass_fraction,
        r.body_fraction,
        r.second_fraction,
        r.calipers.a,
        r.calipers.b,
        r.calipers.c,
        r.inertia.a,
        r.inertia.b,
        r.inertia.c,
        r.class.name(),
        r.outcome.name(),
        r.stop.name(),
        if r.stop == super::Stop::Settled { format!("{:.1}", r.end_time - r.contact_time) } else { String::new() },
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
    use crate::collision::{CollisionBody, CollisionBuilder, RockPreset};

    fn line_of(key: &CaseKey) -> impl Fn(f64, f64) -> String + '_ {
        move |v, th| {
            format!(
                "{v},{th},{},{},{},{},0,0,0,0,0,0,0,0,0,x,y,end_time,,0,0,0,0,0,0",
                key.particles_per_body, key.target, key.impactor, key.scene
            )
        }
    }

    #[test]
    fn the_key_is_every_setting_but_speed_and_angle() {
        let key = CaseKey::of(&CollisionParams::new(1000, 200.0, 15.0));
        assert_eq!(key, CaseKey::of(&CollisionParams::new(1000, 50.0, 45.0)));
        assert_eq!(key.target, "basalt R=50000.0 N=1000");
        assert_eq!(key.scene.len(), 16);
        // Resolution, rock, spin, seed and a solver setting each change it.
        let mut other = Vec::new();
        other.push(CaseKey::of(&CollisionParams::new(2000, 200.0, 15.0)));
        let mut p = CollisionParams::new(1000, 200.0, 15.0);
        p.scene.impactor.material = RockPreset::Ice;
        other.push(CaseKey::of(&p));
        let mut p = CollisionParams::new(1000, 200.0, 15.0);
        p.scene.target = p.scene.target.with_spin_period(8.0 * 3600.0, sped_math::DVec3::new(1.0, 0.0, 1.0));
        other.push(CaseKey::of(&p));
        let mut p = CollisionParams::new(1000, 200.0, 15.0);
        p.scene.seed = 2;
        other.push(CaseKey::of(&p));
        let mut p = CollisionParams::new(1000, 200.0, 15.0);
        p.courant *= 1.5;
        other.push(CaseKey::of(&p));
        let mut p = CollisionParams::new(1000, 200.0, 15.0);
        p.signal_speed = SignalSpeed::Bulk;
        other.push(CaseKey::of(&p));
        let mut p = CollisionParams::new(1000, 200.0, 15.0);
        p.relative_change = 0.3;
        other.push(CaseKey::of(&p));
        let mut p = CollisionParams::new(1000, 200.0, 15.0);
        p.scene = CollisionBuilder::two_bodies(
            CollisionBody::new(50e3, RockPreset::Basalt, 1000),
            CollisionBody::new(25e3, RockPreset::Basalt, 125),
            200.0,
            15.0,
        );
        other.push(CaseKey::of(&p));
        for (k, o) in other.iter().enumerate() {
            assert_ne!(o.scene, key.scene, "case {k}");
            assert!(other[..k].iter().all(|e| e.scene != o.scene), "case {k}");
            assert!(!o.target.contains(',') && !o.impactor.contains(','), "{o:?}");
        }
        assert!(other[2].target.contains(" spin=("), "{:?}", other[2]);
        assert_eq!(other[1].impactor, "ice R=50000.0 N=1000");
    }

    #[test]
    fn interrupted_sweep_resumes_without_repeating_or_losing_a_case() {
        let dir = std::env::temp_dir().join(format!("sped-sweep-{}", std::process::id()));
        let csv = dir.join("sweep.csv");
        let _ = std::fs::remove_file(&csv);
        let grid = Grid::small();
        let key = CaseKey::of(&CollisionParams::new(100, 0.0, 0.0));
        let line = line_of(&key);
        // First sitting: interrupted after 7 cases.
        let mut calls = 0;
        let r = run(&csv, &grid, &key, None, |v, th| {
            calls += 1;
            if calls > 7 { Err(std::io::Error::other("killed")) } else { Ok(line(v, th)) }
        });
        assert!(r.is_err());
        assert_eq!(done(&csv).len(), 7);
        // One case by index, as a job array would.
        assert_eq!(run(&csv, &grid, &key, Some(12), |v, th| Ok::<_, std::io::Error>(line(v, th))).unwrap(), 1);
        // Second sitting finishes the rest, running each remaining case once.
        let mut seen = Vec::new();
        let n = run(&csv, &grid, &key, None, |v, th| {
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
        assert!(all.iter().all(|(_, _, scene)| *scene == key.scene));
        assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().next().unwrap(), HEADER);
        // Other bodies (here another resolution) into the same file: every
        // case is new (it was skipped as done before the key had them).
        let key2 = CaseKey::of(&CollisionParams::new(200, 0.0, 0.0));
        let line2 = line_of(&key2);
        let n = run(&csv, &grid, &key2, None, |v, th| Ok::<_, std::io::Error>(line2(v, th))).unwrap();
        assert_eq!(n, grid.len());
        assert_eq!(run(&csv, &grid, &key2, None, |v, th| Ok::<_, std::io::Error>(line2(v, th))).unwrap(), 0);
        // The line's columns are the header's.
        let text = std::fs::read_to_string(&csv).unwrap();
        assert!(text.lines().all(|l| l.split(',').count() == HEADER.split(',').count()), "{text}");
        // A file with another header is refused before any case runs.
        let other = dir.join("other.csv");
        std::fs::write(&other, "time,x,y\n1,2,3\n").unwrap();
        let mut ran = false;
        let r = run(&other, &grid, &key, None, |v, th| {
            ran = true;
            Ok::<_, std::io::Error>(line(v, th))
        });
        assert!(r.is_err() && !ran);
        assert_eq!(std::fs::read_to_string(&other).unwrap(), "time,x,y\n1,2,3\n", "the file is unchanged");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
