//! Work–precision of the collision itself: the largest remnant (mass,
//! connected mass, inertia and caliper axis ratios, spin period), the
//! energy and angular-momentum errors, the steps and the wall time, over
//! the Courant factor, the signal speed of the Courant limit (`c_L` or the
//! bulk `c`, each with the viscous term), gravity's opening angle and reuse,
//! and the particles per body, for the three cases of issue 16 (400 m/s at
//! 5° and 15°, 200 m/s at 15°), each to a fixed time after contact (the
//! settle stop is off, so every setting is read at the same time). Which
//! time-step criterion bound each step after contact is counted.
//!
//! ```text
//! cargo run --release --example collision_work_precision -- [--cases 400/5,400/15,200/15] \
//!     [--particles 500,1000] [--courant 0.3,0.5,0.7,1.0] [--signal longitudinal,bulk] \
//!     [--opening-angle 0.4] [--gravity-reuse 0.05] [--free-fall-times 8]
//! cargo run --release --example collision_work_precision -- --report
//! cargo run --release --example collision_work_precision -- --stability [--particles 500] [--courant …]
//! ```
//!
//! Every finished run appends one JSON line to `collision_runs.jsonl`
//! (`stability_runs.jsonl` for `--stability`) in the output
//! folder (`output/collision_work_precision/`), and a run already there is
//! not run again: the study continues where it was stopped. Each sitting
//! ends with the report of everything in the file: `table.md` (one line per
//! run, the deviation of each setting from the most careful one at its
//! case and resolution, against the spread between resolutions of the most
//! careful setting run at more than one), `runs.csv`, and SVG
//! plots per case (the remnant's mass, axes and spin against wall time, the
//! energy error against wall time, the share of steps each criterion bound
//! against the Courant factor).
//!
//! `--stability` runs the two intact bodies of each case up to contact
//! (hydrostatic, undamaged: the stiffest state of the rock) at each Courant
//! factor and reports the energy error and damage at contact, with the step
//! taken as `dt c_L / h`, to measure where leapfrog stops being stable on
//! the longitudinal wave.

use clap::{Parser, ValueEnum};
use sped::collision::{self, CollisionParams, CollisionResult};
use sped::plot::{self, Scale, Series};
use sped::prelude::SignalSpeed;
use sped_validation::output;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum SignalArg {
    /// `c_L + 1.2 (α c + β μ_max)`.
    Longitudinal,
    /// `c + 1.2 (α c + β μ_max)`.
    Bulk,
}

impl SignalArg {
    fn speed(self) -> SignalSpeed {
        match self {
            SignalArg::Longitudinal => SignalSpeed::Longitudinal,
            SignalArg::Bulk => SignalSpeed::Bulk,
        }
    }
    fn name(self) -> &'static str {
        match self {
            SignalArg::Longitudinal => "longitudinal",
            SignalArg::Bulk => "bulk",
        }
    }
}

/// `V/θ` in m/s and degrees.
fn case(s: &str) -> Result<(f64, f64), String> {
    let (v, t) = s.split_once('/').ok_or_else(|| format!("`{s}`: expected SPEED/ANGLE, e.g. 400/5"))?;
    Ok((sped::parse::impact_speed(v)?, sped::parse::impact_angle(t)?))
}

/// Work–precision of the collision.
#[derive(Parser, Debug)]
#[command(
    about = "Work–precision of the planetesimal collision: remnant and errors against wall time over the solver's settings"
)]
struct Args {
    /// Cases as SPEED/ANGLE (m/s, degrees).
    #[arg(long, value_delimiter = ',', default_value = "400/5,400/15,200/15", value_parser = case)]
    cases: Vec<(f64, f64)>,
    /// Particles per body (each at least 50).
    #[arg(long, value_delimiter = ',', default_value = "1000", value_parser = clap::value_parser!(u64).range(50..))]
    particles: Vec<u64>,
    /// Courant factors.
    #[arg(long, value_delimiter = ',', default_value = "0.3", value_parser = sped::parse::positive)]
    courant: Vec<f64>,
    /// Signal speeds of the Courant limit.
    #[arg(long, value_delimiter = ',', value_enum, default_value = "longitudinal")]
    signal: Vec<SignalArg>,
    /// Barnes–Hut opening angles.
    #[arg(long, value_delimiter = ',', default_value = "0.4", value_parser = sped::parse::positive)]
    opening_angle: Vec<f64>,
    /// Gravity reuse: the field is recomputed once a particle has moved
    /// this fraction of h (at most 20 steps apart); 0 recomputes it every
    /// step.
    #[arg(long, value_delimiter = ',', default_value = "0.05", value_parser = sped::parse::non_negative)]
    gravity_reuse: Vec<f64>,
    /// Largest relative changes of density or stress per step.
    #[arg(long, value_delimiter = ',', default_value = "0.1", value_parser = sped::parse::positive)]
    relative_change: Vec<f64>,
    /// Run to this many free-fall times after contact.
    #[arg(long, default_value_t = 8.0, value_parser = sped::parse::positive)]
    free_fall_times: f64,
    /// Start the bodies this many times `R1 + R2` apart (the seed's 2).
    #[arg(long, default_value_t = 2.0, value_parser = sped::parse::positive)]
    separation: f64,
    /// Measure the stability limit on the intact bodies up to contact.
    #[arg(long)]
    stability: bool,
    /// Only the report of the runs already in the file.
    #[arg(long)]
    report: bool,
    /// Output folder.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// One run's settings.
#[derive(Clone, Debug)]
struct Setting {
    v: f64,
    theta: f64,
    per_body: u64,
    courant: f64,
    signal: SignalArg,
    opening_angle: f64,
    reuse: f64,
    relative_change: f64,
}

/// The default relative-change factor (runs at it keep the keys they had
/// before the factor was a setting).
const RELATIVE_CHANGE: f64 = 0.1;

impl Setting {
    fn key(&self, study: &str) -> String {
        let mut k = format!(
            "{study}|v={}|theta={}|n={}|courant={}|signal={}|opening={}|reuse={}",
            self.v,
            self.theta,
            self.per_body,
            self.courant,
            self.signal.name(),
            self.opening_angle,
            self.reuse
        );
        if self.relative_change != RELATIVE_CHANGE {
            k += &format!("|relative_change={}", self.relative_change);
        }
        k
    }

    fn params(&self) -> CollisionParams {
        let mut p = CollisionParams::new(self.per_body as usize, self.v, self.theta);
        p.courant = self.courant;
        p.signal_speed = self.signal.speed();
        p.relative_change = self.relative_change;
        p.opening_angle = self.opening_angle;
        p.set_gravity_reuse(self.reuse);
        p.progress = false;
        p
    }
}

/// The runs already in `path`, by key (a line cut short by a kill is
/// skipped, and said).
fn read_runs(path: &Path) -> Result<BTreeMap<String, serde_json::Value>, Box<dyn std::error::Error>> {
    let mut runs = BTreeMap::new();
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(runs),
        Err(e) => return Err(format!("{}: {e}", path.display()).into()),
    };
    for (k, line) in text.lines().enumerate() {
        match serde_json::from_str::<serde_json::Value>(line) {
            Ok(v) => {
                if let Some(key) = v["key"].as_str() {
                    runs.insert(key.to_string(), v);
                }
            }
            Err(e) => eprintln!("collision_work_precision: {} line {}: skipped ({e})", path.display(), k + 1),
        }
    }
    Ok(runs)
}

/// Append one line (whole, then flushed).
fn append(path: &Path, line: &serde_json::Value) -> Result<(), Box<dyn std::error::Error>> {
    let mut f = std::fs::OpenOptions::new().create(true).append(true).open(path)?;
    f.write_all(format!("{line}\n").as_bytes())?;
    f.sync_data()?;
    Ok(())
}

fn record(s: &Setting, p: &CollisionParams, key: &str, r: &CollisionResult) -> serde_json::Value {
    let mut j = r.headline(s.v, s.theta, s.per_body as usize).to_json();
    let m = j.as_object_mut().expect("a headline is an object");
    m.insert("case".into(), "collision_work_precision".into());
    m.insert("key".into(), key.into());
    m.insert("per_body".into(), s.per_body.into());
    m.insert("courant".into(), s.courant.into());
    m.insert("signal".into(), s.signal.name().into());
    m.insert("opening_angle".into(), s.opening_angle.into());
    m.insert("gravity_reuse".into(), s.reuse.into());
    m.insert("relative_change".into(), s.relative_change.into());
    m.insert("separation".into(), p.scene.separation_factor.into());
    m.insert("run_after_contact_s".into(), p.settle_time.into());
    m.insert("b_over_a_inertia".into(), r.inertia.b_over_a().into());
    m.insert("c_over_a_inertia".into(), r.inertia.c_over_a().into());
    m.insert("b_over_a_caliper".into(), r.calipers.b_over_a().into());
    m.insert("c_over_a_caliper".into(), r.calipers.c_over_a().into());
    j
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a = Args::parse();
    let dir = a.out.clone().unwrap_or_else(|| output::dir("collision_work_precision"));
    std::fs::create_dir_all(&dir)?;
    let study = if a.stability { "stability" } else { "collision" };
    let jsonl = dir.join(format!("{study}_runs.jsonl"));
    let mut runs = read_runs(&jsonl)?;
    let mut settings = Vec::new();
    for &(v, theta) in &a.cases {
        for &per_body in &a.particles {
            for &signal in &a.signal {
                for &courant in &a.courant {
                    for &opening_angle in &a.opening_angle {
                        for &reuse in &a.gravity_reuse {
                            for &relative_change in &a.relative_change {
                                settings.push(Setting {
                                    v,
                                    theta,
                                    per_body,
                                    courant,
                                    signal,
                                    opening_angle,
                                    reuse,
                                    relative_change,
                                });
                            }
                        }
                    }
                }
            }
        }
    }
    // (Runs at the seed's separation keep the keys they had before it was
    // a setting.)
    let mut study =
        if a.separation == 2.0 { study.to_string() } else { format!("{study}|separation={}", a.separation) };
    if !a.stability && a.free_fall_times != 8.0 {
        study += &format!("|free_fall_times={}", a.free_fall_times);
    }
    let study = study.as_str();
    let todo: Vec<&Setting> = settings.iter().filter(|s| !runs.contains_key(&s.key(study))).collect();
    if !a.report {
        eprintln!(
            "collision_work_precision: {} of {} runs to do ({} in {})",
            todo.len(),
            settings.len(),
            runs.len(),
            jsonl.display()
        );
        for (k, s) in todo.iter().enumerate() {
            let key = s.key(study);
            let mut p = s.params();
            p.scene.separation_factor = a.separation;
            let t_ff = p.scene.free_fall_time();
            p.settle = None;
            p.settle_time = if a.stability { 1.0 } else { a.free_fall_times * t_ff };
            let line = match collision::run(&p) {
                Ok(r) => {
                    let mut j = record(s, &p, &key, &r);
                    if a.stability {
                        add_stability(&mut j, &p, &r);
                    } else {
                        j["free_fall_times"] = a.free_fall_times.into();
                    }
                    j
                }
                // A setting that fails is a result too (where stability ends).
                Err(e) => serde_json::json!({"key": key, "v": s.v, "theta": s.theta, "per_body": s.per_body,
                    "courant": s.courant, "signal": s.signal.name(), "opening_angle": s.opening_angle,
                    "gravity_reuse": s.reuse, "relative_change": s.relative_change, "error": e.to_string()}),
            };
            eprintln!("[{}/{}] {key}: {}", k + 1, todo.len(), summary(&line));
            append(&jsonl, &line)?;
            runs.insert(key, line);
        }
    }
    let all: Vec<serde_json::Value> = runs.into_values().collect();
    if a.stability { stability_report(&dir, &all) } else { report(&dir, &all) }
}

fn summary(j: &serde_json::Value) -> String {
    if let Some(e) = j["error"].as_str() {
        return format!("failed: {e}");
    }
    format!(
        "M_lr {:.4}, b/a {:.3}, spin {:.2} h, {} steps, {:.1} s, |ΔE|/E {:.1e}",
        j["measured"].as_f64().unwrap_or(f64::NAN),
        j["b_over_a_inertia"].as_f64().unwrap_or(f64::NAN),
        j["spin_period_h"].as_f64().unwrap_or(f64::NAN),
        j["steps"],
        j["wall_s"].as_f64().unwrap_or(f64::NAN),
        j["energy_error"].as_f64().unwrap_or(f64::NAN)
    )
}

/// The intact bodies' mean step over `h / c_L` (the seed's rock at rest),
/// the damage they reached and the energy error, up to contact.
fn add_stability(j: &mut serde_json::Value, p: &CollisionParams, r: &CollisionResult) {
    let scene = &p.scene;
    let h = scene.h_over_dx * scene.spacing();
    let rock = scene.target.material;
    let rho = rock.density();
    let k = rock.tillotson().a_modulus;
    let mu = rock.shear_modulus();
    let c_l = ((k + 4.0 * mu / 3.0) / rho).sqrt();
    let mean_dt = r.end_time / r.steps.max(1) as f64;
    let m = j.as_object_mut().expect("an object");
    m.insert("mean_dt_cl_over_h".into(), (mean_dt * c_l / h).into());
    let damaged = r.remnant_damage.iter().filter(|&&d| d > 0.5).count() as f64 / r.remnant_damage.len().max(1) as f64;
    m.insert("damaged_fraction".into(), damaged.into());
}

fn f(j: &serde_json::Value, k: &str) -> f64 {
    j[k].as_f64().unwrap_or(f64::NAN)
}

/// The quantities compared between settings: name, and how a run's value
/// is read (the spin as a rate, 1/period, so a remnant at rest reads 0).
/// How one quantity is read from a run's line.
type Reader = fn(&serde_json::Value) -> f64;

const QUANTITIES: [(&str, Reader); 5] = [
    ("M_lr", |j| f(j, "measured")),
    ("connected", |j| f(j, "body_fraction")),
    ("b/a", |j| f(j, "b_over_a_inertia")),
    ("c/a", |j| f(j, "c_over_a_inertia")),
    ("spin rate (1/h)", |j| {
        let p = f(j, "spin_period_h");
        if p.is_finite() { 1.0 / p } else { 0.0 }
    }),
];

/// The run's relative-change factor (lines written before it was a setting
/// ran at the default).
fn rel(j: &serde_json::Value) -> f64 {
    j["relative_change"].as_f64().unwrap_or(RELATIVE_CHANGE)
}

/// Steps after contact that criterion `c` bound.
fn crit(j: &serde_json::Value, c: &str) -> u64 {
    j["criteria_after_contact"][c].as_u64().unwrap_or(0)
}

/// Criterion `c`'s share of the steps after contact (%).
fn share(j: &serde_json::Value, c: &str) -> f64 {
    let steps: u64 = ["courant", "force", "relative_change", "growth"].iter().map(|c| crit(j, c)).sum();
    100.0 * crit(j, c) as f64 / steps.max(1) as f64
}

/// The case, `v/θ`, with its start and run length where those are not
/// the seed's separation of 2 (R1 + R2) and 8 free-fall times (lines
/// written before either was a setting ran at them): runs compared with
/// one another share all three.
fn case_name(j: &serde_json::Value) -> String {
    let mut name = format!("{}/{}", f(j, "v"), f(j, "theta"));
    match j["separation"].as_f64() {
        Some(s) if s != 2.0 => name += &format!(" from {s} (R1 + R2)"),
        _ => {}
    }
    match j["free_fall_times"].as_f64() {
        Some(t) if t != 8.0 => name += &format!(" to {t} t_ff"),
        _ => {}
    }
    name
}

/// Orders settings from the most careful: the shortest step at rest, then
/// the smallest opening angle, gravity reuse and relative change.
fn carefulness(a: &serde_json::Value, b: &serde_json::Value) -> std::cmp::Ordering {
    let key = |j: &serde_json::Value| [step_scale(j), f(j, "opening_angle"), f(j, "gravity_reuse"), rel(j)];
    let (ka, kb) = (key(a), key(b));
    ka.iter().zip(kb.iter()).map(|(x, y)| x.total_cmp(y)).find(|o| o.is_ne()).unwrap_or(std::cmp::Ordering::Equal)
}

/// `400 m/s, 5°` for a case name `400/5` (and what follows it).
fn title(case: &str) -> String {
    let (v, rest) = case.split_once('/').unwrap_or((case, "?"));
    let (t, more) = rest.split_once(' ').unwrap_or((rest, ""));
    if more.is_empty() { format!("{v} m/s, {t}°") } else { format!("{v} m/s, {t}°, {more}") }
}

/// The setting's label without the case and the resolution.
fn setting_name(j: &serde_json::Value) -> String {
    format!(
        "{} C={} θ={} reuse={} rel={}",
        j["signal"].as_str().unwrap_or("?"),
        f(j, "courant"),
        f(j, "opening_angle"),
        f(j, "gravity_reuse"),
        rel(j)
    )
}

/// The step the setting takes at rest relative to the most careful, for
/// ordering: the Courant factor over the signal speed it divides by.
fn step_scale(j: &serde_json::Value) -> f64 {
    // Basalt at rest: c = 3145 m/s, c_L = 4594 m/s; the viscous term adds 1.2 c.
    let (c, cl) = (3145.0, 4594.0);
    let head = if j["signal"] == "bulk" { c } else { cl };
    f(j, "courant") / (head + 1.2 * c)
}

fn report(dir: &Path, all: &[serde_json::Value]) -> Result<(), Box<dyn std::error::Error>> {
    let ok: Vec<&serde_json::Value> = all.iter().filter(|j| j["error"].is_null()).collect();
    let mut cases: Vec<String> = ok.iter().map(|j| case_name(j)).collect();
    cases.sort();
    cases.dedup();
    let mut csv = String::from(
        "v,theta,per_body,signal,courant,opening_angle,gravity_reuse,relative_change,steps,wall_s,M_lr,connected,b_over_a_inertia,c_over_a_inertia,\
         b_over_a_caliper,c_over_a_caliper,spin_period_h,class,outcome,energy_error,orbital_angular_momentum_error,\
         courant_steps,force_steps,relative_change_steps,growth_steps\n",
    );
    for j in &ok {
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{:.3},{:.5},{:.5},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{:.3e},{:.3e},{},{},{},{}",
            f(j, "v"),
            f(j, "theta"),
            j["per_body"],
            j["signal"].as_str().unwrap_or(""),
            f(j, "courant"),
            f(j, "opening_angle"),
            f(j, "gravity_reuse"),
            rel(j),
            j["steps"],
            f(j, "wall_s"),
            f(j, "measured"),
            f(j, "body_fraction"),
            f(j, "b_over_a_inertia"),
            f(j, "c_over_a_inertia"),
            f(j, "b_over_a_caliper"),
            f(j, "c_over_a_caliper"),
            f(j, "spin_period_h"),
            j["class"].as_str().unwrap_or(""),
            j["outcome"].as_str().unwrap_or(""),
            f(j, "energy_error"),
            f(j, "orbital_angular_momentum_error"),
            crit(j, "courant"),
            crit(j, "force"),
            crit(j, "relative_change"),
            crit(j, "growth")
        )?;
    }
    plot::write_text(&dir.join("runs.csv"), &csv)?;
    let mut table = String::from(
        "| case | N/body | signal | C | θ_open | reuse | rel. change | steps | wall (s) | M_lr | connected | b/a | c/a | spin (h) | class | |ΔE|/E | |ΔL|/L | bound by (courant/force/rel./growth %) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut sorted = ok.clone();
    sorted.sort_by(|a, b| {
        (case_name(a), a["per_body"].as_u64())
            .cmp(&(case_name(b), b["per_body"].as_u64()))
            .then_with(|| carefulness(b, a))
    });
    for j in &sorted {
        let pc = |c: &str| share(j, c);
        writeln!(
            table,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.3} | {:.3} | {:.3} | {:.3} | {:.2} | {} | {:.1e} | {:.1e} | {:.0}/{:.0}/{:.0}/{:.0} |",
            case_name(j),
            j["per_body"],
            j["signal"].as_str().unwrap_or(""),
            f(j, "courant"),
            f(j, "opening_angle"),
            f(j, "gravity_reuse"),
            rel(j),
            j["steps"],
            f(j, "wall_s"),
            f(j, "measured"),
            f(j, "body_fraction"),
            f(j, "b_over_a_inertia"),
            f(j, "c_over_a_inertia"),
            f(j, "spin_period_h"),
            j["class"].as_str().unwrap_or(""),
            f(j, "energy_error"),
            f(j, "orbital_angular_momentum_error"),
            pc("courant"),
            pc("force"),
            pc("relative_change"),
            pc("growth")
        )?;
    }
    for j in all.iter().filter(|j| !j["error"].is_null()) {
        writeln!(
            table,
            "| {} | {} | {} | {} | {} | {} | failed: {} |",
            case_name(j),
            j["per_body"],
            j["signal"].as_str().unwrap_or(""),
            f(j, "courant"),
            f(j, "opening_angle"),
            f(j, "gravity_reuse"),
            j["error"].as_str().unwrap_or("").replace('|', "/")
        )?;
    }
    // The resolution's own spread: at the most careful setting run at more
    // than one resolution, the range of each quantity over the resolutions.
    let mut verdict = String::new();
    let mut spreads: BTreeMap<String, [f64; 5]> = BTreeMap::new();
    let mut spread_settings: BTreeMap<String, String> = BTreeMap::new();
    for c in &cases {
        // The settings of this case, each with the runs at its resolutions;
        // the most careful one run at more than one resolution.
        let mut by_setting: BTreeMap<String, Vec<&serde_json::Value>> = BTreeMap::new();
        for j in ok.iter().filter(|j| &case_name(j) == c) {
            by_setting.entry(setting_name(j)).or_default().push(j);
        }
        let resolutions = |g: &Vec<&serde_json::Value>| {
            let mut n: Vec<u64> = g.iter().filter_map(|j| j["per_body"].as_u64()).collect();
            n.sort_unstable();
            n.dedup();
            n.len()
        };
        let chosen = by_setting.values().filter(|g| resolutions(g) > 1).min_by(|a, b| carefulness(a[0], b[0]));
        let mut s = [f64::NAN; 5];
        if let Some(at) = chosen {
            for (q, (_, read)) in QUANTITIES.iter().enumerate() {
                let vals: Vec<f64> = at.iter().map(|j| read(j)).collect();
                s[q] = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                    - vals.iter().copied().fold(f64::INFINITY, f64::min);
            }
            spread_settings.insert(c.clone(), setting_name(at[0]));
        }
        spreads.insert(c.clone(), s);
    }
    // Each setting against the most careful one at its case and resolution.
    writeln!(
        verdict,
        "| case | N/body | setting | wall (s) | speed-up | ΔM_lr | Δconnected | Δb/a | Δc/a | Δspin rate (1/h) | within the resolution spread |\n\
         |---|---|---|---|---|---|---|---|---|---|---|"
    )?;
    let mut groups: BTreeMap<(String, u64), Vec<&serde_json::Value>> = BTreeMap::new();
    for j in &ok {
        groups.entry((case_name(j), j["per_body"].as_u64().unwrap_or(0))).or_default().push(j);
    }
    for ((c, n), mut g) in groups {
        // Against the most careful setting run at this case and resolution.
        g.sort_by(|a, b| carefulness(a, b));
        let reference = g[0];
        let spread = spreads.get(&c).copied().unwrap_or([f64::NAN; 5]);
        for j in &g {
            let d: Vec<f64> = QUANTITIES.iter().map(|(_, read)| read(j) - read(reference)).collect();
            let within = spread[0].is_finite()
                && d.iter().zip(spread.iter()).all(|(d, s)| d.abs() <= *s)
                && j["class"] == reference["class"];
            writeln!(
                verdict,
                "| {c} | {n} | {} | {:.1} | {:.2} | {:+.3} | {:+.3} | {:+.3} | {:+.3} | {:+.4} | {} |",
                setting_name(j),
                f(j, "wall_s"),
                f(reference, "wall_s") / f(j, "wall_s"),
                d[0],
                d[1],
                d[2],
                d[3],
                d[4],
                if !spread[0].is_finite() {
                    "(no spread: one resolution)"
                } else if within {
                    "yes"
                } else {
                    "no"
                }
            )?;
        }
    }
    let mut spread_table = String::from(
        "| case | setting | ΔM_lr | Δconnected | Δb/a | Δc/a | Δspin rate (1/h) |\n|---|---|---|---|---|---|---|\n",
    );
    for (c, s) in &spreads {
        let at = spread_settings.get(c).map_or("(one resolution only)", String::as_str);
        writeln!(spread_table, "| {c} | {at} | {:.3} | {:.3} | {:.3} | {:.3} | {:.4} |", s[0], s[1], s[2], s[3], s[4])?;
    }
    let text = format!(
        "## Runs\n\n{table}\n## The resolution's own spread (most careful setting, over the resolutions run)\n\n{spread_table}\n\
         ## Each setting against the most careful at its resolution\n\n{verdict}"
    );
    plot::write_text(&dir.join("table.md"), &text)?;
    println!("{text}");
    // Plots per case.
    for c in &cases {
        let mine: Vec<&&serde_json::Value> = ok.iter().filter(|j| &case_name(j) == c).collect();
        let mut lines: BTreeMap<String, Vec<&serde_json::Value>> = BTreeMap::new();
        for j in &mine {
            // One line per signal speed, resolution and gravity reuse, its
            // points the Courant factors (the opening-angle and
            // relative-change variants are in the table).
            if f(j, "opening_angle") == 0.4 && rel(j) == RELATIVE_CHANGE {
                let name = format!(
                    "{} N={} reuse {} h",
                    j["signal"].as_str().unwrap_or(""),
                    j["per_body"],
                    f(j, "gravity_reuse")
                );
                lines.entry(name).or_default().push(j);
            }
        }
        for l in lines.values_mut() {
            l.sort_by(|a, b| f(a, "wall_s").total_cmp(&f(b, "wall_s")));
        }
        let stem = c.replace('/', "_");
        for (q, (name, read)) in QUANTITIES.iter().enumerate() {
            let series: Vec<Series> = lines
                .iter()
                .map(|(n, l)| Series { name: n.clone(), points: l.iter().map(|j| (f(j, "wall_s"), read(j))).collect() })
                .collect();
            let file = ["m_lr", "connected", "b_over_a", "c_over_a", "spin_rate"][q];
            plot::plot(
                &dir.join(format!("{stem}_{file}.svg")),
                &format!("{}: {name} over the Courant scan (C rising to the left)", title(c)),
                "wall time (s)",
                name,
                (Scale::Log, Scale::Linear),
                &series,
            )?;
        }
        let series: Vec<Series> = lines
            .iter()
            .map(|(n, l)| Series {
                name: n.clone(),
                points: l.iter().map(|j| (f(j, "wall_s"), f(j, "energy_error"))).collect(),
            })
            .collect();
        plot::plot(
            &dir.join(format!("{stem}_energy_error.svg")),
            &format!("{}: max |E(t) − E(0)|/|E(0)| against wall time", title(c)),
            "wall time (s)",
            "energy error",
            (Scale::Log, Scale::Log),
            &series,
        )?;
        let mut crit_series = Vec::new();
        // (The Courant scans alone: lines of three points or more.)
        for (n, l) in lines.iter().filter(|(_, l)| l.len() >= 3) {
            for cr in ["courant", "force", "relative_change"] {
                let mut pts: Vec<(f64, f64)> = l.iter().map(|j| (f(j, "courant"), share(j, cr))).collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                crit_series.push(Series { name: format!("{n}: {cr}"), points: pts });
            }
        }
        plot::plot(
            &dir.join(format!("{stem}_criteria.svg")),
            &format!("{}: share of the steps after contact each limit set", title(c)),
            "Courant factor",
            "steps (%)",
            (Scale::Linear, Scale::Linear),
            &crit_series,
        )?;
    }
    let total: f64 = ok.iter().map(|j| f(j, "wall_s")).sum();
    let steps: u64 = ok.iter().filter_map(|j| j["steps"].as_u64()).sum();
    println!(
        "{}",
        serde_json::json!({"case": "collision_work_precision", "resolution": {"runs": all.len(), "cases": cases},
            "measured": ok.len(), "reference": all.len(), "rel_err": (all.len() - ok.len()) as f64 / all.len().max(1) as f64,
            "quantity": "runs that finished", "wall_s": total, "steps": steps, "table": dir.join("table.md")})
    );
    Ok(())
}

fn stability_report(dir: &Path, all: &[serde_json::Value]) -> Result<(), Box<dyn std::error::Error>> {
    let mut table = String::from(
        "| case | N/body | signal | C | mean dt c_L/h | steps to contact | |ΔE|/E at contact | damaged (D > 0.5) | outcome |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let mut sorted: Vec<&serde_json::Value> = all.iter().collect();
    sorted.sort_by(|a, b| {
        (case_name(a), a["per_body"].as_u64(), a["signal"].as_str())
            .cmp(&(case_name(b), b["per_body"].as_u64(), b["signal"].as_str()))
            .then_with(|| f(a, "courant").total_cmp(&f(b, "courant")))
    });
    let mut series: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for j in &sorted {
        let failed = j["error"].as_str();
        writeln!(
            table,
            "| {} | {} | {} | {} | {:.3} | {} | {:.2e} | {:.3} | {} |",
            case_name(j),
            j["per_body"],
            j["signal"].as_str().unwrap_or(""),
            f(j, "courant"),
            f(j, "mean_dt_cl_over_h"),
            j["steps"],
            f(j, "energy_error"),
            f(j, "damaged_fraction"),
            failed.map_or("ran".to_string(), |e| format!("failed: {}", e.replace('|', "/")))
        )?;
        if failed.is_none() {
            series
                .entry(format!("{} N={} {}", j["signal"].as_str().unwrap_or(""), j["per_body"], case_name(j)))
                .or_default()
                .push((f(j, "mean_dt_cl_over_h"), f(j, "energy_error").max(1e-16)));
        }
    }
    plot::write_text(&dir.join("stability.md"), &table)?;
    println!("{table}");
    let series: Vec<Series> = series.into_iter().map(|(name, points)| Series { name, points }).collect();
    plot::plot(
        &dir.join("stability_energy_error.svg"),
        "intact bodies up to contact: energy error against the step",
        "mean step dt c_L / h",
        "max |E(t) − E(0)|/|E(0)|",
        (Scale::Linear, Scale::Log),
        &series,
    )?;
    let failed = all.iter().filter(|j| !j["error"].is_null()).count();
    println!(
        "{}",
        serde_json::json!({"case": "collision_stability", "resolution": {"runs": all.len()}, "measured": all.len() - failed,
            "reference": all.len(), "rel_err": failed as f64 / all.len().max(1) as f64, "quantity": "runs that reached contact",
            "wall_s": all.iter().map(|j| f(j, "wall_s")).filter(|w| w.is_finite()).sum::<f64>(),
            "steps": all.iter().filter_map(|j| j["steps"].as_u64()).sum::<u64>(), "table": dir.join("stability.md")})
    );
    Ok(())
}
