//! `bench --scaling` (issue 10): a point is two child runs of the binary, measured from outside;
//! its row reaches `scaling.csv` with its columns; bad flags are refused with exit 2. No timing
//! is asserted beyond "was measured" (tests assert behaviour, never speed).

use crate::common;

use std::path::Path;

use blastwave::bench::scaling::{self, CSV_COLUMNS};
use common::{blastwave, stderr, tmp};

#[test]
fn a_small_point_gives_a_csv_row_of_positive_figures() {
    let exe = Path::new(env!("CARGO_BIN_EXE_blastwave"));
    let row = scaling::measure_point(exe, "sweep", 1000, (2, 12), 1, &[]);
    assert!(row.ok(), "{:?}", row.error);
    // the lattice rounds 1000 to whole rows; the steps are those asked for (t_end is far)
    assert!(row.particles > 500 && row.particles < 2000, "{}", row.particles);
    assert_eq!((row.steps_short, row.steps_long), (2, 12));
    assert!(row.cpu_short_s > 0.0 && row.cpu_long_s > 0.0);
    assert!(row.wall_short_s > 0.0 && row.wall_long_s > 0.0);
    assert!(row.cpu_s_per_step.is_finite() && row.us_per_particle_step.is_finite());
    // a process of this size holds at least a megabyte resident
    assert!(row.peak_rss_mb > 1.0, "{}", row.peak_rss_mb);
    assert!(row.kb_per_particle > 0.0);
    assert_eq!(row.threads, 1);

    let csv = tmp("scaling.csv");
    scaling::write_csv(&csv, std::slice::from_ref(&row)).expect("csv");
    let text = std::fs::read_to_string(&csv).expect("read");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(CSV_COLUMNS.join(",").as_str()));
    let fields: Vec<&str> = lines.next().expect("a row").split(',').collect();
    assert_eq!(fields.len(), CSV_COLUMNS.len());
    let col = |name: &str| fields[CSV_COLUMNS.iter().position(|c| *c == name).expect("column")];
    assert_eq!(col("series"), "sweep");
    assert_eq!(col("particles").parse::<usize>().expect("particles"), row.particles);
    for name in ["cpu_long_s", "peak_rss_mb", "kb_per_particle", "wall_long_s"] {
        let v: f64 = col(name).parse().expect(name);
        assert!(v > 0.0, "{name} = {v}");
    }
    assert_eq!(col("error"), "\"\"");
    assert!(lines.next().is_none());

    let svg = scaling::write_plot(csv.parent().expect("dir"), &[row], "test").expect("plot");
    let drawn = std::fs::read_to_string(svg).expect("svg");
    assert!(drawn.contains("CPU s per step") && drawn.contains("peak RSS"));
}

#[test]
fn a_child_that_fails_makes_a_row_that_says_why() {
    let exe = Path::new(env!("CARGO_BIN_EXE_blastwave"));
    let row = scaling::measure_point(exe, "sweep", 1000, (1, 2), 1, &["physics.no_such_field=1".into()]);
    assert!(!row.ok());
    assert!(row.error.as_deref().unwrap_or("").contains("no_such_field"), "{:?}", row.error);
}

#[test]
fn bad_flags_are_refused_before_running() {
    let out = blastwave(&["bench", "--scaling", "--threads", "0", "--out", tmp("t0").to_str().expect("path")]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("--threads"));
    // --threads belongs to --scaling only
    let out = blastwave(&["bench", "--threads", "2"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let out = blastwave(&["bench", "--scaling", "--set", "nonsense"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
}
