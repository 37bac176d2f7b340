//! The logger of one scene: turns a [`Frame`] into the entities of DESIGN section 8.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use rerun::external::arrow::array::{ArrayRef, Float32Array, StringArray, UInt32Array};
use rerun::external::re_log_types::{EntityPath, EntityPathPart};
use rerun::log::PendingRow;
use rerun::{AsComponents, RecordingStream, TimeCell, TimePoint};

use super::colormap::{ColorScale, Colormap};
use super::{RecordError, RecordOptions};
use crate::frame::{self, Frame};
use crate::reference::{self, Exact};

/// Point radius as a fraction of the smoothing length in 2D (dimensionless).
///
/// At hfact = 1.2 the mean particle spacing is h / 1.2 = 0.83 h, so discs of radius 0.4 h just
/// touch their neighbours: the cloud reads as a continuous fluid, dense regions (small h) as fine
/// grain and the rarefied edge (large h) as large soft discs, without neighbours hiding each other
/// the way kernel-sized (2 h) discs would.
pub const RADIUS_PER_H: f32 = 0.4;

/// Point radius as a fraction of h in 1D (dimensionless). A chain of touching discs along a line
/// is a hairline at any useful zoom; discs of radius h overlap into a continuous bar whose
/// thickness shows h, thin in the dense gas and thick where it rarefies.
pub const RADIUS_PER_H_1D: f32 = 1.0;

/// Point radius as a fraction of h in 3D (dimensionless). Touching opaque spheres would make the
/// outer shell a closed surface and hide the whole interior; at a quarter of h (about 0.3 of the
/// spacing) the cloud stays porous and the colours of the core show through.
pub const RADIUS_PER_H_3D: f32 = 0.25;

/// Profile points and the exact curve are drawn at a fixed on-screen size (UI points), since r
/// and rho have unrelated units and a scene-unit radius would be meaningless there.
const PROFILE_POINT_RADIUS_UI: f32 = 1.5;
const PROFILE_LINE_RADIUS_UI: f32 = 1.0;
const PROFILE_POINT_COLOR: [u8; 3] = [70, 130, 180];
const PROFILE_EXACT_COLOR: [u8; 3] = [220, 50, 47];

/// Points on the exact profile curve.
const PROFILE_POINTS: usize = 400;

/// Width over height of the profile curve as displayed (dimensionless; the profile pane of the
/// single-scene layout is about three times wider than tall).
const PROFILE_ASPECT: f64 = 3.0;

/// Width over height of the region a 1D scene's particle view frames (dimensionless).
const LINE_ASPECT: f64 = 4.0;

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

/// Entity paths of one scene, built once.
struct Paths {
    config: EntityPath,
    particles: EntityPath,
    view_extent: EntityPath,
    profile_extent: EntityPath,
    stats: Vec<EntityPath>,
    l1_density: EntityPath,
    profile_density: EntityPath,
    profile_exact: EntityPath,
}

impl Paths {
    fn new(scene: &str) -> Self {
        // Built from parts, so that any scene name (spaces, slashes from a file name) is one
        // properly escaped path component.
        let under = |rel: &str| {
            let mut parts = vec![EntityPathPart::new(scene)];
            parts.extend(rel.split('/').map(EntityPathPart::new));
            EntityPath::new(parts)
        };
        let stats = stats_of(&Default::default()).iter().map(|(rel, _)| under(&format!("stats/{rel}"))).collect();
        Self {
            config: under("config"),
            particles: under("particles"),
            view_extent: under("view_extent"),
            profile_extent: under("profile/view_extent"),
            stats,
            l1_density: under("stats/error/l1_density"),
            profile_density: under("profile/density"),
            profile_exact: under("profile/density_exact"),
        }
    }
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
    /// The scene's exact solution, for the profile curve and the live L1 error.
    exact: Option<Box<dyn Exact>>,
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
        name: &str,
        dim: usize,
        config_toml: &str,
        options: RecordOptions,
        exact: Option<Box<dyn Exact>>,
    ) -> Self {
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
            exact,
        };
        if recorder.stream.is_enabled() {
            recorder.log_statics(config_toml);
        }
        recorder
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
        // Legend names carry the scene so that the overlaid series of `compare` stay apart.
        for ((rel, _), path) in stats_of(&Default::default()).iter().zip(&self.paths.stats) {
            let style = rerun::SeriesLines::new().with_names([format!("{} {rel}", self.name)]);
            self.row(path.clone(), TimePoint::default(), &[&style]);
        }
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

    /// Logs one frame on the timelines `step` and `time`: the particles, the statistics and,
    /// where the frame has one, the density profile. Does nothing after [`super::Recorder::close`]
    /// or when recording is disabled. Fails only on a frame inconsistent with the scene.
    pub fn log(&mut self, frame: &Frame) -> Result<(), RecordError> {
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

        if self.options.max_points > 0 {
            self.log_particles(frame, &time);
        }
        for ((_, value), path) in stats_of(d).iter().zip(&self.paths.stats) {
            self.row(path.clone(), time.clone(), &[&rerun::Scalars::single(*value)]);
        }
        let Some(exact) = self.exact.as_deref() else { return Ok(()) };
        if let Some(l1) = reference::l1_density(exact, frame) {
            if !self.error_started {
                // Styled with the first value only, so that scenes without an exact solution
                // get no `stats/error/` entity.
                self.error_started = true;
                let style = rerun::SeriesLines::new().with_names([format!("{} error/l1_density", self.name)]);
                self.row(self.paths.l1_density.clone(), TimePoint::default(), &[&style]);
            }
            self.row(self.paths.l1_density.clone(), time.clone(), &[&rerun::Scalars::single(l1)]);
        }
        let profile = Profile::of(exact, frame);
        // A spatial 2D view keeps x and y at one scale, but r and rho have unrelated units:
        // a per-frame transform mirrors rho upwards and scales it so that the curve fills a
        // pane PROFILE_ASPECT times wider than tall. The logged (r, rho) stay the true
        // values (hover, read-back).
        let stretch = rerun::Transform3D::from_scale([1.0, -profile_y_scale(&profile), 1.0]);
        for path in [&self.paths.profile_density, &self.paths.profile_exact] {
            self.row(path.clone(), time.clone(), &[&stretch]);
        }
        // The viewer would frame the central 95 % of the points and cut the curve's ends.
        let (r_lo, r_hi) = finite_range(profile.r.iter().chain(&profile.exact_r), EMPTY_RANGE);
        let (rho_lo, rho_hi) = finite_range(profile.rho.iter().chain(&profile.exact_rho), (0.0, 0.0));
        if r_lo <= r_hi {
            let hint = frame_hint([r_lo, r_hi], [rho_lo, rho_hi]);
            self.row(self.paths.profile_extent.clone(), time.clone(), &[&stretch, &hint]);
        }
        // Thinned like the point cloud, with its own stride (the arrays may be shorter);
        // max_points = 0 turns off only the cloud.
        let stride = match self.options.max_points {
            0 => 1,
            max => profile.r.len().div_ceil(max).max(1),
        };
        let points = rerun::Points2D::new(
            profile.r.iter().zip(&profile.rho).step_by(stride).map(|(&r, &rho)| [r as f32, rho as f32]),
        )
        .with_radii([rerun::Radius::new_ui_points(PROFILE_POINT_RADIUS_UI)])
        .with_colors([rerun::Color::from(PROFILE_POINT_COLOR)]);
        self.row(self.paths.profile_density.clone(), time.clone(), &[&points]);
        if !profile.exact_r.is_empty() {
            let strip: Vec<[f32; 2]> =
                profile.exact_r.iter().zip(&profile.exact_rho).map(|(&r, &rho)| [r as f32, rho as f32]).collect();
            let line = rerun::LineStrips2D::new([strip])
                .with_radii([rerun::Radius::new_ui_points(PROFILE_LINE_RADIUS_UI)])
                .with_colors([rerun::Color::from(PROFILE_EXACT_COLOR)]);
            self.row(self.paths.profile_exact.clone(), time, &[&line]);
        }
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

    fn log_particles(&mut self, frame: &Frame, time: &TimePoint) {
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

        let wanted = self.options.color_by;
        let (color_by, color_values) = match frame.values(wanted.name()) {
            Some(v) => (wanted.name(), v),
            None => {
                if !self.warned_missing_field {
                    self.warned_missing_field = true;
                    self.notices
                        .push(format!("{}: the scene has no field {}; colouring by density", self.name, wanted));
                }
                (frame::DENSITY.name, frame.density())
            }
        };
        // The range comes from every particle, not only the drawn ones, so that thinning does not
        // shift the colours.
        let scale = ColorScale::fit(color_values);

        let shown = n.div_ceil(stride);
        let take = |v: &[f64]| -> ArrayRef {
            Arc::new(Float32Array::from_iter_values(v.iter().step_by(stride).map(|&x| x as f32)))
        };
        let colors: Vec<rerun::Color> = color_values
            .iter()
            .step_by(stride)
            .map(|&v| rerun::Color::from(self.colormap.rgb(scale.unit(v))))
            .collect();
        let radius_per_h = match self.dim {
            1 => RADIUS_PER_H_1D,
            2 => RADIUS_PER_H,
            _ => RADIUS_PER_H_3D,
        };
        let radii: Vec<rerun::Radius> = frame
            .h()
            .iter()
            .step_by(stride)
            .map(|&h| rerun::Radius::new_scene_units(radius_per_h * h as f32))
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
            if flat_y {
                self.log_line_extent(frame, time);
            }
            let mut xy = Vec::with_capacity(shown);
            xy.extend(positions.map(|p| [p[0] as f32, if flat_y { 0.0 } else { p[1] as f32 }]));
            let points = rerun::Points2D::new(xy).with_colors(colors).with_radii(radii);
            self.row(self.paths.particles.clone(), time.clone(), &[&points, &extra]);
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

    /// One row with an explicit time point (empty = static), batched by the SDK. No thread-local
    /// time is read or written, which is what makes concurrent scenes safe.
    fn row(&self, path: EntityPath, time: TimePoint, parts: &[&dyn AsComponents]) {
        let batches = parts.iter().flat_map(|p| p.as_serialized_batches());
        self.stream.record_row(path, PendingRow::from_iter(time, batches), false);
    }
}

/// A density profile: particles as (r, rho) and the exact curve.
#[derive(Debug, Clone, Default)]
struct Profile {
    /// Particle coordinate (radius, or signed x in 1D).
    r: Vec<f64>,
    /// Particle density.
    rho: Vec<f64>,
    /// Exact solution sample points (sorted by r).
    exact_r: Vec<f64>,
    /// Exact density at `exact_r`.
    exact_rho: Vec<f64>,
}

impl Profile {
    /// The particles of `frame` against `exact` at the frame's time.
    fn of(exact: &dyn Exact, frame: &Frame) -> Profile {
        let r = (0..frame.len()).map(|i| frame.coordinate(i)).collect();
        let (exact_r, exact_rho) = reference::density_curve(exact, frame, PROFILE_POINTS);
        Profile { r, rho: frame.density().to_vec(), exact_r, exact_rho }
    }
}

/// The factor that maps rho to display height so that the profile spans `PROFILE_ASPECT` to 1;
/// 1 when the extents are degenerate.
fn profile_y_scale(profile: &Profile) -> f32 {
    let (r_lo, r_hi) = finite_range(profile.r.iter().chain(&profile.exact_r), EMPTY_RANGE);
    // From rho = 0, so that the baseline is in the picture.
    let (rho_lo, rho_hi) = finite_range(profile.rho.iter().chain(&profile.exact_rho), (0.0, 0.0));
    let scale = (r_hi - r_lo) / (PROFILE_ASPECT * (rho_hi - rho_lo));
    if scale.is_finite() && scale > 0.0 { scale as f32 } else { 1.0 }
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

    #[test]
    fn profile_scale_fills_the_pane() {
        let p = Profile { r: vec![0.0, 2.0], rho: vec![0.25, 0.0], exact_r: vec![], exact_rho: vec![] };
        assert!((profile_y_scale(&p) - 2.0 / (3.0 * 0.25)).abs() < 1e-6);
        assert_eq!(profile_y_scale(&Profile::default()), 1.0);
    }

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
        assert_eq!(p.profile_exact.to_string(), "/gas-ball-3d/profile/density_exact");
        // A name with a space stays one component.
        assert_eq!(Paths::new("my run").particles.len(), 2);
    }
}
