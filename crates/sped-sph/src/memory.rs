//! How much memory a scene will need, estimated from its particle count
//! before anything is allocated, and how much the machine has.
//!
//! A scene whose spacing is far too fine for its bodies asks for more memory
//! than exists: without this check the allocation aborts the process (no
//! error, no message naming the spacing). Front ends (the `sped` command,
//! the collision workflow) compare the two before building the particles.

/// Bytes a particle costs at the peak of a run (store, work arrays,
/// neighbour lists, the copies made while sorting, the gravity tree), with
/// `h = 1.3 dx` (about 74 neighbours in 3D, 21 in 2D): the next round
/// numbers above the peaks measured on the shipped scenes
/// (docs/performance.md); the test `memory_estimate_bounds_peak_memory`
/// (sped-cli) keeps the whole estimate within a factor 2 above the
/// measured peak.
pub fn bytes_per_particle(dimension: u32, tree_gravity: bool) -> f64 {
    let base = if dimension >= 3 { 4_096.0 } else { 2_048.0 };
    base + if tree_gravity { 8_192.0 } else { 0.0 }
}

/// What any run holds whatever its size (the program, thread stacks).
pub const FIXED_BYTES: f64 = 32.0 * 1024.0 * 1024.0;

/// The peak memory of a run of `particles` particles in a
/// `dimension`-dimensional scene, in bytes: [`FIXED_BYTES`] plus
/// [`bytes_per_particle`] each; a float, so that a count far beyond the
/// machine's reach is still a number.
pub fn estimated_bytes(dimension: u32, particles: f64, tree_gravity: bool) -> f64 {
    FIXED_BYTES + particles * bytes_per_particle(dimension, tree_gravity)
}

/// The peak resident memory of this process so far (`VmHWM` of
/// `/proc/self/status` on Linux; `None` elsewhere).
pub fn peak_bytes() -> Option<u64> {
    proc_kib("/proc/self/status", "VmHWM:")
}

fn proc_kib(file: &str, key: &str) -> Option<u64> {
    let text = std::fs::read_to_string(file).ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Memory the machine can give a new process now, in bytes: `MemAvailable`
/// of `/proc/meminfo` on Linux; `None` where it cannot be read (other
/// systems), in which case no check is made.
pub fn available_bytes() -> Option<u64> {
    proc_kib("/proc/meminfo", "MemAvailable:")
}

/// A byte count as people read it: `1.7 TB`, `420 MB`.
pub fn human_bytes(bytes: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = bytes;
    let mut k = 0;
    while v >= 1000.0 && k + 1 < units.len() {
        v /= 1000.0;
        k += 1;
    }
    if v >= 1000.0 { format!("{bytes:.2e} B") } else { format!("{v:.3} {}", units[k]) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn human_bytes_reads_well() {
        assert_eq!(human_bytes(512.0), "512.000 B");
        assert_eq!(human_bytes(4.2e8), "420.000 MB");
        assert_eq!(human_bytes(1.7e12), "1.700 TB");
        assert!(human_bytes(1e30).ends_with(" B"));
    }

    #[test]
    fn available_memory_is_plausible_where_it_is_known() {
        if let Some(b) = available_bytes() {
            // Any machine that runs the tests has more than 16 MB free and
            // less than 1 EB.
            assert!(b > 16 << 20 && (b as f64) < 1e18, "{b}");
        }
    }
}
