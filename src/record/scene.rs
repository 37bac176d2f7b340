//! The logger of one scene: turns a [`Frame`] into the entities of DESIGN section 8.
//!
//! Besides the contract entities it logs what makes the views explain themselves:
//! - `view_extent`: the box every view of the scene frames (the cloud's extent, rounded to nice
//!   numbers and shared by every scene of the recording, see `scales.rs`), drawn as a faint
//!   outline, so that the whole cloud is in view at every step and `compare` shows all scenes at
//!   one physical scale;
//! - `legend`: the colour scale (field, colormap, ticked range) as an image, for a view of its
//!   own next to the particles; `map/legend` the same under the density map;
//! - `slice` (3D): the particles within their support of z = 0, as 2D points in the plane;
//! - `map/density` (2D, 3D): the SPH density on a pixel grid over the framed box (3D: its
//!   cross-section z = 0), colour-mapped, every K-th logged frame and at the last one;
//! - `profile/{density,velocity,pressure}` with `_exact` curves and `profile/axes/<q>` (axis
//!   lines, ticks and labelled tick values) where the scene has an exact solution;
//! - `stats/shock_radius` (+ `_exact`) for blasts;
//! - `stats/timebins` (BarChart: bar k counts the particles stepping with dt_max / 2^k) and
//!   `stats/active_fraction` under individual stepping;
//! - `exact/outline`, `stats/axes/<k>` (+ `axes_exact`), `stats/shock_radius_measured`, the
//!   periodic box `boundary` and the units in the series names: see `overlay.rs`.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use rerun::external::arrow::array::{ArrayRef, Float32Array, StringArray, UInt32Array};
use rerun::external::re_log_types::{EntityPath, EntityPathPart};
use rerun::log::PendingRow;
use rerun::{AsComponents, RecordingStream, TimeCell, TimePoint};

use super::colormap::{ColorScale, Colormap};
use super::overlay::{Overlay, stat_quantity};
use super::scales::{self, SharedScales};
use super::{RecordError, RecordOptions, legend};
use crate::analysis::{self, Aabb};
use crate::frame::{self, Frame};
use crate::reference::{self, Exact, ExactState};
use crate::scene::units::Quantity as Unit;

/// Point radius as a fraction of the smoothing length in 2D (dimensionless).
///
/// At hfact = 1.2 the mean particle spacing is h / 1.2 = 0.83 h, so discs of radius 0.4 h just
/// touch their neighbours: the cloud reads as a continuous fluid, dense regions (small h) as fine
/// grain. At the rarefied edge the discs are capped by [`RADIUS_CAP_2D`].
pub const RADIUS_PER_H: f32 = 0.4;

/// Point radius as a fraction of h in 1D (dimensionless). A chain of touching discs along a line
/// is a hairline at any useful zoom; discs of radius h overlap into a continuous bar whose
/// thickness shows h, thin in the dense gas and thick where it rarefies (up to [`RADIUS_CAP_1D`]).
pub const RADIUS_PER_H_1D: f32 = 1.0;

/// Point radius as a fraction of h in 3D (dimensionless). Touching opaque spheres would make the
/// outer shell a closed surface and hide the whole interior; at a quarter of h (about 0.3 of the
/// spacing) the cloud stays porous and the colours of the core show through.
pub const RADIUS_PER_H_3D: f32 = 0.25;

/// Largest 1D point radius as a fraction of the line's length (dimensionless): the free ends of a
/// tube rarefy, and discs of radius h there would grow into blobs taller than the view.
pub const RADIUS_CAP_1D: f32 = 0.015;

/// Largest 2D point radius as a fraction of the framed box's largest side (dimensionless):
/// 0.8 % is 4 pixels in a 500-pixel view. Without it the thin outer particles of an expanding
/// cloud (h grows as rho^(-1/d)) become discs that cover the view.
pub const RADIUS_CAP_2D: f32 = 0.008;

/// Largest 3D point radius as a fraction of the framed box's largest side (dimensionless). At
/// 0.4 % the outer shell of cloud-3d is a haze of small spheres instead of a wall of large ones
/// around the camera.
pub const RADIUS_CAP_3D: f32 = 0.004;

/// Point radius in the 3D slice as a fraction of h (dimensionless): the particles of about four
/// lattice layers project onto the plane, so they are drawn smaller than in a 2D scene.
pub const RADIUS_PER_H_SLICE: f32 = 0.3;

/// Profile points and the exact curve are drawn at a fixed on-screen size (UI points), since r
/// and rho have unrelated units and a scene-unit radius would be meaningless there.
const PROFILE_POINT_RADIUS_UI: f32 = 1.5;
const PROFILE_LINE_RADIUS_UI: f32 = 1.0;
const PROFILE_POINT_COLOR: [u8; 3] = [70, 130, 180];
const PROFILE_EXACT_COLOR: [u8; 3] = [220, 50, 47];
const AXIS_COLOR: [u8; 3] = [140, 140, 140];
/// Mid grey: readable on the dark theme and on the light one a browser may pick.
const AXIS_LABEL_COLOR: [u8; 3] = [150, 150, 150];
const AXIS_LINE_RADIUS_UI: f32 = 0.5;

/// The framing outline: faint, so that it reads as a frame and not as data.
const EXTENT_COLOR: [u8; 4] = [120, 120, 120, 110];
const EXTENT_LINE_RADIUS_UI: f32 = 0.5;

/// Points on the exact profile curve.
const PROFILE_POINTS: usize = 400;

/// Most particles drawn in each profile (more are thinned with a fixed stride): three profiles
/// of 1e5 points would cost as much as the point cloud itself.
const PROFILE_MAX_POINTS: usize = 20_000;

/// Width over height of a profile curve as displayed (dimensionless; the profile panes of the
/// single-scene layout are about twice as wide as tall).
const PROFILE_ASPECT: f64 = 2.0;

/// Width over height of the region a 1D scene's particle view frames (dimensionless).
pub(super) const LINE_ASPECT: f64 = 4.0;

/// Gap between the density map and its legend (map pixels).
const MAP_LEGEND_GAP: f32 = 6.0;

/// Media type of the `config` text document (IANA `application/toml`); the viewer shows any
/// non-markdown document as plain text.
const TOML_MEDIA_TYPE: &str = "application/toml";

/// The statistics, in DESIGN 8 order: (path under `stats/`, value).
fn stats_of(d: &crate::frame::Diagnostics) -> [(&'static str, f64); 12] {
    [
        ("dt", d.dt),
        ("energy/kinetic", d.kinetic),
        ("energy/internal", d.internal),
        ("energy/total", d.total),
        ("momentum", d.momentum),
        ("angular_momentum", d.angular_momentum),
        ("density/min", d.density_min),
        ("density/max", d.density_max),
        ("h/min", d.h_min),
        ("h/max", d.h_max),
        ("neighbours/mean", d.neighbours_mean),
        ("front_radius", d.front_radius),
    ]
}

/// A profile: a particle quantity against the coordinate, with its exact curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Quantity {
    Density,
    Velocity,
    Pressure,
}

impl Quantity {
    const ALL: [Quantity; 3] = [Quantity::Density, Quantity::Velocity, Quantity::Pressure];

    /// The entity name under `profile/` (and `profile/axes/`).
    fn rel(self) -> &'static str {
        match self {
            Quantity::Density => "density",
            Quantity::Velocity => "velocity",
            Quantity::Pressure => "pressure",
        }
    }

    fn exact(self, s: ExactState) -> f64 {
        match self {
            Quantity::Density => s.density,
            Quantity::Velocity => s.velocity,
            Quantity::Pressure => s.pressure,
        }
    }
}

/// Entity paths of one profile.
struct ProfilePaths {
    points: EntityPath,
    exact: EntityPath,
    axes: EntityPath,
    axes_lines: EntityPath,
    axes_labels: EntityPath,
}

/// Entity paths of one scene, built once.
struct Paths {
    config: EntityPath,
    particles: EntityPath,
    view_extent: EntityPath,
    legend: EntityPath,
    slice: EntityPath,
    slice_extent: EntityPath,
    map: EntityPath,
    map_legend: EntityPath,
    profile_extent: EntityPath,
    stats: Vec<EntityPath>,
    l1_density: EntityPath,
    shock_radius: EntityPath,
    shock_radius_exact: EntityPath,
    timebins: EntityPath,
    active_fraction: EntityPath,
    profiles: Vec<ProfilePaths>,
}

impl Paths {
    /// `/<scene>/<rel>`, built from parts, so that any scene name (spaces, slashes from a file
    /// name) is one properly escaped path component.
    fn under(scene: &str, rel: &str) -> EntityPath {
        let mut parts = vec![EntityPathPart::new(scene)];
        parts.extend(rel.split('/').map(EntityPathPart::new));
        EntityPath::new(parts)
    }

    fn new(scene: &str) -> Self {
        let under = |rel: &str| Self::under(scene, rel);
        let stats = stats_of(&Default::default()).iter().map(|(rel, _)| under(&format!("stats/{rel}"))).collect();
        let profiles = Quantity::ALL
            .iter()
            .map(|q| ProfilePaths {
                points: under(&format!("profile/{}", q.rel())),
                exact: under(&format!("profile/{}_exact", q.rel())),
                axes: under(&format!("profile/axes/{}", q.rel())),
                axes_lines: under(&format!("profile/axes/{}/lines", q.rel())),
                axes_labels: under(&format!("profile/axes/{}/labels", q.rel())),
            })
            .collect();
        Self {
            config: under("config"),
            particles: under("particles"),
            view_extent: under("view_extent"),
            legend: under("legend"),
            slice: under("slice"),
            slice_extent: under("slice/view_extent"),
            map: under("map/density"),
            map_legend: under("map/legend"),
            profile_extent: under("profile/view_extent"),
            stats,
            l1_density: under("stats/error/l1_density"),
            shock_radius: under("stats/shock_radius"),
            shock_radius_exact: under("stats/shock_radius_exact"),
            timebins: under("stats/timebins"),
            active_fraction: under("stats/active_fraction"),
            profiles,
        }
    }
}

/// What the scale-dependent entities were last drawn with, to skip needless re-logging.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Drawn {
    frame_box: Aabb,
    scale: ColorScale,
    map_scale: Option<ColorScale>,
}

/// Why a frame is logged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    /// An ordinary step.
    Step,
    /// The last step of the run: the map is drawn whatever the cadence.
    Last,
    /// The last step again, only its scale-dependent entities, after the shared scales moved.
    Refresh,
}

/// Logs the frames of one scene under `/<scene>/`. `Send`: each scene of `blastwave compare` may
/// log from its own thread into the same recording (every row carries its own time point).
pub struct SceneRecorder {
    stream: RecordingStream,
    closed: Arc<AtomicBool>,
    name: String,
    dim: usize,
    options: RecordOptions,
    colormap: Colormap,
    paths: Paths,
    stride: usize,
    notices: Vec<String>,
    warned_missing_field: bool,
    error_started: bool,
    /// Whether the active-fraction series has been styled (its first value, individual stepping).
    bins_started: bool,
    /// The scene's exact solution, for the profile curve and the live L1 error.
    exact: Option<Box<dyn Exact>>,
    /// Boxes and colour ranges shared with the other scenes of the recording.
    scales: Arc<SharedScales>,
    scene_index: usize,
    /// Frames logged so far (the map is drawn on every `map_every`-th).
    logged: u64,
    /// The legends last logged (title and scale), to log a new one only when it changes.
    legend_drawn: Option<(String, ColorScale)>,
    map_legend_drawn: Option<(String, ColorScale, [usize; 2])>,
    /// Scales of the last logged frame.
    drawn: Option<Drawn>,
    /// The outline, semi-axes, measured radii and units (`overlay.rs`).
    overlay: Overlay,
}

impl std::fmt::Debug for SceneRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SceneRecorder")
            .field("name", &self.name)
            .field("dim", &self.dim)
            .field("options", &self.options)
            .finish_non_exhaustive()
    }
}

impl SceneRecorder {
    pub(super) fn new(
        stream: RecordingStream,
        closed: Arc<AtomicBool>,
        scales: Arc<SharedScales>,
        name: &str,
        dim: usize,
        config_toml: &str,
        options: RecordOptions,
        exact: Option<Box<dyn Exact>>,
    ) -> Self {
        let scene_index = scales.register();
        let overlay = Overlay::new(name, dim, config_toml, |rel| Paths::under(name, rel));
        let recorder = Self {
            paths: Paths::new(name),
            stream,
            closed,
            name: name.to_owned(),
            dim,
            options,
            colormap: Colormap::viridis(),
            stride: 1,
            notices: Vec::new(),
            warned_missing_field: false,
            error_started: false,
            bins_started: false,
            exact,
            scales,
            scene_index,
            logged: 0,
            legend_drawn: None,
            map_legend_drawn: None,
            drawn: None,
            overlay,
        };
        if recorder.stream.is_enabled() {
            recorder.log_statics(config_toml);
        }
        recorder
    }

    fn series_style(&self, name: String) -> rerun::SeriesLines {
        let style = rerun::SeriesLines::new().with_names([name]);
        match self.options.series_color {
            Some(c) => style.with_colors([rerun::Color::from(c)]),
            None => style,
        }
    }

    fn log_statics(&self, config_toml: &str) {
        let config = rerun::TextDocument::new(config_toml).with_media_type(rerun::MediaType::from(TOML_MEDIA_TYPE));
        self.row(self.paths.config.clone(), TimePoint::default(), &[&config]);
        // Rerun's 2D views put y downwards (image convention). A static mirror transform on the
        // 2D entities shows physical y (and the profile's rho) upwards; the logged positions
        // stay the true values, which is what hovering and read-back see.
        let flip_y = rerun::Transform3D::from_scale([1.0, -1.0, 1.0]);
        if self.dim <= 2 {
            self.row(self.paths.particles.clone(), TimePoint::default(), &[&flip_y]);
        }
        if self.dim == 2 {
            self.row(self.paths.view_extent.clone(), TimePoint::default(), &[&flip_y]);
        }
        if self.dim == 3 {
            // The slice's outline is its child and inherits the mirror.
            self.row(self.paths.slice.clone(), TimePoint::default(), &[&flip_y]);
        }
        // Legend names carry the scene so that the overlaid series of `compare` stay apart.
        // With `[units]`, each name ends with its unit: `trinity-3d dt [s]`.
        for ((rel, _), path) in stats_of(&Default::default()).iter().zip(&self.paths.stats) {
            let style = self.series_style(self.overlay.series_name(rel, stat_quantity(rel)));
            self.row(path.clone(), TimePoint::default(), &[&style]);
        }
        if self.options.blast {
            let style = self.series_style(self.overlay.series_name("shock_radius", Unit::Length));
            self.row(self.paths.shock_radius.clone(), TimePoint::default(), &[&style]);
            if self.exact.is_some() {
                // The exact radius as markers in the same colour: one colour per scene.
                let mut points = rerun::SeriesPoints::new()
                    .with_names([self.overlay.series_name("shock_radius (exact)", Unit::Length)])
                    .with_marker_sizes([2.0]);
                if let Some(c) = self.options.series_color {
                    points = points.with_colors([rerun::Color::from(c)]);
                }
                self.row(self.paths.shock_radius_exact.clone(), TimePoint::default(), &[&points]);
            }
        }
        let row = |path, time, parts: &[&dyn AsComponents]| self.row(path, time, parts);
        self.overlay.log_statics(self.exact.as_deref(), self.options.blast, self.options.series_color, &row, |name| {
            self.series_style(name)
        });
    }

    /// Whether `step` is one to log (every `log_every`-th, step 0 included) — so that the solver
    /// builds a [`Frame`] only then. Always false when nothing is recorded (`--headless`).
    pub fn wants(&self, step: u64) -> bool {
        self.stream.is_enabled() && step.is_multiple_of(self.options.log_every.max(1))
    }

    /// The scene name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Messages for the user that arose while logging (decimation, a colour field the scene
    /// lacks), each returned once.
    pub fn take_notices(&mut self) -> Vec<String> {
        std::mem::take(&mut self.notices)
    }

    /// The display stride of the last logged frame: 1 when every particle is drawn, k when only
    /// every k-th is (the particle count exceeded `max_points`).
    pub fn display_stride(&self) -> usize {
        self.stride
    }

    /// Logs one frame on the timelines `step` and `time`: the particles (and slice, legend,
    /// framing box, and on every `map_every`-th logged frame the density map), the statistics
    /// and, where the scene has an exact solution, the profiles. Does nothing after
    /// [`super::Recorder::close`] or when recording is disabled. Fails only on a frame
    /// inconsistent with the scene.
    pub fn log(&mut self, frame: &Frame) -> Result<(), RecordError> {
        self.log_as(frame, Mode::Step)
    }

    /// [`SceneRecorder::log`] for the last frame of the run: the density map is drawn whatever
    /// the cadence, so that the final state has one.
    pub fn log_last(&mut self, frame: &Frame) -> Result<(), RecordError> {
        self.log_as(frame, Mode::Last)
    }

    /// Draws the last frame's views again if the scales shared with the other scenes have moved
    /// since it was logged (call it for every scene once all have finished: `compare` then ends
    /// with every view at one scale and colour range). Returns whether anything was logged.
    pub fn refresh(&mut self, frame: &Frame) -> Result<bool, RecordError> {
        let before = self.drawn;
        self.log_as(frame, Mode::Refresh)?;
        Ok(self.drawn != before)
    }

    fn log_as(&mut self, frame: &Frame, mode: Mode) -> Result<(), RecordError> {
        if !self.stream.is_enabled() || self.closed.load(Ordering::Relaxed) {
            return Ok(());
        }
        self.check(frame)?;
        let d = &frame.diagnostics;
        let mut time = TimePoint::default();
        time.insert_cell("step", TimeCell::from_sequence(d.step as i64));
        let nanos = (d.time * 1e9).round();
        if nanos.is_finite() {
            // The saturating cast keeps absurd times representable instead of panicking.
            time.insert_cell("time", TimeCell::from_duration_nanos(nanos as i64));
        }

        let map_due = match mode {
            Mode::Step => self.options.map_every > 0 && self.logged.is_multiple_of(self.options.map_every),
            Mode::Last => self.options.map_every > 0,
            // Redrawn only if the last log had one (the last frame always does).
            Mode::Refresh => self.options.map_every > 0,
        };
        if mode != Mode::Refresh {
            self.logged += 1;
        }
        self.log_views(frame, &time, map_due, mode);
        if mode == Mode::Refresh {
            return Ok(());
        }

        for ((_, value), path) in stats_of(d).iter().zip(&self.paths.stats) {
            self.row(path.clone(), time.clone(), &[&rerun::Scalars::single(*value)]);
        }
        if self.options.blast {
            if let Some(r) = analysis::shock::shock_radius(frame) {
                self.row(self.paths.shock_radius.clone(), time.clone(), &[&rerun::Scalars::single(r)]);
            }
            if let Some(r) = self.exact.as_deref().and_then(|e| e.front(frame.time())) {
                self.row(self.paths.shock_radius_exact.clone(), time.clone(), &[&rerun::Scalars::single(r)]);
            }
        }
        if !frame.timebins.is_empty() {
            // individual stepping: bar k is the particles stepping with dt_max / 2^k
            let bins: Vec<i64> = frame.timebins.iter().map(|&c| c as i64).collect();
            self.row(self.paths.timebins.clone(), time.clone(), &[&rerun::BarChart::new(bins.as_slice())]);
            if !self.bins_started {
                self.bins_started = true;
                let style = self.series_style(format!("{} active_fraction", self.name));
                self.row(self.paths.active_fraction.clone(), TimePoint::default(), &[&style]);
            }
            let active = rerun::Scalars::single(d.active_fraction);
            self.row(self.paths.active_fraction.clone(), time.clone(), &[&active]);
        }
        {
            let (stream, exact) = (&self.stream, self.exact.as_deref());
            let row = |path, time, parts: &[&dyn AsComponents]| row_on(stream, path, time, parts);
            self.overlay.log(exact, self.options.blast, frame, &time, &row);
        }
        let Some(exact) = self.exact.as_deref() else { return Ok(()) };
        if let Some(l1) = reference::l1_density(exact, frame) {
            if !self.error_started {
                // Styled with the first value only, so that scenes without an exact solution
                // get no `stats/error/` entity.
                self.error_started = true;
                let style = self.series_style(format!("{} error/l1_density", self.name));
                self.row(self.paths.l1_density.clone(), TimePoint::default(), &[&style]);
            }
            self.row(self.paths.l1_density.clone(), time.clone(), &[&rerun::Scalars::single(l1)]);
        }
        self.log_profiles(exact, frame, &time);
        Ok(())
    }

    fn check(&self, frame: &Frame) -> Result<(), RecordError> {
        let bad = |reason: String| RecordError::BadFrame { scene: self.name.clone(), reason };
        if frame.dim != self.dim {
            return Err(bad(format!("frame is {}D, scene is {}D", frame.dim, self.dim)));
        }
        if !(1..=3).contains(&frame.dim) {
            return Err(bad(format!("dimension {} is not 1, 2 or 3", frame.dim)));
        }
        let n = frame.positions.len();
        for (name, len) in
            [("ids", frame.ids.len()), ("velocities", frame.velocities.len()), ("masses", frame.masses.len())]
        {
            if len != n {
                return Err(bad(format!("{name} has {len} values for {n} particles")));
            }
        }
        for c in &frame.columns {
            if c.values.len() != n {
                return Err(bad(format!("{} has {} values for {n} particles", c.field.name, c.values.len())));
            }
        }
        if frame.values(frame::H.name).is_none() {
            return Err(bad("the frame has no smoothing lengths".to_owned()));
        }
        Ok(())
    }

    /// The field the points are coloured by, and its values (density if the scene lacks it).
    fn color_field<'f>(&mut self, frame: &'f Frame) -> (&'static str, &'f [f64]) {
        let wanted = self.options.color_by;
        match frame.values(wanted.name()) {
            Some(v) => (wanted.0.name, v),
            None => {
                if !self.warned_missing_field {
                    self.warned_missing_field = true;
                    self.notices
                        .push(format!("{}: the scene has no field {}; colouring by density", self.name, wanted));
                }
                (frame::DENSITY.name, frame.density())
            }
        }
    }

    /// The particle view, slice, legend, framing box and map: everything that depends on the
    /// shared box and colour range.
    fn log_views(&mut self, frame: &Frame, time: &TimePoint, map_due: bool, mode: Mode) {
        let (field, values) = self.color_field(frame);
        // The range comes from every particle, not only the drawn ones, so that thinning does not
        // shift the colours.
        let scale = self.scales.color_scale(self.scene_index, field, ColorScale::fit(values));
        let own_box = Aabb::of(frame).unwrap_or(Aabb { min: [-1.0; 3], max: [1.0; 3] });
        let frame_box = self.scales.frame_box(self.scene_index, own_box);
        let map_wanted = map_due && self.dim >= 2 && self.options.map_size > 0;
        let map_scale = map_wanted.then(|| {
            if field == frame::DENSITY.name {
                scale
            } else {
                self.scales.color_scale(self.scene_index, frame::DENSITY.name, ColorScale::fit(frame.density()))
            }
        });
        let now = Drawn { frame_box, scale, map_scale };
        if mode == Mode::Refresh && self.drawn == Some(now) {
            return;
        }
        self.drawn = Some(now);

        self.log_extent(frame, &frame_box, time);
        if self.options.max_points > 0 {
            self.log_particles(frame, field, values, &scale, &frame_box, time);
        }
        if self.dim == 3 {
            self.log_slice(frame, values, &scale, &frame_box, time);
        }
        let view = match self.dim {
            1 => scales::label(frame_box.size(0)),
            _ => format!("{} x {}", scales::label(frame_box.size(0)), scales::label(frame_box.size(1))),
        };
        let title = format!("{field} ({}, {} scale)    view {view}", self.colormap.name(), scale.kind());
        if self.legend_drawn.as_ref() != Some(&(title.clone(), scale))
            && let Some(image) = self.legend_image(&title, &scale, legend::LEGEND_SIZE)
        {
            self.row(self.paths.legend.clone(), time.clone(), &[&image]);
            self.legend_drawn = Some((title, scale));
        }
        if let Some(map_scale) = map_scale {
            self.log_map(frame, &map_scale, &frame_box, time);
        }
    }

    fn legend_image(&mut self, title: &str, scale: &ColorScale, size: (u32, u32)) -> Option<rerun::EncodedImage> {
        let (w, h) = size;
        let png =
            legend::render(title, scale, &self.colormap, size).and_then(|rgb| legend::encode_png(&rgb, w, h, false));
        match png {
            Ok(png) => Some(png_image(png)),
            Err(why) => {
                self.notices.push(format!("{}: no colour legend: {why}", self.name));
                None
            }
        }
    }

    /// The framing box: 1D two invisible corners (see [`frame_hint`]); 2D a faint rectangle; 3D
    /// a faint wire box, and its z = 0 rectangle for the slice view.
    fn log_extent(&self, frame: &Frame, b: &Aabb, time: &TimePoint) {
        let color =
            rerun::Color::from_unmultiplied_rgba(EXTENT_COLOR[0], EXTENT_COLOR[1], EXTENT_COLOR[2], EXTENT_COLOR[3]);
        let radius = rerun::Radius::new_ui_points(EXTENT_LINE_RADIUS_UI);
        match self.dim {
            1 => self.log_line_extent(frame, time),
            2 => {
                let lines =
                    rerun::LineStrips2D::new([rectangle(b.min, b.max)]).with_colors([color]).with_radii([radius]);
                self.row(self.paths.view_extent.clone(), time.clone(), &[&lines]);
            }
            _ => {
                let lines = rerun::LineStrips3D::new(box_edges(b.min, b.max)).with_colors([color]).with_radii([radius]);
                self.row(self.paths.view_extent.clone(), time.clone(), &[&lines]);
                let plane =
                    rerun::LineStrips2D::new([rectangle(b.min, b.max)]).with_colors([color]).with_radii([radius]);
                self.row(self.paths.slice_extent.clone(), time.clone(), &[&plane]);
            }
        }
    }

    fn colors_of<'a>(&'a self, values: impl Iterator<Item = &'a f64> + 'a, scale: &'a ColorScale) -> Vec<rerun::Color> {
        values.map(|&v| rerun::Color::from(self.colormap.rgb(scale.unit(v)))).collect()
    }

    fn log_particles(
        &mut self,
        frame: &Frame,
        color_by: &'static str,
        color_values: &[f64],
        scale: &ColorScale,
        frame_box: &Aabb,
        time: &TimePoint,
    ) {
        let n = frame.positions.len();
        let max = self.options.max_points;
        let stride = if n > max { n.div_ceil(max) } else { 1 };
        if stride > 1 && self.stride == 1 {
            self.notices.push(format!(
                "{}: {n} particles exceed --max-points {max}; the viewer shows every {stride}th",
                self.name
            ));
        }
        self.stride = stride;

        let shown = n.div_ceil(stride);
        let take = |v: &[f64]| -> ArrayRef {
            Arc::new(Float32Array::from_iter_values(v.iter().step_by(stride).map(|&x| x as f32)))
        };
        let colors = self.colors_of(color_values.iter().step_by(stride), scale);
        let side = frame_box.largest_side() as f32;
        let (radius_per_h, cap) = match self.dim {
            1 => (RADIUS_PER_H_1D, RADIUS_CAP_1D * side),
            2 => (RADIUS_PER_H, RADIUS_CAP_2D * side),
            _ => (RADIUS_PER_H_3D, RADIUS_CAP_3D * side),
        };
        let cap = if cap > 0.0 { cap } else { f32::INFINITY };
        let radii: Vec<rerun::Radius> = frame
            .h()
            .iter()
            .step_by(stride)
            .map(|&h| rerun::Radius::new_scene_units((radius_per_h * h as f32).min(cap)))
            .collect();

        // The fields, as extra components of the same entity: hovering a point shows them.
        // Stored as f32 like the positions (the viewer's precision); the snapshot CSV keeps f64.
        let mut extra = rerun::AnyValues::default();
        for c in &frame.columns {
            extra = extra.with_component_from_data(c.field.name, take(&c.values));
        }
        // One value each: Rerun repeats a single value for every instance, so a hover shows the
        // colour key next to the point's own values.
        let extra = extra
            .with_component_from_data("color_by", Arc::new(StringArray::from(vec![color_by])))
            .with_component_from_data("color_min", Arc::new(Float32Array::from(vec![scale.min as f32])))
            .with_component_from_data("color_max", Arc::new(Float32Array::from(vec![scale.max as f32])))
            .with_component_from_data("color_scale", Arc::new(StringArray::from(vec![scale.kind()])))
            .with_component_from_data(
                "display_stride",
                Arc::new(UInt32Array::from(vec![u32::try_from(stride).unwrap_or(u32::MAX)])),
            );

        let positions = frame.positions.iter().step_by(stride);
        if self.dim == 3 {
            let mut xyz = Vec::with_capacity(shown);
            xyz.extend(positions.map(|p| [p[0] as f32, p[1] as f32, p[2] as f32]));
            let points = rerun::Points3D::new(xyz).with_colors(colors).with_radii(radii);
            self.row(self.paths.particles.clone(), time.clone(), &[&points, &extra]);
        } else {
            let flat_y = self.dim == 1;
            let mut xy = Vec::with_capacity(shown);
            xy.extend(positions.map(|p| [p[0] as f32, if flat_y { 0.0 } else { p[1] as f32 }]));
            let points = rerun::Points2D::new(xy).with_colors(colors).with_radii(radii);
            self.row(self.paths.particles.clone(), time.clone(), &[&points, &extra]);
        }
    }

    /// The particles within their support of z = 0, as 2D points, the nearest to the plane
    /// drawn last (on top), with their density for hovering.
    fn log_slice(&self, frame: &Frame, color_values: &[f64], scale: &ColorScale, frame_box: &Aabb, time: &TimePoint) {
        let mut near = analysis::slice::near_plane(frame, 0.0);
        near.sort_by(|&a, &b| frame.positions[b][2].abs().total_cmp(&frame.positions[a][2].abs()));
        let stride = match self.options.max_points {
            0 => 1,
            max => near.len().div_ceil(max).max(1),
        };
        let near: Vec<usize> = near.into_iter().step_by(stride).collect();
        let h = frame.h();
        let rho = frame.density();
        let cap = RADIUS_CAP_2D * frame_box.largest_side() as f32;
        let cap = if cap > 0.0 { cap } else { f32::INFINITY };
        let points =
            rerun::Points2D::new(near.iter().map(|&i| [frame.positions[i][0] as f32, frame.positions[i][1] as f32]))
                .with_colors(self.colors_of(near.iter().map(|&i| &color_values[i]), scale))
                .with_radii(
                    near.iter().map(|&i| rerun::Radius::new_scene_units((RADIUS_PER_H_SLICE * h[i] as f32).min(cap))),
                );
        let density: ArrayRef = Arc::new(Float32Array::from_iter_values(near.iter().map(|&i| rho[i] as f32)));
        let z: ArrayRef = Arc::new(Float32Array::from_iter_values(near.iter().map(|&i| frame.positions[i][2] as f32)));
        let extra =
            rerun::AnyValues::default().with_component_from_data("density", density).with_component_from_data("z", z);
        self.row(self.paths.slice.clone(), time.clone(), &[&points, &extra]);
    }

    /// The SPH density over the square around the framed box (3D: its z = 0 cross-section),
    /// colour-mapped, as an RGBA image (transparent where no particle reaches or the density is
    /// below a logarithmic range), with its legend
    /// underneath.
    fn log_map(&mut self, frame: &Frame, scale: &ColorScale, frame_box: &Aabb, time: &TimePoint) {
        // A square about the box's centre, so that the image keeps its size in pixels while the
        // box grows (the viewer does not accept an image stream that changes size).
        let c = frame_box.center();
        let half = 0.5 * frame_box.size(0).max(frame_box.size(1));
        let Some(grid) = analysis::map::Grid::covering(
            [c[0] - half, c[0] + half],
            [c[1] - half, c[1] + half],
            self.options.map_size,
        ) else {
            return;
        };
        let Some(map) = analysis::map::density_map(frame, self.options.kernel, &grid) else { return };
        let mut rgba = Vec::with_capacity(map.values.len() * 4);
        // Below the colour range is not drawn: the kernel's reach past the outermost particles
        // would otherwise paint a halo of the lowest colour around the cloud.
        let floor = if scale.log { scale.min } else { f64::MIN_POSITIVE };
        for &v in &map.values {
            if v >= floor {
                let [r, g, b] = self.colormap.rgb(scale.unit(v));
                rgba.extend_from_slice(&[r, g, b, 255]);
            } else {
                rgba.extend_from_slice(&[0, 0, 0, 0]);
            }
        }
        let (w, h) = (grid.width as u32, grid.height as u32);
        match legend::encode_png(&rgba, w, h, true) {
            Ok(png) => self.row(self.paths.map.clone(), time.clone(), &[&png_image(png)]),
            Err(why) => {
                self.notices.push(format!("{}: no density map: {why}", self.name));
                return;
            }
        }
        let what = if self.dim == 3 { "SPH density at z = 0" } else { "SPH density" };
        let title = format!("{what} ({}, {})", self.colormap.name(), scale.kind());
        let key = (title.clone(), *scale, [grid.width, grid.height]);
        if self.map_legend_drawn.as_ref() != Some(&key)
            && let Some(legend) = self.legend_image(&title, scale, legend::MAP_LEGEND_SIZE)
        {
            // Under the map, scaled to its width (in map pixels).
            let fit = w as f32 / legend::MAP_LEGEND_SIZE.0 as f32;
            let place = rerun::Transform3D::from_translation_scale([0.0, h as f32 + MAP_LEGEND_GAP, 0.0], fit);
            self.row(self.paths.map_legend.clone(), time.clone(), &[&legend, &place]);
            self.map_legend_drawn = Some(key);
        }
    }

    /// A line of particles (1D) has no height, and the viewer, which frames a 2D view on its
    /// points' spread, would show an empty default region: see [`frame_hint`].
    fn log_line_extent(&self, frame: &Frame, time: &TimePoint) {
        let (lo, hi) = finite_range(frame.positions.iter().map(|p| &p[0]), EMPTY_RANGE);
        if lo > hi {
            return;
        }
        let half_height = (hi - lo) / (2.0 * LINE_ASPECT);
        let hint = frame_hint([lo, hi], [-half_height, half_height]);
        self.row(self.paths.view_extent.clone(), time.clone(), &[&hint]);
    }

    /// The density, velocity and pressure profiles against the exact solution, each with axes.
    fn log_profiles(&self, exact: &dyn Exact, frame: &Frame, time: &TimePoint) {
        let n = frame.len();
        let t = frame.time();
        let at = exact.at(t);
        // the solution's coordinate: x or r, or Dyson's ellipsoidal radius s
        let r: Vec<f64> = (0..n).map(|i| reference::coordinate(at.as_ref(), frame, i)).collect();
        let (lo, hi) = finite_range(r.iter(), EMPTY_RANGE);
        if lo > hi {
            return;
        }
        let (lo, hi) = exact.profile_range(lo, hi, t);
        let samples = PROFILE_POINTS.max(2);
        let exact_r: Vec<f64> = (0..samples).map(|k| lo + (hi - lo) * k as f64 / (samples - 1) as f64).collect();
        let exact_states: Vec<ExactState> = exact_r.iter().map(|&x| at.state(x)).collect();
        let stride = match self.options.max_points {
            0 => n.div_ceil(PROFILE_MAX_POINTS).max(1),
            max => n.div_ceil(max.min(PROFILE_MAX_POINTS)).max(1),
        };
        // a speed that is not a function of the coordinate (Dyson) is drawn as the band between
        // its slowest and fastest exact values, against the particles' speeds
        let band: Option<(Vec<f64>, Vec<f64>)> = exact_r
            .iter()
            .map(|&x| at.speed_range(x))
            .collect::<Option<Vec<(f64, f64)>>>()
            .map(|v| v.into_iter().unzip());
        for (q, paths) in Quantity::ALL.iter().zip(&self.paths.profiles) {
            let values = match (q, &band) {
                (Quantity::Velocity, Some(_)) => frame.values(frame::SPEED.name).map(<[f64]>::to_vec),
                _ => particle_values(frame, *q),
            };
            let Some(values) = values else { continue };
            let curves: Vec<Vec<f64>> = match (q, &band) {
                (Quantity::Velocity, Some((slow, fast))) => vec![slow.clone(), fast.clone()],
                _ => vec![exact_states.iter().map(|s| q.exact(*s)).collect()],
            };
            let exact_v: Vec<f64> = curves.concat();
            let (x_lo, x_hi) = finite_range(r.iter().chain(&exact_r), EMPTY_RANGE);
            let (y_lo, y_hi) = finite_range(values.iter().chain(&exact_v), (0.0, 0.0));
            if x_lo.partial_cmp(&x_hi) != Some(std::cmp::Ordering::Less) {
                continue;
            }
            let y_hi = if y_hi > y_lo { y_hi } else { y_lo + 1.0 };
            // A spatial 2D view keeps x and y at one scale, but r and the quantity have unrelated
            // units: a per-frame transform mirrors the quantity upwards and scales it so that the
            // curve fills a pane PROFILE_ASPECT times wider than tall. The logged values stay the
            // true ones (hover, read-back).
            let y_scale = ((x_hi - x_lo) / (PROFILE_ASPECT * (y_hi - y_lo))) as f32;
            let y_scale = if y_scale.is_finite() && y_scale > 0.0 { y_scale } else { 1.0 };
            let stretch = rerun::Transform3D::from_scale([1.0, -y_scale, 1.0]);
            for path in [&paths.points, &paths.exact, &paths.axes] {
                self.row(path.clone(), time.clone(), &[&stretch]);
            }
            if *q == Quantity::Density {
                // Kept from the first layout (readers may rely on it): two invisible corners.
                let hint = frame_hint([x_lo, x_hi], [y_lo, y_hi]);
                self.row(self.paths.profile_extent.clone(), time.clone(), &[&stretch, &hint]);
            }
            let points =
                rerun::Points2D::new(r.iter().zip(&values).step_by(stride).map(|(&x, &v)| [x as f32, v as f32]))
                    .with_radii([rerun::Radius::new_ui_points(PROFILE_POINT_RADIUS_UI)])
                    .with_colors([rerun::Color::from(PROFILE_POINT_COLOR)]);
            self.row(paths.points.clone(), time.clone(), &[&points]);
            let strips = curves
                .iter()
                .map(|c| exact_r.iter().zip(c).map(|(&x, &v)| [x as f32, v as f32]).collect::<Vec<[f32; 2]>>());
            let line = rerun::LineStrips2D::new(strips)
                .with_radii([rerun::Radius::new_ui_points(PROFILE_LINE_RADIUS_UI)])
                .with_colors([rerun::Color::from(PROFILE_EXACT_COLOR)]);
            self.row(paths.exact.clone(), time.clone(), &[&line]);
            let coordinate = exact.coordinate_name(self.dim);
            let x_unit = if coordinate == "s" { Unit::Dimensionless } else { Unit::Length };
            let x_title = self.overlay.axis_title(coordinate, x_unit);
            let (y_name, y_unit) = match (q, &band) {
                (Quantity::Density, _) => ("density", Unit::Density),
                (Quantity::Velocity, Some(_)) => ("speed", Unit::Speed),
                (Quantity::Velocity, None) => ("velocity", Unit::Speed),
                (Quantity::Pressure, _) => ("pressure", Unit::Pressure),
            };
            let y_title = self.overlay.axis_title(y_name, y_unit);
            let (lines, labels) = axes([x_lo, x_hi], [y_lo, y_hi], &x_title, &y_title);
            self.row(paths.axes_lines.clone(), time.clone(), &[&lines]);
            self.row(paths.axes_labels.clone(), time.clone(), &[&labels]);
        }
    }

    /// One row with an explicit time point (empty = static), batched by the SDK. No thread-local
    /// time is read or written, which is what makes concurrent scenes safe.
    fn row(&self, path: EntityPath, time: TimePoint, parts: &[&dyn AsComponents]) {
        row_on(&self.stream, path, time, parts);
    }
}

/// [`SceneRecorder::row`] on `stream`.
fn row_on(stream: &RecordingStream, path: EntityPath, time: TimePoint, parts: &[&dyn AsComponents]) {
    let batches = parts.iter().flat_map(|p| p.as_serialized_batches());
    stream.record_row(path, PendingRow::from_iter(time, batches), false);
}

/// The closed outline of the rectangle [lo, hi] in x and y (later components ignored).
pub(super) fn rectangle(lo: [f64; 3], hi: [f64; 3]) -> Vec<[f32; 2]> {
    let (x0, x1, y0, y1) = (lo[0] as f32, hi[0] as f32, lo[1] as f32, hi[1] as f32);
    vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]
}

/// The 12 edges of the box [lo, hi]: the pairs of corners that differ in one coordinate.
pub(super) fn box_edges(lo: [f64; 3], hi: [f64; 3]) -> Vec<[[f32; 3]; 2]> {
    let corner =
        |i: usize| -> [f32; 3] { std::array::from_fn(|k| (if i & (1 << k) == 0 { lo[k] } else { hi[k] }) as f32) };
    (0..8usize)
        .flat_map(|i| [1usize, 2, 4].into_iter().filter(move |bit| i & bit == 0).map(move |bit| (i, i | bit)))
        .map(|(a, c)| [corner(a), corner(c)])
        .collect()
}

/// An encoded PNG as an image entity.
fn png_image(png: Vec<u8>) -> rerun::EncodedImage {
    rerun::EncodedImage::new(png).with_media_type(rerun::MediaType::png())
}

/// The particle values of a profile quantity: density, pressure, or the velocity along the
/// coordinate (x in 1D, radial otherwise); `None` if the frame lacks the field.
fn particle_values(frame: &Frame, q: Quantity) -> Option<Vec<f64>> {
    match q {
        Quantity::Density => Some(frame.density().to_vec()),
        Quantity::Pressure => frame.values(frame::PRESSURE.name).map(<[f64]>::to_vec),
        Quantity::Velocity => Some(
            (0..frame.len())
                .map(|i| {
                    let (p, v) = (frame.positions[i], frame.velocities[i]);
                    if frame.dim == 1 {
                        return v[0];
                    }
                    let r = frame.coordinate(i);
                    if r > 0.0 { (p[0] * v[0] + p[1] * v[1] + p[2] * v[2]) / r } else { 0.0 }
                })
                .collect(),
        ),
    }
}

/// Tick marks as a fraction of the other axis's span, and the offsets of their labels
/// (dimensionless).
const TICK_LENGTH: f64 = 0.03;
const X_LABEL_OFFSET: f64 = 0.05;
const Y_LABEL_OFFSET: f64 = 0.07;
const TITLE_OFFSET: f64 = 0.12;

/// Axes for a profile over `x` × `y` (data units): the two axis lines with tick marks, and the
/// tick values and axis titles as labelled points (the labels keep their on-screen size while
/// the profile's transform stretches the data).
fn axes(x: [f64; 2], y: [f64; 2], x_title: &str, y_title: &str) -> (rerun::LineStrips2D, rerun::Points2D) {
    let (xs, ys) = (x[1] - x[0], y[1] - y[0]);
    let p = |a: f64, b: f64| [a as f32, b as f32];
    let mut strips = vec![vec![p(x[0], y[1]), p(x[0], y[0]), p(x[1], y[0])]];
    let mut label_pos = Vec::new();
    let mut labels = Vec::new();
    for t in scales::ticks(x[0], x[1], 5, false) {
        strips.push(vec![p(t, y[0]), p(t, y[0] - TICK_LENGTH * ys)]);
        label_pos.push(p(t, y[0] - X_LABEL_OFFSET * ys));
        labels.push(scales::label(t));
    }
    for t in scales::ticks(y[0], y[1], 4, false) {
        if t == y[0] {
            // The corner: its label would sit on the x axis's first tick label.
            continue;
        }
        strips.push(vec![p(x[0], t), p(x[0] - TICK_LENGTH * xs / PROFILE_ASPECT, t)]);
        label_pos.push(p(x[0] - Y_LABEL_OFFSET * xs, t));
        labels.push(scales::label(t));
    }
    label_pos.push(p(x[1], y[0] - TITLE_OFFSET * ys * 1.6));
    labels.push(x_title.to_owned());
    label_pos.push(p(x[0], y[1] + TITLE_OFFSET * ys));
    labels.push(y_title.to_owned());
    let lines = rerun::LineStrips2D::new(strips)
        .with_colors([rerun::Color::from(AXIS_COLOR)])
        .with_radii([rerun::Radius::new_ui_points(AXIS_LINE_RADIUS_UI)]);
    let points = rerun::Points2D::new(label_pos)
        .with_labels(labels)
        .with_show_labels(true)
        .with_radii([rerun::Radius::new_scene_units(0.0)])
        .with_colors([rerun::Color::from(AXIS_LABEL_COLOR)]);
    (lines, points)
}

/// The seed of [`finite_range`] that yields `lo > hi` when there is no finite value.
const EMPTY_RANGE: (f64, f64) = (f64::INFINITY, f64::NEG_INFINITY);

/// (min, max) of the finite values, widened from `seed`.
fn finite_range<'a>(values: impl Iterator<Item = &'a f64>, seed: (f64, f64)) -> (f64, f64) {
    values.filter(|v| v.is_finite()).fold(seed, |(lo, hi), &v| (lo.min(v), hi.max(v)))
}

/// Margin around a framed region, as a fraction of its size (dimensionless).
const FRAME_MARGIN: f64 = 0.05;

/// Two invisible points (radius 0, alpha 0) that make the viewer frame the box `x` × `y`.
///
/// The viewer frames a 2D view on the mean ± 2 sigma of each entity's points (so that outliers do
/// not shrink the picture). Two points at c ± a have sigma = a, so a = (extent / 4) puts the frame
/// on the box, plus a margin. They live in their own `view_extent` entities, so that the data
/// entities stay the true data.
fn frame_hint(x: [f64; 2], y: [f64; 2]) -> rerun::Points2D {
    let half = |r: [f64; 2]| ((r[1] - r[0]) * (1.0 + 2.0 * FRAME_MARGIN) / 4.0).max(f64::MIN_POSITIVE);
    let (cx, cy) = (0.5 * (x[0] + x[1]), 0.5 * (y[0] + y[1]));
    let (ax, ay) = (half(x), half(y));
    rerun::Points2D::new([[(cx - ax) as f32, (cy - ay) as f32], [(cx + ax) as f32, (cy + ay) as f32]])
        .with_radii([rerun::Radius::new_scene_units(0.0)])
        .with_colors([rerun::Color::from_unmultiplied_rgba(0, 0, 0, 0)])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send<T: Send>() {}

    #[test]
    fn scene_recorder_is_send() {
        assert_send::<SceneRecorder>();
    }

    #[test]
    fn paths_follow_the_contract() {
        let p = Paths::new("gas-ball-3d");
        assert_eq!(p.particles.to_string(), "/gas-ball-3d/particles");
        assert_eq!(p.stats[3].to_string(), "/gas-ball-3d/stats/energy/total");
        assert_eq!(p.stats[11].to_string(), "/gas-ball-3d/stats/front_radius");
        assert_eq!(p.l1_density.to_string(), "/gas-ball-3d/stats/error/l1_density");
        assert_eq!(p.profiles[0].points.to_string(), "/gas-ball-3d/profile/density");
        assert_eq!(p.profiles[0].exact.to_string(), "/gas-ball-3d/profile/density_exact");
        assert_eq!(p.profiles[1].axes_labels.to_string(), "/gas-ball-3d/profile/axes/velocity/labels");
        assert_eq!(p.slice.to_string(), "/gas-ball-3d/slice");
        assert_eq!(p.map.to_string(), "/gas-ball-3d/map/density");
        assert_eq!(p.shock_radius.to_string(), "/gas-ball-3d/stats/shock_radius");
        assert_eq!(p.shock_radius_exact.to_string(), "/gas-ball-3d/stats/shock_radius_exact");
        // A name with a space stays one component.
        assert_eq!(Paths::new("my run").particles.len(), 2);
    }

    #[test]
    fn radial_velocity_of_an_outflow() {
        let frame = Frame {
            dim: 2,
            positions: vec![[3.0, 4.0, 0.0], [0.0, 0.0, 0.0]],
            velocities: vec![[0.6, 0.8, 0.0], [1.0, 0.0, 0.0]],
            ..Default::default()
        };
        let v = particle_values(&frame, Quantity::Velocity).expect("velocity");
        assert!((v[0] - 1.0).abs() < 1e-12 && v[1] == 0.0, "{v:?}");
        assert!(particle_values(&frame, Quantity::Pressure).is_none());
    }
}
