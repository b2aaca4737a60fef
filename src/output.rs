//! Where the examples write their files. (The plots they draw are
//! `sped::plot`, behind the `sped` crate's feature `plot`.)

use std::path::PathBuf;

/// Output folder of a case: `$SPED_OUTPUT/<case>` or `output/<case>`.
pub fn dir(case: &str) -> PathBuf {
    let base = std::env::var_os("SPED_OUTPUT").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("output"));
    base.join(case)
}
