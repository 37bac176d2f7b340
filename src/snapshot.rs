//! CSV snapshots of the particle state (contract: DESIGN 9).
//!
//! First line `# scene=<name> dim=<d> t=<time> step=<n>`, then the header
//! `id,x[,y[,z]],vx[,vy[,vz]],mass,density,pressure,h[,u]`, then one particle a row, by id. The
//! columns after `mass` are the snapshot fields of the field table ([`crate::frame::FIELDS`]).

use std::io::Write;

use crate::frame::Frame;

/// The CSV header of `frame`: id, the positions and velocities of its dimension, mass, then the
/// snapshot fields it has, in the field table's order.
pub fn header(frame: &Frame) -> String {
    let axes = ["x", "y", "z"];
    let d = frame.dim;
    let mut cols = vec!["id".to_string()];
    cols.extend(axes[..d].iter().map(|a| a.to_string()));
    cols.extend(axes[..d].iter().map(|a| format!("v{a}")));
    cols.push("mass".into());
    cols.extend(frame.columns.iter().filter(|c| c.field.in_snapshot).map(|c| c.field.name.to_string()));
    cols.join(",")
}

/// Writes the snapshot of `frame` (scene `scene`) to `w`, one row a particle in order of id.
pub fn write(w: &mut dyn Write, scene: &str, frame: &Frame) -> std::io::Result<()> {
    let d = frame.dim;
    let (time, step) = (frame.time(), frame.step());
    writeln!(w, "# scene={scene} dim={d} t={time} step={step}")?;
    writeln!(w, "{}", header(frame))?;
    let mut order: Vec<usize> = (0..frame.len()).collect();
    order.sort_unstable_by_key(|&i| frame.ids[i]);
    let columns: Vec<&[f64]> =
        frame.columns.iter().filter(|c| c.field.in_snapshot).map(|c| c.values.as_slice()).collect();
    let mut line = String::new();
    for i in order {
        use std::fmt::Write as _;
        line.clear();
        let _ = write!(line, "{}", frame.ids[i]);
        for k in 0..d {
            let _ = write!(line, ",{}", frame.positions[i][k]);
        }
        for k in 0..d {
            let _ = write!(line, ",{}", frame.velocities[i][k]);
        }
        let _ = write!(line, ",{}", frame.masses[i]);
        for c in &columns {
            let _ = write!(line, ",{}", c[i]);
        }
        writeln!(w, "{line}")?;
    }
    Ok(())
}

/// Writes the snapshot of `frame` to `path` atomically: to a temporary file beside it, renamed
/// over `path` only once complete, so a failed write leaves no partial file and any previous
/// snapshot intact.
pub fn write_file(path: &std::path::Path, scene: &str, frame: &Frame) -> std::io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "snapshot".into());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut file = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        write(&mut file, scene, frame)?;
        file.flush()?;
        file.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// A snapshot read back (for tests and analysis): the comment fields and the rows.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Scene name.
    pub scene: String,
    /// Dimension.
    pub dim: usize,
    /// Time.
    pub time: f64,
    /// Step.
    pub step: u64,
    /// Column names.
    pub columns: Vec<String>,
    /// Rows of values (id included as a float).
    pub rows: Vec<Vec<f64>>,
}

impl Snapshot {
    /// Parses snapshot text; `None` if it is not one.
    pub fn parse(text: &str) -> Option<Snapshot> {
        let mut lines = text.lines();
        let meta = lines.next()?.strip_prefix("# ")?;
        let field =
            |k: &str| meta.split_whitespace().find_map(|kv| kv.strip_prefix(&format!("{k}=")[..]).map(str::to_string));
        let columns: Vec<String> = lines.next()?.split(',').map(str::to_string).collect();
        let rows: Option<Vec<Vec<f64>>> =
            lines.map(|l| l.split(',').map(|v| v.parse::<f64>().ok()).collect()).collect();
        Some(Snapshot {
            scene: field("scene")?,
            dim: field("dim")?.parse().ok()?,
            time: field("t")?.parse().ok()?,
            step: field("step")?.parse().ok()?,
            columns,
            rows: rows?,
        })
    }
    /// The values of column `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}
