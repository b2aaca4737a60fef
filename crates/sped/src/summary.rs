//! The one-line JSON summary of a run: the line the `sped` command prints
//! for a collision and that every validation example ends with (`case`,
//! `resolution`, `measured`, `reference`, `rel_err`, `wall_s`, `steps`, then
//! the case's own keys).

use serde_json::{Map, Value, json};

/// The headline of one run: what was measured against what.
#[derive(Clone, Debug, Default)]
pub struct Headline {
    /// Case name.
    pub case: String,
    /// Resolution (e.g. particle count or spacing), free-form.
    pub resolution: Value,
    /// Measured headline quantity.
    pub measured: f64,
    /// Its reference value.
    pub reference: f64,
    /// Wall-clock seconds.
    pub wall_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Further keys.
    pub extra: Map<String, Value>,
}

impl Headline {
    /// Relative error `|measured − reference| / |reference|`.
    pub fn rel_err(&self) -> f64 {
        ((self.measured - self.reference) / self.reference).abs()
    }

    /// As a JSON object with the keys of the convention.
    pub fn to_json(&self) -> Value {
        let mut m = Map::new();
        m.insert("case".into(), json!(self.case));
        m.insert("resolution".into(), self.resolution.clone());
        m.insert("measured".into(), json!(self.measured));
        m.insert("reference".into(), json!(self.reference));
        m.insert("rel_err".into(), json!(self.rel_err()));
        m.insert("wall_s".into(), json!(self.wall_s));
        m.insert("steps".into(), json!(self.steps));
        for (k, v) in &self.extra {
            m.insert(k.clone(), v.clone());
        }
        Value::Object(m)
    }
}

/// Print the summary line: the first run's keys at the top level and, when
/// there are several runs, all of them under `runs`.
pub fn print(runs: &[Headline], extra: Map<String, Value>) {
    let Some(first) = runs.first() else { return };
    let mut top = match first.to_json() {
        Value::Object(m) => m,
        _ => Map::new(),
    };
    if runs.len() > 1 {
        top.insert("runs".into(), Value::Array(runs.iter().map(Headline::to_json).collect()));
    }
    for (k, v) in extra {
        top.insert(k, v);
    }
    println!("{}", Value::Object(top));
}
