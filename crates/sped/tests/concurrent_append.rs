//! Several processes appending to one sweep CSV at once (a job array's
//! cases finishing together): the header once, every line whole, none lost.

use sped::collision::sweep::{HEADER, append};
use std::path::PathBuf;
use std::process::Command;

const PROCESSES: usize = 8;
const LINES: usize = 40;

/// A line as long as a sweep's (as many columns as its header), marked
/// with its writer and its number.
fn line(writer: usize, k: usize) -> String {
    let width = HEADER.split(',').count();
    let mut cols: Vec<String> = vec![writer.to_string(), k.to_string(), "1000".into()];
    cols.extend((3..width).map(|c| format!("{:.15e}", (writer * 1000 + k * width + c) as f64 * 0.123456789)));
    cols.join(",")
}

#[test]
fn concurrent_appends_lose_nothing() {
    // A child: append its lines and stop.
    if let (Ok(path), Ok(writer)) = (std::env::var("SPED_APPEND_FILE"), std::env::var("SPED_APPEND_WRITER")) {
        let writer: usize = writer.parse().unwrap();
        for k in 0..LINES {
            append(&PathBuf::from(&path), &line(writer, k)).unwrap();
        }
        return;
    }
    let dir = std::env::temp_dir().join(format!("sped-append-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let csv = dir.join("sweep.csv");
    // The test binary again, as many processes, each running this test alone.
    let exe = std::env::current_exe().unwrap();
    let children: Vec<_> = (0..PROCESSES)
        .map(|w| {
            Command::new(&exe)
                .args(["concurrent_appends_lose_nothing", "--exact", "--test-threads=1", "--quiet"])
                .env("SPED_APPEND_FILE", &csv)
                .env("SPED_APPEND_WRITER", w.to_string())
                .spawn()
                .unwrap()
        })
        .collect();
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(HEADER));
    let mut seen = vec![vec![false; LINES]; PROCESSES];
    let mut count = 0;
    for l in lines {
        // Whole lines only: each is exactly one that a writer wrote.
        let cols: Vec<&str> = l.split(',').collect();
        assert_eq!(cols.len(), HEADER.split(',').count(), "a broken line: {l}");
        let (w, k): (usize, usize) = (cols[0].parse().unwrap(), cols[1].parse().unwrap());
        assert_eq!(l, line(w, k), "an interleaved line");
        assert!(!seen[w][k], "line {k} of writer {w} twice");
        seen[w][k] = true;
        count += 1;
    }
    assert_eq!(count, PROCESSES * LINES, "lines lost");
    std::fs::remove_dir_all(&dir).unwrap();
}
