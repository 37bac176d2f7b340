//! Checkpoints: the complete evolving state of a run in one file, from which `blastwave resume`
//! continues with the same bits as a run that never stopped (DESIGN 5).
//!
//! The file is a fixed header and a payload:
//!
//! | bytes | what |
//! |---|---|
//! | 8 | the magic `BWCKPT\r\n` plus a zero byte |
//! | 4 | the format version ([`FORMAT_VERSION`]), little-endian |
//! | 8 | the payload's length in bytes, little-endian |
//! | 8 | the 64-bit FNV-1a hash of the payload, little-endian |
//! | … | the payload: the resolved scene as TOML, the writing blastwave's version and the solver's [`State`], encoded by [`crate::codec`] |
//!
//! A file that is truncated, corrupted (its hash does not match) or of another format version
//! is refused with a one-line reason ([`Error::Input`], exit 2). A checkpoint is written to a
//! temporary file beside its target and renamed over it once complete, so an interrupted write
//! leaves the previous checkpoint intact.
//!
//! [`Writer`] is the observer that writes one every K steps or every S seconds of wall time;
//! the caller writes the last one when a signal stops the run.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::codec;
use crate::driver::Observer;
use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::scene::Scene;
use crate::solver::{Sim, State};

/// The first bytes of every checkpoint.
pub const MAGIC: [u8; 8] = *b"BWCKPT\r\n";

/// The version of the file format this blastwave reads and writes; any change to the header,
/// the payload or the solver's state that old files would not decode to the same thing raises it.
pub const FORMAT_VERSION: u32 = 3;

/// Bytes of the header: magic, version, payload length, hash.
pub const HEADER_LEN: usize = 8 + 4 + 8 + 8;

/// The 64-bit FNV-1a hash of `bytes` (Fowler, Noll, Vo): detects a flipped or lost byte.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes.iter().fold(OFFSET, |h, &b| (h ^ b as u64).wrapping_mul(PRIME))
}

/// What a checkpoint holds: the resolved scene and the solver's state.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// The scene being run (with every override and flag already applied).
    pub scene: Scene,
    /// The version of the blastwave that wrote it.
    pub written_by: String,
    /// The solver's state.
    pub state: State,
}

/// The payload of the file.
#[derive(Serialize, Deserialize)]
struct Payload {
    scene_toml: String,
    written_by: String,
    state: State,
}

/// The file of `scene` in `state`: header and payload.
pub fn encode(scene: &Scene, state: &State) -> Result<Vec<u8>> {
    let payload = codec::encode(&Payload {
        scene_toml: scene.to_toml(),
        written_by: env!("CARGO_PKG_VERSION").to_owned(),
        state: state.clone(),
    })?;
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv1a64(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    Ok(out)
}

/// The checkpoint in `bytes`, or why it is refused (one line, [`Error::Input`]).
pub fn decode(bytes: &[u8]) -> Result<Checkpoint> {
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        return Err(Error::input("not a blastwave checkpoint (its first bytes are not BWCKPT)"));
    }
    if bytes.len() < HEADER_LEN {
        return Err(Error::input(format!(
            "truncated: {} bytes, shorter than the {HEADER_LEN}-byte header",
            bytes.len()
        )));
    }
    let u32_at = |k: usize| u32::from_le_bytes(bytes[k..k + 4].try_into().unwrap_or_default());
    let u64_at = |k: usize| u64::from_le_bytes(bytes[k..k + 8].try_into().unwrap_or_default());
    let version = u32_at(8);
    if version != FORMAT_VERSION {
        return Err(Error::input(format!(
            "format version {version}, but this blastwave ({}) reads version {FORMAT_VERSION} only",
            env!("CARGO_PKG_VERSION")
        )));
    }
    let (len, hash) = (u64_at(12), u64_at(20));
    let payload = &bytes[HEADER_LEN..];
    if (payload.len() as u64) < len {
        return Err(Error::input(format!("truncated: {} of its {len} bytes of state", payload.len())));
    }
    if payload.len() as u64 > len {
        return Err(Error::input(format!(
            "corrupted: {} bytes after the {len} bytes of state its header announces",
            payload.len() as u64 - len
        )));
    }
    if fnv1a64(payload) != hash {
        return Err(Error::input("corrupted: its checksum does not match its contents"));
    }
    let p: Payload = codec::decode(payload, "its state")?;
    let scene = Scene::from_toml(&p.scene_toml, "its scene")?;
    Ok(Checkpoint { scene, written_by: p.written_by, state: p.state })
}

/// Reads the checkpoint at `path`; every refusal names the file (bad input, exit 2).
pub fn read_file(path: &Path) -> Result<Checkpoint> {
    let bytes = std::fs::read(path).map_err(|e| Error::input(format!("checkpoint {}: {e}", path.display())))?;
    decode(&bytes).map_err(|e| Error::input(format!("checkpoint {}: {e}", path.display())))
}

/// Writes the checkpoint of `scene` in `state` to `path` atomically: to a temporary file beside
/// it, synced, then renamed over `path`, so a failed write leaves no partial file and the
/// previous checkpoint intact. Returns the bytes written.
pub fn write_file(path: &Path, scene: &Scene, state: &State) -> Result<u64> {
    let io = |source| Error::Io { context: format!("writing checkpoint {}", path.display()), source };
    let bytes = encode(scene, state)?;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "checkpoint".into());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(&bytes)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(bytes.len() as u64)
}

/// How often a [`Writer`] writes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cadence {
    /// Every this many steps (counted from step 0 of the run, not from a resume).
    Steps(u64),
    /// Whenever this much wall time has passed since the last checkpoint (or the start).
    Wall(Duration),
}

/// The wall time between checkpoints when no cadence is given: 10 minutes.
pub const DEFAULT_WALL: Duration = Duration::from_secs(600);

/// The observer that keeps a checkpoint file up to date: it writes at its cadence and at the end
/// of the run; [`Writer::write`] writes one at once (after a signal).
#[derive(Debug)]
pub struct Writer {
    path: PathBuf,
    cadence: Cadence,
    /// The step the run started at (its state is never due).
    start: u64,
    /// The step of the state in the file, if it holds one of this run.
    in_file: Option<u64>,
    last_wall: Instant,
    /// Checkpoints written, the size of the last (bytes) and their total wall time (seconds).
    written: u64,
    bytes: u64,
    seconds: f64,
}

impl Writer {
    /// A writer of `path` for a run starting at step `start`; `in_file` is the step of the state
    /// the file holds already (a run resumed from that same file), written again only if asked.
    pub fn new(path: impl Into<PathBuf>, cadence: Cadence, start: u64, in_file: Option<u64>) -> Self {
        Writer {
            path: path.into(),
            cadence,
            start,
            in_file,
            last_wall: Instant::now(),
            written: 0,
            bytes: 0,
            seconds: 0.0,
        }
    }

    /// The file written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Checkpoints written so far, the size of the last (bytes) and the mean write time (seconds).
    pub fn stats(&self) -> (u64, u64, f64) {
        (self.written, self.bytes, if self.written > 0 { self.seconds / self.written as f64 } else { 0.0 })
    }

    /// The step of the state in the file, if it holds one of this run.
    pub fn in_file(&self) -> Option<u64> {
        self.in_file
    }

    /// Writes the checkpoint of `sim` now, unless the file holds its step already.
    pub fn write(&mut self, sim: &dyn Sim) -> Result<()> {
        if self.in_file == Some(sim.steps()) {
            return Ok(());
        }
        let started = Instant::now();
        self.bytes = write_file(&self.path, sim.scene(), &sim.save_state()?)?;
        self.seconds += started.elapsed().as_secs_f64();
        self.written += 1;
        self.in_file = Some(sim.steps());
        self.last_wall = Instant::now();
        Ok(())
    }

    fn due(&self, sim: &dyn Sim) -> bool {
        sim.steps() > self.start
            && (sim.finished()
                || match self.cadence {
                    Cadence::Steps(k) => k > 0 && sim.steps().is_multiple_of(k),
                    Cadence::Wall(d) => self.last_wall.elapsed() >= d,
                })
    }
}

impl Observer for Writer {
    fn observe(&mut self, sim: &dyn Sim, _frame: Option<&Frame>) -> Result<()> {
        if self.due(sim) { self.write(sim) } else { Ok(()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_the_published_values() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn something_else_is_not_a_checkpoint() {
        match decode(b"name = 'x'\n") {
            Err(Error::Input(m)) => assert!(m.contains("not a blastwave checkpoint"), "{m}"),
            other => panic!("{other:?}"),
        }
        match decode(&MAGIC) {
            Err(Error::Input(m)) => assert!(m.starts_with("truncated"), "{m}"),
            other => panic!("{other:?}"),
        }
    }
}
