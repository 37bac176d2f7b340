//! What a saved recording holds, read back with the SDK's own decoder: each entity with the
//! steps it was logged at and, for point clouds, the most points one frame drew (the check that
//! a large run was decimated to `--max-points` before it was logged).
//!
//! cargo run --release --example recording_summary -- FILE.rrd

use std::path::PathBuf;

use blastwave::record::decode::summarize;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path: PathBuf = std::env::args_os().nth(1).ok_or("usage: recording_summary FILE.rrd")?.into();
    let bytes = std::fs::metadata(&path).map_err(|e| format!("{}: {e}", path.display()))?.len();
    let s = summarize(&path)?;
    println!(
        "{}: {:.1} MB, applications {:?}, timelines {:?}, {} blueprint store(s)",
        path.display(),
        bytes as f64 / 1e6,
        s.application_ids,
        s.timelines,
        s.blueprint_stores
    );
    for (entity, components) in &s.entities {
        let points =
            s.max_points_per_entity.get(entity).map_or(String::new(), |n| format!(", at most {n} points a frame"));
        println!(
            "{entity}: {} step(s){points}; {}",
            s.steps(entity),
            components.iter().cloned().collect::<Vec<_>>().join(", ")
        );
    }
    Ok(())
}
