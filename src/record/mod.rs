//! Rerun recording of blastwave runs: where the data goes ([`Sink`]), the recording itself
//! ([`Recorder`], one per process) and one logger per scene ([`SceneRecorder`]), which writes the
//! layout of DESIGN section 8 (a contract: entity paths, timelines and archetypes are relied on by
//! users and scripts).
//!
//! Layout, for each scene under `/<scene>/`, on the timelines `step` (sequence) and `time`
//! (simulation time as a duration in seconds):
//! `particles` (Points2D in 1D/2D, Points3D in 3D, with the fields as extra per-point components),
//! `stats/...` (Scalars), `profile/density` + `profile/density_exact` + `stats/error/l1_density`
//! where the scene has an exact solution, and the static `config` (TOML text document).
//!
//! Every log call carries its own explicit time point ([`rerun::log::PendingRow`] through
//! `RecordingStream::record_row` with `inject_time = false`), so scenes logged from different
//! threads (`blastwave compare`) never share the SDK's per-thread time cursor.
//!
//! Network sinks sit behind a bounded, non-blocking queue (see `sink.rs`): a slow or vanished
//! viewer costs dropped frames, never a stalled simulation. Every server blastwave starts binds to
//! 127.0.0.1 (DESIGN 8, security).

mod colormap;
mod error;
mod legend;
mod overlay;
mod scales;
mod scene;
mod sink;

pub mod blueprint;
pub mod decode;

use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

pub use colormap::{ColorScale, LOG_SCALE_RATIO};
pub use error::RecordError;
pub use scales::SharedScales;
pub use scene::{
    RADIUS_CAP_1D, RADIUS_CAP_2D, RADIUS_CAP_3D, RADIUS_PER_H, RADIUS_PER_H_1D, RADIUS_PER_H_3D, RADIUS_PER_H_SLICE,
    SceneRecorder,
};

use rerun::RecordingStream;
use rerun::blueprint::{Blueprint, BlueprintActivation};

/// Application id of every blastwave recording and blueprint (the viewer pairs `.rrd` and `.rbl`
/// files by it).
pub const APPLICATION_ID: &str = "blastwave";

/// Port of the viewer's gRPC server (Rerun's default, so a viewer started by hand is found).
pub const VIEWER_PORT: u16 = rerun::DEFAULT_SERVER_PORT;

/// Recording file written when no viewer is available.
pub const DEFAULT_RRD: &str = "blastwave.rrd";

/// How long a flush may wait for a network viewer before giving up (the data is then dropped).
/// A healthy local viewer takes the whole 256 MiB queue in a second or two.
const NETWORK_FLUSH_TIMEOUT: Duration = Duration::from_secs(5);

/// How long closing the recording waits for a network viewer to take the rest of the data.
const NETWORK_SHUTDOWN_TIMEOUT: Duration = Duration::from_secs(2);

/// A file flush only waits for the disk; this bound exists so that a wedged file system cannot
/// turn Ctrl-C into a hang.
const FILE_FLUSH_TIMEOUT: Duration = Duration::from_secs(600);

/// Bytes of recording data queued for a network viewer before frames are dropped: about 100
/// frames of 1e5 particles.
const NETWORK_QUEUE_BYTES: u64 = 256 * 1024 * 1024;

/// How long to wait for a TCP answer when checking that a viewer is there.
const CONNECT_CHECK_TIMEOUT: Duration = Duration::from_secs(1);

/// How long a viewer that answers on its port may take to accept the first messages (store info
/// and blueprint). Something else on that port (another server, a proxy that accepts every
/// connection) never does, and the recording falls back to a file instead of being lost.
const VIEWER_PROBE_TIMEOUT: Duration = Duration::from_secs(3);

/// How long a spawned viewer may take to open its port (it takes 1–2 s; one that cannot open a
/// window exits at once, and this is then the time before falling back to a file).
const VIEWER_START_TIMEOUT: Duration = Duration::from_secs(8);

/// Where the recording goes (the `--spawn | --connect | --save | --serve | --headless` flags).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Sink {
    /// Start a native viewer (the `rerun` binary on the PATH, bound to 127.0.0.1) and stream to it.
    Spawn,
    /// Stream to a running viewer; `None` is `rerun+http://127.0.0.1:9876/proxy`.
    Connect(Option<String>),
    /// Write an `.rrd` file.
    Save(PathBuf),
    /// Host a web viewer and a gRPC server on 127.0.0.1 (needs the `web_viewer` feature).
    Serve,
    /// Record nothing (benchmarks).
    Headless,
}

impl Sink {
    /// The default sink (DESIGN 7): spawn the viewer when a `rerun` binary is on the PATH and it
    /// can open a window, otherwise save `blastwave.rrd` in the working directory.
    ///
    /// "Can open a window" means: not under CI (`CI` set) and, on Linux and the BSDs, a `DISPLAY`
    /// or `WAYLAND_DISPLAY`. Without these a spawned viewer exits at once and the run would first
    /// wait for it to bind and then fall back to a file anyway.
    pub fn default_for_environment() -> Self {
        if find_on_path("rerun").is_some() && can_open_window() {
            Self::Spawn
        } else {
            Self::Save(PathBuf::from(DEFAULT_RRD))
        }
    }

    /// Checks what can be checked without opening anything (so before a long build): a
    /// `--connect` URL that is not a Rerun proxy URL, `--serve` without the web viewer.
    pub fn check(&self) -> Result<(), RecordError> {
        match self {
            Self::Connect(Some(url)) => parse_proxy_url(url).map(drop),
            Self::Serve if !cfg!(feature = "web_viewer") => Err(RecordError::ServeUnavailable),
            _ => Ok(()),
        }
    }

    /// The flag spelling, for messages.
    pub fn flag(&self) -> String {
        match self {
            Self::Spawn => "--spawn".to_owned(),
            Self::Connect(None) => "--connect".to_owned(),
            Self::Connect(Some(url)) => format!("--connect {url}"),
            Self::Save(path) => format!("--save {}", path.display()),
            Self::Serve => "--serve".to_owned(),
            Self::Headless => "--headless".to_owned(),
        }
    }
}

fn can_open_window() -> bool {
    if std::env::var_os("CI").is_some() {
        return false;
    }
    if cfg!(any(target_os = "macos", target_os = "windows")) {
        return true;
    }
    std::env::var_os("DISPLAY").is_some_and(|v| !v.is_empty())
        || std::env::var_os("WAYLAND_DISPLAY").is_some_and(|v| !v.is_empty())
}

/// The executable `name` in a directory of the PATH, if any.
fn find_on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX)))
        .find(|candidate| is_executable(candidate))
}

#[cfg(unix)]
fn is_executable(path: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt as _;
    std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

#[cfg(not(unix))]
fn is_executable(path: &Path) -> bool {
    path.is_file()
}

/// The field that colours the particles (`--color-by`): any field of the field table
/// ([`crate::frame::FIELDS`]); a scene that lacks it is coloured by density, with a notice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ColorBy(pub crate::frame::FieldDef);

impl ColorBy {
    /// Colour by density (the default).
    pub const DENSITY: Self = Self(crate::frame::DENSITY);

    /// The command-line and recording spelling.
    pub fn name(self) -> &'static str {
        self.0.name
    }
}

impl std::fmt::Display for ColorBy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ColorBy {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::frame::field(s)
            .map(ColorBy)
            .ok_or_else(|| format!("unknown field {s:?} (expected {})", crate::frame::field_names()))
    }
}

/// Default `--map-every`: a density map on every 10th logged frame (and the last).
pub const DEFAULT_MAP_EVERY: u64 = 10;

/// Default `--map-size`: pixels along the longer side of the density map.
pub const DEFAULT_MAP_SIZE: usize = 256;

/// One colour per scene for all of its series in `compare` (Okabe & Ito 2008, the colour-blind
/// safe palette; black left out for the dark theme).
pub const SCENE_COLORS: [[u8; 3]; 7] =
    [[230, 159, 0], [86, 180, 233], [0, 158, 115], [240, 228, 66], [0, 114, 178], [213, 94, 0], [204, 121, 167]];

/// What a scene records (the `--log-every`, `--max-points`, `--color-by`, `--map-every` and
/// `--map-size` flags, and what the scene tells the recorder about itself).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordOptions {
    /// Log every K-th step (default 1; 0 is treated as 1). See [`SceneRecorder::wants`].
    pub log_every: u64,
    /// Most particles drawn per frame (default 2 000 000); more are thinned with a fixed stride.
    /// 0 logs no point cloud at all (statistics only).
    pub max_points: usize,
    /// The field that colours the points (default density).
    pub color_by: ColorBy,
    /// Draw the density map (`map/density`, 2D and 3D scenes) on every K-th logged frame and on
    /// the last one (default [`DEFAULT_MAP_EVERY`]); 0 draws none.
    pub map_every: u64,
    /// Pixels along the longer side of the density map (default [`DEFAULT_MAP_SIZE`]).
    pub map_size: usize,
    /// The scene's kernel, which the density map interpolates with.
    pub kernel: crate::kernel::KernelKind,
    /// The scene is a blast (it has a `[blast]`): `stats/shock_radius` is logged.
    pub blast: bool,
    /// One colour for all the scene's series (`compare`: [`SCENE_COLORS`]); `None` lets the
    /// viewer colour each series.
    pub series_color: Option<[u8; 3]>,
}

impl Default for RecordOptions {
    fn default() -> Self {
        Self {
            log_every: 1,
            max_points: 2_000_000,
            color_by: ColorBy::DENSITY,
            map_every: DEFAULT_MAP_EVERY,
            map_size: DEFAULT_MAP_SIZE,
            kernel: crate::kernel::KernelKind::M4,
            blast: false,
            series_color: None,
        }
    }
}

/// Where an open recording goes, for messages.
#[derive(Debug, Clone)]
enum Target {
    Viewer(String),
    File(PathBuf),
    // Only built with the web viewer compiled in.
    #[cfg_attr(not(feature = "web_viewer"), allow(dead_code))]
    Served(String),
    Nowhere,
}

/// The recording of one blastwave process: owns the [`rerun::RecordingStream`] (application id
/// `blastwave`) and hands out a [`SceneRecorder`] per scene.
pub struct Recorder {
    stream: RecordingStream,
    target: Target,
    flush_timeout: Duration,
    dropped: Arc<sink::DropCounter>,
    closed: Arc<AtomicBool>,
    /// The framing box and colour ranges shared by the scenes of this recording.
    scales: Arc<SharedScales>,
    /// Set when a flush timed out: the viewer is stalled, and waiting for it again is pointless.
    stalled: AtomicBool,
    /// The web-viewer HTTP server, kept alive as long as the recording (`--serve`).
    /// (In a mutex only so that the recorder is `Sync` and can be shared with a Ctrl-C handler.)
    #[cfg(feature = "web_viewer")]
    _web_server: std::sync::Mutex<Option<Box<dyn std::any::Any + Send>>>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder").field("target", &self.target).finish_non_exhaustive()
    }
}

impl Recorder {
    /// Opens the recording and sends `blueprint` as its active and default layout.
    ///
    /// Errors before anything runs: an unwritable `--save` path, no viewer binary, a viewer that
    /// does not answer, a malformed `--connect` URL, `--serve` without the web viewer compiled in.
    pub fn open(sink: &Sink, blueprint: &Blueprint) -> Result<Self, RecordError> {
        let dropped = Arc::new(sink::DropCounter::default());
        let (stream, target, flush_timeout) = match sink {
            Sink::Headless => (RecordingStream::disabled(), Target::Nowhere, Duration::ZERO),
            Sink::Save(path) => (open_file(path)?, Target::File(path.clone()), FILE_FLUSH_TIMEOUT),
            Sink::Spawn => {
                let port = spawn_viewer()?;
                let url = format!("rerun+http://127.0.0.1:{port}/proxy");
                (open_grpc(&url, &dropped)?, Target::Viewer(url), NETWORK_FLUSH_TIMEOUT)
            }
            Sink::Connect(url) => {
                let url = url.clone().unwrap_or_else(|| rerun::DEFAULT_CONNECT_URL.to_owned());
                (open_grpc(&url, &dropped)?, Target::Viewer(url), NETWORK_FLUSH_TIMEOUT)
            }
            Sink::Serve => return open_served(blueprint),
        };
        if stream.is_enabled() {
            blueprint.send(&stream, activation())?;
        }
        if let Target::Viewer(url) = &target
            && stream.is_enabled()
        {
            // A TCP answer is not yet a viewer: the first messages must be taken.
            if let Err(err) = stream.flush_with_timeout(VIEWER_PROBE_TIMEOUT) {
                return Err(RecordError::ViewerUnreachable {
                    address: url.clone(),
                    reason: format!(
                        "something answers there but did not take the recording within {} s ({err})",
                        VIEWER_PROBE_TIMEOUT.as_secs()
                    ),
                });
            }
        }
        Ok(Self {
            stream,
            target,
            flush_timeout,
            dropped,
            closed: Arc::new(AtomicBool::new(false)),
            scales: Arc::default(),
            stalled: AtomicBool::new(false),
            #[cfg(feature = "web_viewer")]
            _web_server: std::sync::Mutex::new(None),
        })
    }

    /// [`Recorder::open`], but a missing or unreachable viewer (`Spawn`, `Connect`) falls back to
    /// saving `fallback` (DESIGN 5: a missing viewer is not an error). Returns the recorder and,
    /// after a fallback, the reason to print as a warning.
    pub fn open_or_save(
        sink: &Sink,
        blueprint: &Blueprint,
        fallback: &Path,
    ) -> Result<(Self, Option<RecordError>), RecordError> {
        match Self::open(sink, blueprint) {
            Ok(recorder) => Ok((recorder, None)),
            Err(
                err @ (RecordError::ViewerNotFound | RecordError::ViewerUnreachable { .. } | RecordError::Spawn(_)),
            ) => {
                let recorder = Self::open(&Sink::Save(fallback.to_path_buf()), blueprint)?;
                Ok((recorder, Some(err)))
            }
            Err(err) => Err(err),
        }
    }

    /// False for `--headless`: nothing is recorded, and the solver need not build frames.
    pub fn is_enabled(&self) -> bool {
        self.stream.is_enabled()
    }

    /// The logger of one scene; logs the static `/<name>/config` (the resolved scene as TOML) and
    /// the series styles at once. `dim` is 1, 2 or 3. Every scene of one recorder frames the same
    /// box and colours each field over the same range (fair side-by-side views).
    /// `exact` is the scene's exact solution, if it has one: the recorder draws its profile and
    /// logs the live L1 error against it.
    pub fn scene(
        &self,
        name: &str,
        dim: usize,
        config_toml: &str,
        options: RecordOptions,
        exact: Option<Box<dyn crate::reference::Exact>>,
    ) -> SceneRecorder {
        SceneRecorder::new(
            self.stream.clone(),
            Arc::clone(&self.closed),
            Arc::clone(&self.scales),
            name,
            dim,
            config_toml,
            options,
            exact,
        )
    }

    /// One line saying where the data goes, to print when the run starts.
    pub fn describe(&self) -> String {
        match &self.target {
            Target::Viewer(url) => format!("streaming to the Rerun viewer at {url}"),
            Target::File(path) => format!("recording to {}", path.display()),
            Target::Served(url) => format!("serving the web viewer at {url}"),
            Target::Nowhere => "not recording (--headless)".to_owned(),
        }
    }

    /// For a saved recording, what to print at the end: `saved to X; open it with: rerun X [L]`,
    /// where `L` is the matching `.rbl` layout file, if the caller has one.
    pub fn how_to_open(&self, blueprint_file: Option<&Path>) -> Option<String> {
        let Target::File(path) = &self.target else {
            return None;
        };
        let rrd = shell_word(&path.display().to_string());
        Some(match blueprint_file {
            Some(rbl) => {
                format!("saved to {rrd}; open it with: rerun {rrd} {}", shell_word(&rbl.display().to_string()))
            }
            // The recording carries its blueprint, so the file alone opens with the layout.
            None => format!("saved to {rrd}; open it with: rerun {rrd}"),
        })
    }

    /// If a viewer could not keep up and frames were dropped: a sentence saying how much.
    pub fn dropped(&self) -> Option<String> {
        let messages = self.dropped.messages.load(Ordering::Relaxed);
        let bytes = self.dropped.bytes.load(Ordering::Relaxed);
        (messages > 0).then(|| {
            format!("the viewer did not keep up: {messages} chunks ({:.1} MB) were not sent to it", bytes as f64 / 1e6)
        })
    }

    /// Blocks until everything logged so far is written (file) or handed to the viewer; for a
    /// network viewer at most 5 s, after which the rest is dropped. A flushed `.rrd` is readable
    /// even without the footer that [`Recorder::close`] adds, so on Ctrl-C this is enough.
    pub fn flush(&self) -> Result<(), RecordError> {
        if !self.stream.is_enabled() {
            return Ok(());
        }
        let result =
            self.stream.flush_with_timeout(self.flush_timeout).map_err(|err| RecordError::Flush(err.to_string()));
        if result.is_err() {
            self.stalled.store(true, Ordering::Relaxed);
        }
        result
    }

    /// Flushes and finishes the recording: an `.rrd` gets its footer (the chunk index that lets
    /// the viewer open large files fast); a network viewer gets at most 2 s more to take what is
    /// queued. Scenes that log afterwards log nothing. Use it at the end of a run and on Ctrl-C.
    pub fn close(self) -> Result<(), RecordError> {
        let flushed = if self.stalled.load(Ordering::Relaxed) {
            Err(RecordError::Flush("the viewer stopped taking data; the rest was dropped".to_owned()))
        } else {
            self.flush()
        };
        self.closed.store(true, Ordering::SeqCst);
        if self.stream.is_enabled() {
            // Replaces a file sink by a buffer, which drops the file sink and writes the footer;
            // a no-op for network sinks (their shutdown is bounded by the non-blocking sink).
            self.stream.finalize_deferred_sinks();
        }
        flushed
    }
}

/// The blueprint becomes the active layout and the default one for application `blastwave`.
fn activation() -> BlueprintActivation {
    BlueprintActivation { make_active: true, make_default: true }
}

/// Quotes a path for a copy-pasteable shell command when it needs it.
fn shell_word(s: &str) -> String {
    let plain = s.chars().all(|c| c.is_ascii_alphanumeric() || "/._-+:=@%,".contains(c));
    if plain && !s.is_empty() { s.to_owned() } else { format!("'{}'", s.replace('\'', r"'\''")) }
}

fn open_file(path: &Path) -> Result<RecordingStream, RecordError> {
    // The SDK creates the file at once too, but an explicit check gives the path and the OS error
    // in one clear line, before any simulation work (the CLI exits with 2 on it).
    std::fs::File::create(path).map_err(|source| RecordError::Unwritable { path: path.to_path_buf(), source })?;
    Ok(rerun::RecordingStreamBuilder::new(APPLICATION_ID).save(path)?)
}

/// Spawns (or finds) a native viewer bound to 127.0.0.1 and returns its gRPC port.
fn spawn_viewer() -> Result<u16, RecordError> {
    let executable = find_on_path("rerun").ok_or(RecordError::ViewerNotFound)?;
    let options = rerun::SpawnOptions {
        port: VIEWER_PORT,
        // Not the SDK's own wait: when the viewer fails to start (no display) it ends in a
        // `debug_assert!` in 0.36.3, which panics in debug builds. We poll below instead.
        wait_for_bind: false,
        executable_path: Some(executable.display().to_string()),
        // The viewer binds to 0.0.0.0 by default (DESIGN 8 security note).
        extra_args: vec!["--bind".to_owned(), "127.0.0.1".to_owned()],
        hide_welcome_screen: true,
        ..Default::default()
    };
    let port = rerun::spawn(&options).map_err(|err| RecordError::Spawn(err.to_string()))?.port;
    let address = SocketAddr::from(([127, 0, 0, 1], port));
    let start = std::time::Instant::now();
    loop {
        match TcpStream::connect_timeout(&address, CONNECT_CHECK_TIMEOUT) {
            Ok(_) => return Ok(port),
            Err(err) if start.elapsed() >= VIEWER_START_TIMEOUT => {
                return Err(RecordError::ViewerUnreachable {
                    address: address.to_string(),
                    reason: format!(
                        "the spawned viewer did not start listening within {} s ({err})",
                        VIEWER_START_TIMEOUT.as_secs()
                    ),
                });
            }
            Err(_) => std::thread::sleep(Duration::from_millis(100)),
        }
    }
}

/// How long a server on the viewer's port may take to answer the HTTP/2 preface.
const HTTP2_ANSWER_TIMEOUT: Duration = Duration::from_secs(2);

/// Sends the HTTP/2 client preface and an empty SETTINGS frame on `stream` and checks that the
/// first frame back is a SETTINGS frame (RFC 9113, sections 3.4 and 6.5): what every gRPC server
/// over cleartext HTTP/2 sends first, and what a listener that is not one never does.
fn answers_http2(mut stream: TcpStream) -> Result<(), String> {
    use std::io::{Read, Write};
    const PREFACE: &[u8] = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n";
    // frame header: length 0 (3 bytes), type 0x4 SETTINGS, flags 0, stream 0 (4 bytes)
    const SETTINGS: [u8; 9] = [0, 0, 0, 4, 0, 0, 0, 0, 0];
    let not_a_viewer = |why: String| {
        format!(
            "something answers there but it is not a Rerun viewer ({why} within {} s)",
            HTTP2_ANSWER_TIMEOUT.as_secs()
        )
    };
    stream.set_read_timeout(Some(HTTP2_ANSWER_TIMEOUT)).map_err(|e| e.to_string())?;
    stream.set_write_timeout(Some(HTTP2_ANSWER_TIMEOUT)).map_err(|e| e.to_string())?;
    stream.write_all(PREFACE).and_then(|()| stream.write_all(&SETTINGS)).map_err(|e| not_a_viewer(format!("{e}")))?;
    let mut header = [0u8; 9];
    stream.read_exact(&mut header).map_err(|e| not_a_viewer(format!("no HTTP/2 answer: {e}")))?;
    if header[3] != 4 {
        return Err(not_a_viewer(format!("its first HTTP/2 frame has type {} rather than SETTINGS", header[3])));
    }
    Ok(())
}

/// The proxy URI of `url`, or [`RecordError::BadUrl`].
fn parse_proxy_url(url: &str) -> Result<rerun::external::re_uri::ProxyUri, RecordError> {
    use rerun::external::re_uri::RedapUri;
    match url.parse::<RedapUri>() {
        Ok(RedapUri::Proxy(uri)) => Ok(uri),
        _ => Err(RecordError::BadUrl { url: url.to_owned() }),
    }
}

/// A recording stream to a viewer's gRPC proxy at `url`, behind the non-blocking queue.
fn open_grpc(url: &str, dropped: &Arc<sink::DropCounter>) -> Result<RecordingStream, RecordError> {
    let uri = parse_proxy_url(url)?;
    // Without a listener the gRPC client would retry for ever and buffer; say so now instead,
    // so that the caller can fall back to a file.
    let host = uri.origin.host.to_string();
    let host = host.trim_start_matches('[').trim_end_matches(']');
    let reachable = (host, uri.origin.port).to_socket_addrs().map_err(|err| err.to_string()).and_then(|mut addrs| {
        addrs
            .find_map(|a| TcpStream::connect_timeout(&a, CONNECT_CHECK_TIMEOUT).ok())
            .ok_or_else(|| "connection refused or timed out".to_owned())
    });
    // Something answering on the port is not yet a viewer (a silent listener, an HTTP/1 server):
    // over plain HTTP the gRPC server must answer the HTTP/2 preface with its SETTINGS frame.
    let reachable = reachable.and_then(|stream| match uri.origin.scheme {
        rerun::external::re_uri::Scheme::RerunHttp => answers_http2(stream),
        rerun::external::re_uri::Scheme::RerunHttps => Ok(()),
    });
    if let Err(reason) = reachable {
        return Err(RecordError::ViewerUnreachable { address: url.to_owned(), reason });
    }
    let inner = rerun::sink::GrpcSink::new(uri);
    let sink = sink::NonBlockingSink::new(
        Box::new(inner),
        NETWORK_QUEUE_BYTES,
        NETWORK_FLUSH_TIMEOUT,
        NETWORK_SHUTDOWN_TIMEOUT,
        Arc::clone(dropped),
    )
    .map_err(|err| RecordError::Spawn(format!("cannot start the viewer sink thread: {err}")))?;
    let (enabled, store_info, properties, batcher_config, batcher_hooks, _blueprint) =
        rerun::RecordingStreamBuilder::new(APPLICATION_ID).into_args();
    if !enabled {
        // RERUN=off in the environment disables logging everywhere; honour it.
        return Ok(RecordingStream::disabled());
    }
    Ok(RecordingStream::new(store_info, properties, batcher_config, batcher_hooks, Box::new(sink))?)
}

#[cfg(feature = "web_viewer")]
fn open_served(blueprint: &Blueprint) -> Result<Recorder, RecordError> {
    let grpc_url = format!("rerun+http://127.0.0.1:{VIEWER_PORT}/proxy");
    let stream = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .serve_grpc_opts(
            "127.0.0.1",
            VIEWER_PORT,
            rerun::ServerOptions {
                // The server keeps the recording for late viewers; a quarter of the RAM, then the
                // oldest frames go (static data, the config and the layout, is never dropped).
                memory_limit: rerun::MemoryLimit::from_fraction_of_total(0.25),
                ..Default::default()
            },
        )
        .map_err(|err| RecordError::Serve(err.to_string()))?;
    blueprint.send(&stream, activation())?;
    let server = rerun::serve_web_viewer(rerun::web_viewer::WebViewerConfig {
        bind_ip: "127.0.0.1".to_owned(),
        connect_to: vec![grpc_url.clone()],
        // Without a display a browser cannot open (and the attempt may print errors); the URL is
        // printed either way.
        open_browser: can_open_window(),
        ..Default::default()
    })
    .map_err(|err| RecordError::Serve(err.to_string()))?;
    let url = format!("{}?url={}", server.server_url(), grpc_url.replace('+', "%2B"));
    Ok(Recorder {
        stream,
        target: Target::Served(url),
        flush_timeout: NETWORK_FLUSH_TIMEOUT,
        dropped: Arc::new(sink::DropCounter::default()),
        closed: Arc::new(AtomicBool::new(false)),
        scales: Arc::default(),
        stalled: AtomicBool::new(false),
        _web_server: std::sync::Mutex::new(Some(Box::new(server))),
    })
}

#[cfg(not(feature = "web_viewer"))]
fn open_served(_blueprint: &Blueprint) -> Result<Recorder, RecordError> {
    Err(RecordError::ServeUnavailable)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recorder_can_be_shared_with_a_signal_handler() {
        fn assert_send_sync<T: Send + Sync>() {}
        assert_send_sync::<Recorder>();
    }

    #[test]
    fn color_by_round_trips() {
        for f in crate::frame::FIELDS {
            assert_eq!(f.name.parse::<ColorBy>(), Ok(ColorBy(*f)));
        }
        assert!("rho".parse::<ColorBy>().is_err());
    }

    #[test]
    fn unwritable_path_is_refused_before_the_run() {
        let err =
            Recorder::open(&Sink::Save(PathBuf::from("/nonexistent-dir/x.rrd")), &blueprint::single("s", 2, false))
                .expect_err("recorder: expected an error");
        assert!(matches!(err, RecordError::Unwritable { .. }), "{err}");
        assert!(err.to_string().contains("/nonexistent-dir/x.rrd"));
    }

    #[test]
    fn connecting_to_nothing_fails_fast_and_falls_back() {
        let dir = std::env::temp_dir().join(format!("bw-fallback-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("recorder test");
        let fallback = dir.join("fallback.rrd");
        // Port 9 (discard) on loopback: nothing listens there on a normal machine.
        let sink = Sink::Connect(Some("rerun+http://127.0.0.1:9/proxy".to_owned()));
        let start = std::time::Instant::now();
        let (recorder, warning) =
            Recorder::open_or_save(&sink, &blueprint::single("s", 2, false), &fallback).expect("recorder test");
        assert!(start.elapsed() < Duration::from_secs(5));
        assert!(matches!(warning, Some(RecordError::ViewerUnreachable { .. })));
        assert!(recorder.how_to_open(None).expect("recorder test").contains("fallback.rrd"));
        recorder.close().expect("recorder test");
        assert!(fallback.exists());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bad_url_is_refused() {
        let err = Recorder::open(&Sink::Connect(Some("http//nope".to_owned())), &blueprint::single("s", 2, false))
            .expect_err("recorder: expected an error");
        assert!(matches!(err, RecordError::BadUrl { .. }), "{err}");
    }

    #[test]
    fn shell_words_are_quoted_when_needed() {
        assert_eq!(shell_word("out/run.rrd"), "out/run.rrd");
        assert_eq!(shell_word("my run.rrd"), "'my run.rrd'");
    }
}
