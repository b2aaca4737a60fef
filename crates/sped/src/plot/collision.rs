//! The pictures of a collision's result and the maps of a sweep.

use super::{Colouring, MapKey, RGBColor, Scale, Series, impact_map, plot, projections, write_text};
use crate::analysis::estimates;
use crate::collision::sweep::{HEADER, HEADER_BEFORE_BODIES, check_header, done};
use crate::collision::{CollisionResult, EnergySample, RemnantSample, RockPreset};
use crate::prelude::GRAVITATIONAL_CONSTANT;
use std::path::Path;

impl CollisionResult {
    /// Write the energy history to `dir/STEM.csv` (see
    /// [`CollisionResult::energy_csv`]) and plot it to `dir/STEM.svg` (and
    /// PNG): kinetic, internal, gravitational and total energy against time
    /// after contact, and the internal energy the artificial viscosity and
    /// the deviatoric stress made.
    pub fn write_energy(&self, dir: &Path, stem: &str) -> Result<(), Box<dyn std::error::Error>> {
        std::fs::create_dir_all(dir)?;
        write_text(&dir.join(format!("{stem}.csv")), &self.energy_csv())?;
        let series = |name: &str, f: &dyn Fn(&EnergySample) -> f64| Series {
            name: name.into(),
            points: self.energy.iter().map(|s| ((s.time - self.contact_time) / 1e3, f(s))).collect(),
        };
        plot(
            &dir.join(format!("{stem}.svg")),
            &format!("energy budget: max |E − E0|/|E0| = {:.2e}", self.energy_error),
            "time after contact (10³ s)",
            "energy (J)",
            (Scale::Linear, Scale::Linear),
            &[
                series("kinetic", &|s| s.kinetic),
                series("internal", &|s| s.internal),
                series("internal made by the artificial viscosity", &|s| s.viscous),
                series("internal made by the deviatoric stress", &|s| s.deviatoric),
                series("gravitational", &|s| s.potential),
                series("total", &|s| s.total()),
            ],
        )?;
        Ok(())
    }

    /// Write the largest remnant's time series to `dir/STEM.csv` (see
    /// [`remnant_csv`](crate::collision::remnant_csv)) and plot it to
    /// `dir/STEM.svg` (and PNG): its mass and its connected body's over the
    /// target mass, and the caliper axis ratios, against time after contact.
    pub fn write_remnant_history(&self, dir: &Path, stem: &str) -> Result<(), Box<dyn std::error::Error>> {
        std::fs::create_dir_all(dir)?;
        write_text(&dir.join(format!("{stem}.csv")), &crate::collision::remnant_csv(&self.remnant_history))?;
        let series = |name: &str, f: &dyn Fn(&RemnantSample) -> f64| Series {
            name: name.into(),
            points: self.remnant_history.iter().map(|s| ((s.time - self.contact_time) / 1e3, f(s))).collect(),
        };
        plot(
            &dir.join(format!("{stem}.svg")),
            &format!(
                "largest remnant: {}, {} at the end{}",
                self.class.name(),
                self.outcome.name().replace('_', "-"),
                match self.stop {
                    crate::collision::Stop::Settled => {
                        format!(" (settled {:.1} × 10³ s after contact)", (self.end_time - self.contact_time) / 1e3)
                    }
                    crate::collision::Stop::Landed => format!(
                        " (stopped {:.1} × 10³ s after contact, its satellites landed)",
                        (self.end_time - self.contact_time) / 1e3
                    ),
                    crate::collision::Stop::LandingLimit => " (a satellite still to land or just landed)".into(),
                    _ => String::new(),
                }
            ),
            "time after contact (10³ s)",
            "mass over the target's, axis ratio (dimensionless)",
            (Scale::Linear, Scale::Linear),
            &[
                series("M_lr / M_target (with bound clumps)", &|s| s.mass_fraction),
                series("connected body / M_target", &|s| s.body_fraction),
                series("second-largest / M_target", &|s| s.second_fraction),
                series("caliper b/a", &|s| s.calipers.b_over_a()),
                series("caliper c/a", &|s| s.calipers.c_over_a()),
            ],
        )?;
        Ok(())
    }

    /// Draw the remnant of a run at speed `v` (m/s) and angle `theta` (°)
    /// in three projections in its caliper frame, each particle coloured by
    /// `by` (the body it came from, or its damage), to `path` (SVG, and PNG
    /// beside it).
    pub fn picture(&self, path: &Path, v: f64, theta: f64, by: ColourBy) -> Result<(), Box<dyn std::error::Error>> {
        let origin: Vec<usize> = self.remnant_origin.iter().map(|&m| m as usize).collect();
        let colouring = match by {
            ColourBy::Body => Colouring::Categories {
                index: &origin,
                names: &[("target", RGBColor(0, 114, 178)), ("impactor", RGBColor(230, 159, 0))],
            },
            ColourBy::Damage => Colouring::Field { values: &self.remnant_damage, label: "damage D", range: (0.0, 1.0) },
        };
        projections(
            path,
            &format!(
                "largest remnant, v = {v} m/s, θ = {theta}°: {} (calipers a {:.0}, b {:.0}, c {:.0} km)",
                self.class.name(),
                self.calipers.a / 1e3,
                self.calipers.b / 1e3,
                self.calipers.c / 1e3
            ),
            &self.remnant_positions,
            colouring,
            self.calipers.directions,
        )
    }
}

/// What colours the particles of a remnant's picture
/// ([`CollisionResult::picture`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum ColourBy {
    /// The body each particle came from: target or impactor.
    #[default]
    Body,
    /// Damage, 0 (intact) to 1 (fully damaged).
    Damage,
}

impl ColourBy {
    /// By name: `body` or `damage`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "body" => Some(Self::Body),
            "damage" => Some(Self::Damage),
            _ => None,
        }
    }
}

/// The colour of a shape class on the map.
fn class_colour(name: &str) -> RGBColor {
    match name {
        "bilobe" => RGBColor(230, 159, 0),
        "spherical" => RGBColor(86, 180, 233),
        "flat" => RGBColor(0, 158, 115),
        "elongated" => RGBColor(213, 94, 0),
        "hemispherical" => RGBColor(204, 121, 167),
        "disrupted" => RGBColor(120, 120, 120),
        _ => RGBColor(255, 255, 255),
    }
}

/// The maps of a sweep's results CSV (see [`sweep`](crate::collision::sweep)): draw
/// `mass_fraction.svg` and `shape_class.svg` (and PNGs) beside `csv`, one
/// cell per finished case, with the seed's lines v = 100 m/s,
/// v sin θ = 30 m/s and θ = 30° (black) and this library's estimates of the
/// first two for the sweep's bodies (blue). A CSV that holds cases of
/// several bodies or settings (several `scene` keys) gets one pair of maps
/// per key, `mass_fraction_KEY.svg` and `shape_class_KEY.svg`, titled with
/// the bodies. A CSV of the columns before the bodies were in the key
/// ([`HEADER_BEFORE_BODIES`](crate::collision::sweep::HEADER_BEFORE_BODIES))
/// is drawn as the seed's bodies; one with another header or no finished
/// case is an error.
pub fn sweep_report(csv: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let text = match std::fs::read_to_string(csv) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        r => r?,
    };
    // A sweep from before the bodies were in the key: the seed's bodies,
    // its lines read into this header's columns by name.
    let before_bodies = text.lines().next() == Some(HEADER_BEFORE_BODIES);
    if !before_bodies {
        check_header(csv)?;
    }
    let names: Vec<&str> = HEADER.split(',').collect();
    let column = |name: &str| names.iter().position(|c| *c == name).unwrap_or(usize::MAX);
    let (v_col, theta_col, scene_col) = (column("v"), column("theta"), column("scene"));
    let (mass_col, class_col) = (column("mass_fraction"), column("class"));
    let (target_col, impactor_col) = (column("target"), column("impactor"));
    let file_names: Vec<&str> = text.lines().next().unwrap_or_default().split(',').collect();
    // The finished cases (a line cut short by a kill has too few fields).
    let rows: Vec<Vec<String>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| r.len() == file_names.len())
        .map(|r| {
            let value = |name: &str| file_names.iter().position(|c| *c == name).map(|k| r[k].to_string());
            let seed = || format!("basalt R=50000.0 N={}", value("particles_per_body").unwrap_or_default());
            names
                .iter()
                .map(|&name| match (value(name), name) {
                    (Some(x), _) => x,
                    (None, "target" | "impactor") => seed(),
                    (None, "scene") => format!("seed-{}", value("particles_per_body").unwrap_or_default()),
                    (None, _) => String::new(),
                })
                .collect::<Vec<_>>()
        })
        .filter(|r| [v_col, theta_col].iter().all(|&k| r[k].parse::<f64>().is_ok_and(f64::is_finite)))
        .collect();
    // (Without a finished case there is no map: no extent, no step.)
    if (!before_bodies && done(csv).is_empty()) || rows.is_empty() {
        return Err("no finished case in it: run the sweep first".into());
    }
    let mut scenes: Vec<&str> = rows.iter().map(|r| r[scene_col].as_str()).collect();
    scenes.sort_unstable();
    scenes.dedup();
    let dir = csv.parent().map(std::path::PathBuf::from).unwrap_or_default();
    for scene in &scenes {
        let rows: Vec<&Vec<String>> = rows.iter().filter(|r| r[scene_col] == *scene).collect();
        let (target, impactor) = (&rows[0][target_col], &rows[0][impactor_col]);
        let suffix = if scenes.len() > 1 { format!("_{scene}") } else { String::new() };
        let bodies = if scenes.len() > 1 { format!(" ({impactor} on {target})") } else { String::new() };
        let num = |r: &Vec<String>, k: usize| r.get(k).and_then(|s| s.parse::<f64>().ok()).unwrap_or(f64::NAN);
        let mut speeds: Vec<f64> = rows.iter().map(|r| num(r, v_col)).collect();
        let mut angles: Vec<f64> = rows.iter().map(|r| num(r, theta_col)).collect();
        speeds.sort_by(f64::total_cmp);
        speeds.dedup();
        angles.sort_by(f64::total_cmp);
        angles.dedup();
        let step = |v: &[f64]| v.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min).min(1e9);
        let (ds, da) = (step(&speeds).min(50.0), step(&angles).min(10.0));
        // M_lr/M_target from 0 to 2 (a merger of equal bodies), orange to blue.
        let mass_colour = |f: f64| {
            let t = (f / 2.0).clamp(0.0, 1.0);
            RGBColor((255.0 * (1.0 - t)) as u8, (120.0 + 100.0 * t) as u8, (255.0 * t) as u8)
        };
        let mass: Vec<_> = rows
            .iter()
            .map(|r| {
                let f = num(r, mass_col);
                (num(r, theta_col), num(r, v_col), mass_colour(f), format!("{f:.2}"))
            })
            .collect();
        // This library's versions of the seed's two estimates (blue lines),
        // for these bodies (the seed's where a description does not parse).
        let (t, i) = (body_of(target), body_of(impactor));
        let g = GRAVITATIONAL_CONSTANT;
        let (_, v_crit) = estimates::critical_impact_speed(g, t, i, 40f64.to_radians().tan());
        let (_, _, shear_crit) = estimates::critical_shear_speed(g, t, i, 0.3);
        let lines = (v_crit, shear_crit);
        let bar = MapKey::Bar { label: "M_lr / M_target", range: (0.0, 2.0), colour: &mass_colour };
        let title = format!("M_lr / M_target{bodies}");
        impact_map(&dir.join(format!("mass_fraction{suffix}.svg")), &title, &mass, da, ds, lines, bar)?;
        let classes: Vec<_> = rows
            .iter()
            .map(|r| {
                let name = r[class_col].clone();
                (num(r, theta_col), num(r, v_col), class_colour(&name), name)
            })
            .collect();
        let names = ["bilobe", "spherical", "flat", "elongated", "hemispherical", "disrupted"];
        let legend: Vec<(&str, RGBColor)> = names.iter().map(|n| (*n, class_colour(n))).collect();
        let key = MapKey::Legend(&legend);
        let title = format!("shape class of the largest remnant{bodies}");
        impact_map(&dir.join(format!("shape_class{suffix}.svg")), &title, &classes, da, ds, lines, key)?;
    }
    eprintln!("maps written beside {}", csv.display());
    Ok(())
}

/// The body a sweep's `target`/`impactor` column describes (`ROCK R=… …`),
/// as a uniform sphere of its rock's density; the seed's 50 km basalt body
/// where it does not parse.
fn body_of(description: &str) -> estimates::Body {
    let mut words = description.split(' ');
    let rock = words.next().and_then(RockPreset::from_name);
    let radius = words.find_map(|w| w.strip_prefix("R=")).and_then(|r| r.parse::<f64>().ok());
    match (rock, radius) {
        (Some(rock), Some(r)) if r > 0.0 => estimates::Body::sphere(r, rock.density()),
        _ => estimates::Body::sphere(50e3, 2700.0),
    }
}
