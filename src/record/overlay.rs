//! What the scene logger draws of a run's references besides the profiles (DESIGN 8):
//! - `exact/outline`: the exact cloud or shock outline over the particles, a LineStrips2D in the
//!   particle view's space (2D) or in the z = 0 slice (3D): Dyson's ellipse (for 3D its z = 0
//!   cross-section), the gas ball's circle, the blast's shock circle;
//! - `stats/axes/<k>` and `stats/axes_exact/<k>` (k = 0, 1, 2 for x, y, z): the semi-axes of an
//!   ellipsoidal solution, measured by the mass-weighted second moments
//!   ([`crate::reference::measured_semi_axes`]) and exact;
//! - `stats/shock_radius_measured`: the measured radii of a blast that names a data set
//!   (trinity-3d: Taylor 1950), each logged once, at its own time on the `time` timeline and at
//!   the first logged step that reaches it on the `step` timeline;
//! - the units of a scene with `[units]` in the names of its series (`... dt [s]`);
//! - `boundary` (static): the periodic box of a scene that has one, over the particles: 1D its
//!   two ends as bars, 2D its rectangle, 3D its 12 edges, with its z = 0 square at
//!   `slice/boundary` for the slice view; a box that grows with its blast (`[growth]`) is
//!   logged at the first frame of each stage instead, with `stats/energy/added` (the energy of
//!   the ambient gas its doublings added, so that `energy/total` less it is conserved).
//!
//! The scene the logger is given as its `config` TOML says what applies (its units, its
//! measured data); a config that does not parse as a scene draws none of these.

use rerun::external::re_log_types::EntityPath;
use rerun::{AsComponents, TimeCell, TimePoint};

use super::scene::{LINE_ASPECT, box_edges, rectangle};
use crate::frame::Frame;
use crate::reference::{self, Exact};
use crate::scene::units::Quantity;
use crate::scene::{Scene, Units};

/// Segments of the outline ellipse.
const OUTLINE_SEGMENTS: usize = 256;
/// The outline: the exact solution's colour in the profiles.
const OUTLINE_COLOR: [u8; 3] = [220, 50, 47];
const OUTLINE_RADIUS_UI: f32 = 1.0;
/// The periodic box: a blue apart from the outline's red and the framing box's grey.
const BOX_COLOR: [u8; 3] = [38, 139, 210];
const BOX_RADIUS_UI: f32 = 1.0;
/// Axis names for the series legends.
const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// How a row is written (the scene logger's, with its explicit time point).
pub(super) type Row<'a> = &'a dyn Fn(EntityPath, TimePoint, &[&dyn AsComponents]);

/// The entities of this file for one scene.
pub(super) struct Overlay {
    name: String,
    dim: usize,
    units: Option<Units>,
    /// Measured (time, radius) of the blast, and how many have been logged.
    measured: Vec<(f64, f64)>,
    measured_logged: usize,
    outline: EntityPath,
    axes: Vec<EntityPath>,
    axes_exact: Vec<EntityPath>,
    shock_radius_measured: EntityPath,
    /// The periodic box (lower and upper corners, `dim` components each), if the scene has one.
    periodic: Option<(Vec<f64>, Vec<f64>)>,
    boundary: EntityPath,
    slice_boundary: EntityPath,
    /// The times a growing box doubles (empty: a fixed box), and the stage last drawn.
    doublings: Vec<f64>,
    stage_logged: Option<usize>,
    energy_added: EntityPath,
}

/// The quantity of a statistic under `stats/` (DESIGN 8 names).
pub(super) fn stat_quantity(rel: &str) -> Quantity {
    match rel {
        "dt" => Quantity::Time,
        r if r.starts_with("energy/") => Quantity::Energy,
        "momentum" => Quantity::Momentum,
        "angular_momentum" => Quantity::AngularMomentum,
        r if r.starts_with("density/") => Quantity::Density,
        r if r.starts_with("h/") || r == "front_radius" || r.starts_with("shock_radius") => Quantity::Length,
        _ => Quantity::Dimensionless,
    }
}

impl Overlay {
    pub(super) fn new(name: &str, dim: usize, config_toml: &str, under: impl Fn(&str) -> EntityPath) -> Self {
        let scene: Option<Scene> = toml::from_str(config_toml).ok();
        let units = scene.as_ref().and_then(|s| s.units.clone());
        let measured = scene
            .as_ref()
            .and_then(|s| s.blast.as_ref())
            .and_then(|b| b.measured)
            .and_then(|m| m.points().ok())
            .unwrap_or_default();
        let periodic =
            scene.as_ref().and_then(Scene::periodic_box).filter(|(lo, hi)| lo.len() == dim && hi.len() == dim);
        let doublings = scene.as_ref().and_then(|s| crate::scene::growth::schedule(s).ok()).unwrap_or_default();
        Self {
            name: name.to_owned(),
            dim,
            units,
            measured,
            measured_logged: 0,
            outline: under("exact/outline"),
            axes: (0..dim).map(|k| under(&format!("stats/axes/{k}"))).collect(),
            axes_exact: (0..dim).map(|k| under(&format!("stats/axes_exact/{k}"))).collect(),
            shock_radius_measured: under("stats/shock_radius_measured"),
            periodic,
            boundary: under("boundary"),
            slice_boundary: under("slice/boundary"),
            doublings,
            stage_logged: None,
            energy_added: under("stats/energy/added"),
        }
    }

    /// `<scene> <what>`, with the unit of `q` where the scene declares units.
    pub(super) fn series_name(&self, what: &str, q: Quantity) -> String {
        match &self.units {
            Some(u) => format!("{} {}", self.name, u.labelled(what, q, self.dim)),
            None => format!("{} {what}", self.name),
        }
    }

    /// An axis title: `what`, with the unit of `q` where the scene declares units.
    pub(super) fn axis_title(&self, what: &str, q: Quantity) -> String {
        match &self.units {
            Some(u) => u.labelled(what, q, self.dim),
            None => what.to_owned(),
        }
    }

    /// The static parts: the outline's mirror (2D views put y down), the series styles.
    pub(super) fn log_statics(
        &self,
        exact: Option<&dyn Exact>,
        blast: bool,
        color: Option<[u8; 3]>,
        row: Row<'_>,
        lines: impl Fn(String) -> rerun::SeriesLines,
    ) {
        let points = |name: String| {
            let p = rerun::SeriesPoints::new().with_names([name]).with_marker_sizes([2.0]);
            match color {
                Some(c) => p.with_colors([rerun::Color::from(c)]),
                None => p,
            }
        };
        if exact.is_some() && self.dim >= 2 {
            let flip_y = rerun::Transform3D::from_scale([1.0, -1.0, 1.0]);
            row(self.outline.clone(), TimePoint::default(), &[&flip_y]);
        }
        if exact.is_some_and(|e| e.semi_axes(0.0).is_some()) {
            for k in 0..self.dim {
                let what = format!("a_{}", AXIS_NAMES[k]);
                row(self.axes[k].clone(), TimePoint::default(), &[&lines(self.series_name(&what, Quantity::Length))]);
                let exact_name = self.series_name(&format!("{what} (exact)"), Quantity::Length);
                row(self.axes_exact[k].clone(), TimePoint::default(), &[&points(exact_name)]);
            }
        }
        if blast && !self.measured.is_empty() {
            // Taylor's points as larger markers, so that they stand out from the exact ones.
            let name = self.series_name("shock_radius (measured)", Quantity::Length);
            let style = points(name).with_marker_sizes([4.0]);
            row(self.shock_radius_measured.clone(), TimePoint::default(), &[&style]);
        }
        if self.doublings.is_empty() {
            if let Some((lo, hi)) = &self.periodic {
                self.log_boundary(lo, hi, &TimePoint::default(), row);
            }
        } else {
            let name = self.series_name("energy/added (ambient gas of the grown box)", Quantity::Energy);
            row(self.energy_added.clone(), TimePoint::default(), &[&lines(name)]);
        }
    }

    /// The periodic box `lo`..`hi`, from `time` on (static for a fixed box).
    fn log_boundary(&self, lo: &[f64], hi: &[f64], time: &TimePoint, row: Row<'_>) {
        let corner = |v: &[f64]| -> [f64; 3] { std::array::from_fn(|k| v.get(k).copied().unwrap_or(0.0)) };
        let (lo, hi) = (corner(lo), corner(hi));
        let color = rerun::Color::from(BOX_COLOR);
        let radius = rerun::Radius::new_ui_points(BOX_RADIUS_UI);
        // 2D views put y down: the box gets the particles' mirror (the slice's is inherited)
        let flip_y = rerun::Transform3D::from_scale([1.0, -1.0, 1.0]);
        match self.dim {
            1 => {
                // the particle view frames a line of particles (dim 1) with this aspect ratio
                let half = ((hi[0] - lo[0]) / (2.0 * LINE_ASPECT)) as f32;
                let bars = [lo[0] as f32, hi[0] as f32].map(|x| vec![[x, -half], [x, half]]);
                let lines = rerun::LineStrips2D::new(bars).with_colors([color]).with_radii([radius]);
                row(self.boundary.clone(), time.clone(), &[&flip_y, &lines]);
            }
            2 => {
                let lines = rerun::LineStrips2D::new([rectangle(lo, hi)]).with_colors([color]).with_radii([radius]);
                row(self.boundary.clone(), time.clone(), &[&flip_y, &lines]);
            }
            _ => {
                let lines = rerun::LineStrips3D::new(box_edges(lo, hi)).with_colors([color]).with_radii([radius]);
                row(self.boundary.clone(), time.clone(), &[&lines]);
                let square = rerun::LineStrips2D::new([rectangle(lo, hi)]).with_colors([color]).with_radii([radius]);
                row(self.slice_boundary.clone(), time.clone(), &[&square]);
            }
        }
    }

    /// The outline, the semi-axes and the measured radii reached by `frame`.
    pub(super) fn log(
        &mut self,
        exact: Option<&dyn Exact>,
        blast: bool,
        frame: &Frame,
        time: &TimePoint,
        row: Row<'_>,
    ) {
        let t = frame.time();
        if let Some(exact) = exact {
            self.log_outline(exact, t, time, row);
            if let (Some(measured), Some(want)) = (reference::measured_semi_axes(exact, frame), exact.semi_axes(t)) {
                for k in 0..self.dim {
                    row(self.axes[k].clone(), time.clone(), &[&rerun::Scalars::single(measured[k])]);
                    row(self.axes_exact[k].clone(), time.clone(), &[&rerun::Scalars::single(want[k])]);
                }
            }
        }
        if blast {
            self.log_measured(frame, row);
        }
        if !self.doublings.is_empty() {
            self.log_growth(frame, time, row);
        }
    }

    /// A growing box: the box of the frame's stage when the stage is new, and the energy added.
    fn log_growth(&mut self, frame: &Frame, time: &TimePoint, row: Row<'_>) {
        // the frame of a doubling's step is taken after it (the solver grows the box last)
        let t = frame.time();
        let stage = self.doublings.iter().filter(|&&d| d <= t).count();
        if self.stage_logged != Some(stage)
            && let Some((lo, hi)) = &self.periodic
        {
            let (lo, hi) = crate::scene::growth::stage_box(lo, hi, stage);
            self.log_boundary(&lo, &hi, time, row);
            self.stage_logged = Some(stage);
        }
        row(self.energy_added.clone(), time.clone(), &[&rerun::Scalars::single(frame.diagnostics.added)]);
    }

    /// The exact ellipse (a circle for a radial solution) in the plane z = 0.
    fn log_outline(&self, exact: &dyn Exact, t: f64, time: &TimePoint, row: Row<'_>) {
        if self.dim < 2 {
            return;
        }
        let Some(axes) = exact.semi_axes(t).or_else(|| exact.front(t).map(|r| [r; 3])) else { return };
        if !(axes[0].is_finite() && axes[1].is_finite() && axes[0] > 0.0 && axes[1] > 0.0) {
            return;
        }
        let strip: Vec<[f32; 2]> = (0..=OUTLINE_SEGMENTS)
            .map(|k| {
                let phi = std::f64::consts::TAU * k as f64 / OUTLINE_SEGMENTS as f64;
                [(axes[0] * phi.cos()) as f32, (axes[1] * phi.sin()) as f32]
            })
            .collect();
        let line = rerun::LineStrips2D::new([strip])
            .with_colors([rerun::Color::from(OUTLINE_COLOR)])
            .with_radii([rerun::Radius::new_ui_points(OUTLINE_RADIUS_UI)]);
        row(self.outline.clone(), time.clone(), &[&line]);
    }

    /// The measured radii with times up to the frame's, not logged yet, each at its own time.
    fn log_measured(&mut self, frame: &Frame, row: Row<'_>) {
        let t = frame.time();
        while let Some(&(tm, r)) = self.measured.get(self.measured_logged) {
            if tm > t * (1.0 + 1e-12) {
                break;
            }
            let mut at = TimePoint::default();
            at.insert_cell("step", TimeCell::from_sequence(frame.step() as i64));
            let nanos = (tm * 1e9).round();
            if nanos.is_finite() {
                at.insert_cell("time", TimeCell::from_duration_nanos(nanos as i64));
            }
            row(self.shock_radius_measured.clone(), at, &[&rerun::Scalars::single(r)]);
            self.measured_logged += 1;
        }
    }

    /// How many measured radii the scene has (0 without a data set).
    #[cfg(test)]
    pub(super) fn measured_len(&self) -> usize {
        self.measured.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rerun::external::re_log_types::EntityPathPart;

    fn path(rel: &str) -> EntityPath {
        EntityPath::new(
            std::iter::once(EntityPathPart::new("s")).chain(rel.split('/').map(EntityPathPart::new)).collect(),
        )
    }

    #[test]
    fn units_and_data_come_from_the_scene() -> Result<(), String> {
        let trinity = crate::scene::presets::preset("trinity-3d").ok_or("preset")?;
        let o = Overlay::new("trinity-3d", 3, &trinity.to_toml(), path);
        assert_eq!(o.measured_len(), 25);
        assert_eq!(o.series_name("dt", stat_quantity("dt")), "trinity-3d dt [s]");
        assert_eq!(o.series_name("density/max", stat_quantity("density/max")), "trinity-3d density/max [kg/m^3]");
        assert_eq!(o.series_name("energy/total", stat_quantity("energy/total")), "trinity-3d energy/total [J]");
        assert_eq!(o.series_name("neighbours/mean", stat_quantity("neighbours/mean")), "trinity-3d neighbours/mean");
        assert_eq!(o.axis_title("pressure", Quantity::Pressure), "pressure [Pa]");
        assert_eq!(o.shock_radius_measured.to_string(), "/s/stats/shock_radius_measured");
        // its box grows: drawn stage by stage, with the energy of the gas added
        assert_eq!(o.doublings, crate::scene::growth::schedule(&trinity)?);
        assert!(!o.doublings.is_empty());
        assert_eq!(o.energy_added.to_string(), "/s/stats/energy/added");
        let ellipse = crate::scene::presets::preset("gas-ellipse-2d").ok_or("preset")?;
        let o = Overlay::new("gas-ellipse-2d", 2, &ellipse.to_toml(), path);
        assert_eq!(o.measured_len(), 0);
        assert_eq!(o.series_name("dt", Quantity::Time), "gas-ellipse-2d dt");
        assert_eq!(o.axes[1].to_string(), "/s/stats/axes/1");
        assert_eq!(o.axes_exact[0].to_string(), "/s/stats/axes_exact/0");
        assert_eq!(o.outline.to_string(), "/s/exact/outline");
        // a config that is not a scene: no units, no data
        let o = Overlay::new("x", 2, "not = [a scene", path);
        assert_eq!((o.measured_len(), o.series_name("dt", Quantity::Time)), (0, "x dt".to_owned()));
        assert_eq!(o.periodic, None);
        // a periodic box: given, or the regions' bounding box
        let mut sedov = crate::scene::presets::preset("sedov-2d").ok_or("preset")?;
        assert_eq!(Overlay::new("s", 2, &sedov.to_toml(), path).periodic, None, "free space");
        sedov.boundary = crate::scene::Boundary::Periodic { lo: vec![-0.5, -0.25], hi: vec![0.5, 0.75] };
        let o = Overlay::new("s", 2, &sedov.to_toml(), path);
        assert_eq!(o.periodic, Some((vec![-0.5, -0.25], vec![0.5, 0.75])));
        assert_eq!(o.boundary.to_string(), "/s/boundary");
        sedov.boundary = crate::scene::Boundary::Periodic { lo: Vec::new(), hi: Vec::new() };
        assert_eq!(Overlay::new("s", 2, &sedov.to_toml(), path).periodic, sedov.periodic_box());
        assert!(sedov.periodic_box().is_some());
        Ok(())
    }
}
