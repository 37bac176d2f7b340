//! Viewer layouts (blueprints) built in code, and the `.rbl` files of `blueprints/`.
//!
//! `single` is the layout of `blastwave run`, `compare` that of `blastwave compare` (DESIGN 8).
//! They refer to the entity paths that [`super::SceneRecorder`] logs.
//!
//! ## `.rbl` files are not byte-deterministic
//!
//! Measured on 0.36.3: writing the same blueprint twice gives different bytes. The SDK gives every
//! container and view a random UUID v4 (`blueprint/container.rs`, `view.rs`: `Uuid::new_v4()`,
//! not settable), which appears in entity paths (`/view/<uuid>`), in container contents and in
//! the viewport's root; store ids, row ids and chunk ids are random or time-based TUIDs; and view
//! properties are logged in hash-map order. So freshness is checked on a *canonical form*
//! ([`canonical`]): every blueprint entity with its components rendered as text, in sorted
//! order, with each container/view UUID replaced by its position in a depth-first walk from the
//! viewport's root (`C0`, `V1`, …). Two layouts with the same tree, names, origins, contents,
//! shares and panel settings have the same canonical form; ids, timestamps and message order do
//! not matter.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    BarChartView, Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Grid, Horizontal, SelectionPanel,
    Spatial2DView, Spatial3DView, Tabs, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::external::arrow::array::{Array, ArrayRef};
use rerun::external::arrow::util::display::{ArrayFormatter, FormatOptions};
use rerun::external::re_log_types::{EntityPathPart, LogMsg, StoreKind};

use super::decode::{chunk_of, read_messages};
use super::{APPLICATION_ID, RecordError};

/// `/<scene>` as a blueprint path string, escaped like the entity paths the recorder logs.
fn root(scene: &str) -> String {
    format!("/{}", EntityPathPart::new(scene).escaped_string())
}

/// What a layout needs to know about one scene.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneSpec {
    /// Scene name (the entity root `/<name>`).
    pub name: String,
    /// Dimension, 1 to 3.
    pub dim: usize,
    /// True when the scene has an exact solution (profile views and error plot).
    pub has_profile: bool,
    /// True for a blast (a `[blast]`): the shock radius is plotted.
    pub blast: bool,
    /// True under individual stepping: the time bins and the active fraction are plotted.
    pub individual: bool,
    /// True for an ellipsoidal exact solution (Dyson): the semi-axes are plotted.
    pub semi_axes: bool,
    /// True in a periodic box: its outline (`boundary`) is drawn with the particles.
    pub periodic: bool,
}

impl SceneSpec {
    /// The spec of `scene`.
    pub fn of(scene: &crate::scene::Scene) -> Self {
        Self {
            name: scene.name.clone(),
            dim: scene.dim,
            has_profile: scene.exact.is_some(),
            blast: scene.blast.is_some(),
            individual: !scene.physics.stepping.is_global(),
            semi_axes: matches!(scene.exact, Some(crate::scene::ExactSpec::Dyson { .. })),
            periodic: !scene.boundary.is_free(),
        }
    }

    /// A scene without an exact solution or a blast.
    pub fn plain(name: &str, dim: usize) -> Self {
        Self {
            name: name.to_owned(),
            dim,
            has_profile: false,
            blast: false,
            individual: false,
            semi_axes: false,
            periodic: false,
        }
    }
}

/// The particle view of a scene: 2D for dimensions 1 and 2, 3D for 3, with the framing box, the
/// periodic box (where the scene has one) and in 2D the exact outline (where it has one).
fn particle_view(spec: &SceneSpec, title: String) -> ContainerLike {
    let origin = root(&spec.name);
    let mut contents = vec![format!("{origin}/particles"), format!("{origin}/view_extent")];
    if spec.periodic {
        contents.push(format!("{origin}/boundary"));
    }
    if spec.dim >= 3 {
        Spatial3DView::new(title).with_origin(origin).with_contents(contents).into()
    } else {
        contents.push(format!("{origin}/exact/**"));
        Spatial2DView::new(title).with_origin(origin).with_contents(contents).into()
    }
}

/// The main picture of a scene: its particle view; for a 3D scene the z = 0 slice, with the 3D
/// point cloud behind it in a tab (the cube's surface hides the interior), and for 2D and 3D
/// scenes the density map beside it.
fn pictures(spec: &SceneSpec) -> ContainerLike {
    let (dim, title) = (spec.dim, spec.name.as_str());
    let origin = root(title);
    let main: ContainerLike = if dim >= 3 {
        Tabs::new([
            Spatial2DView::new(format!("{title} slice z = 0"))
                .with_origin(origin.clone())
                .with_contents([format!("{origin}/slice/**"), format!("{origin}/exact/**")])
                .into(),
            particle_view(spec, format!("{title} 3D")),
        ])
        .into()
    } else {
        particle_view(spec, format!("{title} particles"))
    };
    if dim < 2 {
        return main;
    }
    let map = Spatial2DView::new(format!("{title} density map"))
        .with_origin(format!("{origin}/map"))
        .with_contents([format!("{origin}/map/**")]);
    Horizontal::new([main, map.into()]).into()
}

/// The colour scale of a scene's particle views.
fn legend(scene: &str) -> ContainerLike {
    let origin = root(scene);
    Spatial2DView::new(format!("{scene} colour scale"))
        .with_origin(format!("{origin}/legend"))
        .with_contents([format!("{origin}/legend")])
        .into()
}

/// The profiles of a scene with an exact solution: density, velocity and pressure against the
/// coordinate, each with its exact curve and axes.
fn profiles(scene: &str) -> ContainerLike {
    let origin = root(scene);
    let view = |q: &str| -> ContainerLike {
        let mut contents = vec![
            format!("{origin}/profile/{q}"),
            format!("{origin}/profile/{q}_exact"),
            format!("{origin}/profile/axes/{q}/**"),
        ];
        if q == "density" {
            contents.push(format!("{origin}/profile/view_extent"));
        }
        Spatial2DView::new(format!("{scene} {q} profile"))
            .with_origin(format!("{origin}/profile"))
            .with_contents(contents)
            .into()
    };
    Horizontal::new([view("density"), view("velocity"), view("pressure")]).into()
}

/// A time-series view of everything under `/<scene>/stats/<rel>`.
fn series(scene: &str, rel: &str, title: &str) -> ContainerLike {
    TimeSeriesView::new(title).with_origin(format!("{}/stats/{rel}", root(scene))).into()
}

/// The shock radius of a blast, measured on the particles, exact and (trinity-3d) measured by
/// photographs, in one plot.
fn shock_series(scene: &str) -> ContainerLike {
    let stats = format!("{}/stats", root(scene));
    TimeSeriesView::new("shock radius")
        .with_origin(stats.clone())
        .with_contents([
            format!("{stats}/shock_radius"),
            format!("{stats}/shock_radius_exact"),
            format!("{stats}/shock_radius_measured"),
        ])
        .into()
}

/// The semi-axes of an ellipsoidal cloud, measured and exact, in one plot.
fn axes_series(scene: &str) -> ContainerLike {
    let stats = format!("{}/stats", root(scene));
    TimeSeriesView::new("semi-axes")
        .with_origin(stats.clone())
        .with_contents([format!("{stats}/axes/**"), format!("{stats}/axes_exact/**")])
        .into()
}

/// The panels around the views: the time panel on `timeline` (`step` for one scene; `time` for a
/// comparison, so that scenes with different timesteps line up; the viewer would otherwise pick
/// one itself), following the newest data (a live run shows its current step, a saved one opens
/// at its last) and collapsed to its play bar and slider; the blueprint tree and
/// the selection panel collapsed too, so that the views get the window (the top-right toolbar
/// opens them; hovering a point shows its fields without the selection panel).
fn with_panels(blueprint: Blueprint, timeline: &str) -> Blueprint {
    blueprint
        .with_auto_views(false)
        .with_auto_layout(false)
        .with_time_panel(
            TimePanel::new()
                .with_timeline(timeline)
                .with_state(PanelState::Collapsed)
                .with_play_state(PlayState::Following),
        )
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
}

/// [`single_for`] a scene without a blast.
pub fn single(name: &str, dim: usize, has_profile: bool) -> Blueprint {
    single_for(&SceneSpec { has_profile, ..SceneSpec::plain(name, dim) })
}

/// The layout of one scene: on the left its pictures (particles, or for 3D the z = 0 slice with
/// the 3D cloud in a tab; the density map beside them in 2D and 3D), the colour scale under them
/// and, where the scene has an exact solution, the density, velocity and pressure profiles; on
/// the right energy, dt, front radius (shock radius for a blast) and density range, with the L1
/// error (where there is a profile) and tabs for momentum, h, neighbours, the front radius of a
/// blast and the scene's config below them.
pub fn single_for(spec: &SceneSpec) -> Blueprint {
    let name = spec.name.as_str();
    let scene = root(name);
    let mut left = vec![pictures(spec), legend(name)];
    let mut shares = vec![5.0, 0.9];
    if spec.has_profile {
        left.push(profiles(name));
        shares.push(2.6);
    }
    let left: ContainerLike = Vertical::new(left).with_row_shares(shares).into();

    let radius = if spec.blast {
        shock_series(name)
    } else if spec.semi_axes {
        axes_series(name)
    } else {
        series(name, "front_radius", "front radius")
    };
    let plots = Grid::new([
        series(name, "energy", "energy"),
        series(name, "dt", "dt"),
        radius,
        series(name, "density", "density min/max"),
    ])
    .with_grid_columns(2);
    let mut tabs = vec![
        TimeSeriesView::new("momentum")
            .with_origin(format!("{scene}/stats"))
            .with_contents([format!("{scene}/stats/momentum"), format!("{scene}/stats/angular_momentum")])
            .into(),
        series(name, "h", "h min/max"),
        series(name, "neighbours", "neighbours"),
    ];
    if spec.blast || spec.semi_axes {
        tabs.push(series(name, "front_radius", "front radius"));
    }
    if spec.individual {
        // entry k of the bar chart: particles stepping with dt_max / 2^k
        tabs.push(BarChartView::new("time bins").with_origin(format!("{scene}/stats/timebins")).into());
        tabs.push(series(name, "active_fraction", "active fraction"));
    }
    tabs.push(TextDocumentView::new("config").with_origin(format!("{scene}/config")).into());
    let more = Tabs::new(tabs);
    // The error plot shares the bottom row with the tabs, so that no grid cell stays empty.
    let bottom: ContainerLike = if spec.has_profile {
        Horizontal::new([series(name, "error", "L1 density error"), more.into()]).into()
    } else {
        more.into()
    };
    let right = Vertical::new([plots.into(), bottom]).with_row_shares([2.0, 1.0]);

    with_panels(Blueprint::new(Horizontal::new([left, right.into()]).with_column_shares([3.0, 2.0])), "step")
}

/// [`compare_for`] scenes without exact solutions or blasts.
pub fn compare(scenes: &[(&str, usize)]) -> Blueprint {
    let specs: Vec<SceneSpec> = scenes.iter().map(|&(name, dim)| SceneSpec::plain(name, dim)).collect();
    compare_for(&specs)
}

/// The layout of `compare`: the scenes' pictures side by side on top (particles or slice, and the
/// density map; every scene framed on the same box and coloured over the same range), each with
/// its colour scale under it; below, one plot per statistic (dt, total energy, front radius,
/// the shock radius if a scene is a blast, the semi-axes if one is ellipsoidal, max density)
/// overlaying every scene's series, one colour per scene.
pub fn compare_for(scenes: &[SceneSpec]) -> Blueprint {
    let columns = scenes
        .iter()
        .map(|s| -> ContainerLike { Vertical::new([pictures(s), legend(&s.name)]).with_row_shares([5.0, 1.0]).into() });
    let overlay = |rels: &[&str], title: &str| -> ContainerLike {
        TimeSeriesView::new(title)
            .with_origin("/")
            .with_contents(scenes.iter().flat_map(|s| rels.iter().map(|rel| format!("{}/stats/{rel}", root(&s.name)))))
            .into()
    };
    let mut plots = vec![
        overlay(&["dt"], "dt"),
        overlay(&["energy/total", "energy/added"], "total energy"),
        overlay(&["front_radius"], "front radius"),
    ];
    if scenes.iter().any(|s| s.blast) {
        plots.push(overlay(&["shock_radius", "shock_radius_exact", "shock_radius_measured"], "shock radius"));
    }
    if scenes.iter().any(|s| s.semi_axes) {
        plots.push(overlay(&["axes/**", "axes_exact/**"], "semi-axes"));
    }
    plots.push(overlay(&["density/max"], "max density"));
    with_panels(
        Blueprint::new(
            Vertical::new([Horizontal::new(columns).into(), Horizontal::new(plots).into()]).with_row_shares([2.2, 1.0]),
        ),
        "time",
    )
}

/// A layout to be kept as a file under `blueprints/` (`blastwave blueprint --out DIR`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Layout {
    /// [`single_for`] one scene.
    Single(SceneSpec),
    /// [`compare_for`] these scenes, in this order.
    Compare(Vec<SceneSpec>),
}

impl Layout {
    /// The file name: `<scene>.rbl`, or `compare-<a>-<b>….rbl`; characters outside
    /// `[A-Za-z0-9._-]` become `_`.
    pub fn file_name(&self) -> String {
        let clean = |s: &str| -> String {
            s.chars().map(|c| if c.is_ascii_alphanumeric() || "._-".contains(c) { c } else { '_' }).collect()
        };
        match self {
            Self::Single(spec) => format!("{}.rbl", clean(&spec.name)),
            Self::Compare(scenes) => {
                let names: Vec<String> = scenes.iter().map(|s| clean(&s.name)).collect();
                format!("compare-{}.rbl", names.join("-"))
            }
        }
    }

    /// The blueprint itself.
    pub fn blueprint(&self) -> Blueprint {
        match self {
            Self::Single(spec) => single_for(spec),
            Self::Compare(scenes) => compare_for(scenes),
        }
    }
}

/// Writes every layout into `dir` (created if missing) and returns the paths written.
pub fn write_all(dir: &Path, layouts: &[Layout]) -> Result<Vec<PathBuf>, RecordError> {
    std::fs::create_dir_all(dir)
        .map_err(|err| RecordError::Write { path: dir.to_path_buf(), reason: err.to_string() })?;
    layouts
        .iter()
        .map(|layout| {
            let path = dir.join(layout.file_name());
            write_rbl(&path, &layout.blueprint())?;
            Ok(path)
        })
        .collect()
}

/// The files of `layouts` in `dir` that are missing or hold another layout than the code builds
/// (for the test that keeps the committed `blueprints/` current; regenerate with
/// `blastwave blueprint --out blueprints`).
pub fn stale_files(dir: &Path, layouts: &[Layout]) -> Result<Vec<PathBuf>, RecordError> {
    let mut stale = Vec::new();
    for layout in layouts {
        let path = dir.join(layout.file_name());
        if !rbl_is_current(&path, &layout.blueprint())? {
            stale.push(path);
        }
    }
    Ok(stale)
}

/// Writes `blueprint` as a standalone `.rbl` file for application `blastwave`, to be opened with
/// a recording: `rerun recording.rrd layout.rbl`.
pub fn write_rbl(path: &Path, blueprint: &Blueprint) -> Result<(), RecordError> {
    let write_error = |reason: String| RecordError::Write { path: path.to_path_buf(), reason };
    // A blueprint-kind stream straight to the file; the layout itself travels as its own store
    // inside it (that is how `Blueprint::send` works), with the activation command after it.
    let stream = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .blueprint()
        .send_properties(false)
        .save(path)
        .map_err(|err| write_error(err.to_string()))?;
    blueprint.send(&stream, activation()).map_err(|err| write_error(err.to_string()))?;
    stream.flush_blocking().map_err(|err| write_error(err.to_string()))?;
    // Dropping the only handle closes the file sink, which writes the footer.
    drop(stream);
    Ok(())
}

/// True if the `.rbl` file at `path` holds the same layout as `blueprint` (see the module
/// documentation: ids, timestamps and order are ignored). A missing file is not current.
pub fn rbl_is_current(path: &Path, blueprint: &Blueprint) -> Result<bool, RecordError> {
    if !path.exists() {
        return Ok(false);
    }
    Ok(canonical_rbl(path)? == canonical(blueprint)?)
}

/// The canonical form of the layout stored in an `.rbl` (or `.rrd`) file.
pub fn canonical_rbl(path: &Path) -> Result<String, RecordError> {
    canonical_of_messages(&read_messages(path)?, path)
}

/// The canonical form of `blueprint`, as it would be written.
pub fn canonical(blueprint: &Blueprint) -> Result<String, RecordError> {
    let here = Path::new("<memory>");
    let fail = |err: String| RecordError::Write { path: here.to_path_buf(), reason: err };
    let (stream, storage) = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .blueprint()
        .send_properties(false)
        .memory()
        .map_err(|err| fail(err.to_string()))?;
    blueprint.send(&stream, activation()).map_err(|err| fail(err.to_string()))?;
    canonical_of_messages(&storage.take(), here)
}

fn activation() -> BlueprintActivation {
    BlueprintActivation { make_active: true, make_default: true }
}

/// Entity path → component → rendered values (one string per instance, rows concatenated).
type Rendered = BTreeMap<String, BTreeMap<String, Vec<String>>>;

fn canonical_of_messages(messages: &[LogMsg], source: &Path) -> Result<String, RecordError> {
    let mut rendered = Rendered::new();
    let mut root_ids = Vec::new();
    let mut activations = Vec::new();
    for msg in messages {
        match msg {
            LogMsg::ArrowMsg(store, arrow) if store.kind() == StoreKind::Blueprint => {
                let chunk = chunk_of(arrow, source)?;
                let entity = chunk.entity_path().to_string();
                for column in chunk.components().0.values() {
                    let component = column.descriptor.component.to_string();
                    let list = &column.list_array;
                    for row in (0..list.len()).filter(|&i| list.is_valid(i)) {
                        let values = list.value(row);
                        if component == "ViewportBlueprint:root_container" {
                            root_ids.extend(uuids_of_struct_array(&values));
                        }
                        rendered
                            .entry(entity.clone())
                            .or_default()
                            .entry(component.clone())
                            .or_default()
                            .extend(render(&values));
                    }
                }
            }
            LogMsg::BlueprintActivationCommand(cmd) => {
                activations.push(format!("activation active={} default={}", cmd.make_active, cmd.make_default))
            }
            _ => {}
        }
    }

    // Label containers and views in depth-first order from the root.
    let mut labels: HashMap<String, String> = HashMap::new();
    let mut stack: Vec<String> = root_ids.iter().rev().map(|id| format!("/container/{id}")).collect();
    while let Some(path) = stack.pop() {
        let Some(id) = uuids_in(&path).into_iter().next() else {
            continue;
        };
        if labels.contains_key(id) {
            continue;
        }
        let kind = if path.starts_with("/view/") { "V" } else { "C" };
        labels.insert(id.to_owned(), format!("{kind}{}", labels.len()));
        if let Some(children) = rendered.get(&path).and_then(|c| c.get("ContainerBlueprint:contents")) {
            for child in children.iter().rev() {
                let child = if child.starts_with('/') { child.clone() } else { format!("/{child}") };
                stack.push(child);
            }
        }
    }
    let relabel = |s: &str| -> String {
        let mut out = s.to_owned();
        for id in uuids_in(s) {
            let label = labels.get(id).map_or("<unreachable>", String::as_str);
            out = out.replace(id, label);
        }
        out
    };

    let mut lines: Vec<String> = Vec::new();
    for (entity, components) in &rendered {
        for (component, values) in components {
            let values: Vec<String> = if component == "ViewportBlueprint:root_container" {
                root_ids.iter().map(|id| relabel(id)).collect()
            } else {
                values.iter().map(|v| relabel(v)).collect()
            };
            lines.push(format!("{} {component} = [{}]", relabel(entity), values.join(", ")));
        }
    }
    lines.sort();
    activations.sort();
    lines.extend(activations);
    Ok(lines.join("\n"))
}

/// One string per element of `values`, as Arrow displays it.
fn render(values: &ArrayRef) -> Vec<String> {
    let options = FormatOptions::default();
    match ArrayFormatter::try_new(values.as_ref(), &options) {
        Ok(formatter) => (0..values.len()).map(|i| formatter.value(i).to_string()).collect(),
        Err(err) => vec![format!("<unrenderable: {err}>")],
    }
}

/// The UUIDs of an array of `rerun.datatypes.Uuid` (16 bytes each, however Arrow nests them),
/// in hyphenated form.
fn uuids_of_struct_array(values: &ArrayRef) -> Vec<String> {
    use rerun::Loggable as _;
    rerun::external::re_sdk_types::blueprint::components::RootContainer::from_arrow(values)
        .map(|roots| roots.iter().map(|r| hyphenated(&r.0.bytes)).collect())
        .unwrap_or_default()
}

fn hyphenated(bytes: &[u8; 16]) -> String {
    let hex: String = bytes.iter().map(|b| format!("{b:02x}")).collect();
    format!("{}-{}-{}-{}-{}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

/// Every hyphenated UUID (8-4-4-4-12 hex digits) in `s`.
fn uuids_in(s: &str) -> Vec<&str> {
    const LEN: usize = 36;
    let bytes = s.as_bytes();
    let is_uuid = |w: &[u8]| {
        w.iter().enumerate().all(|(i, &c)| match i {
            8 | 13 | 18 | 23 => c == b'-',
            _ => c.is_ascii_hexdigit(),
        })
    };
    let mut found = Vec::new();
    let mut i = 0;
    while i + LEN <= bytes.len() {
        if is_uuid(&bytes[i..i + LEN]) {
            // ASCII only, so the byte offsets are char boundaries.
            found.push(&s[i..i + LEN]);
            i += LEN;
        } else {
            i += 1;
        }
    }
    found
}

/// The layouts kept under `blueprints/`: one per preset, and the comparison of the original
/// study's square cloud with the asymmetric one (`blastwave compare square-2d asymmetric-2d`).
pub fn standard_layouts() -> Vec<Layout> {
    let mut layouts: Vec<Layout> = crate::scene::presets::PRESETS
        .iter()
        .filter_map(|(name, _)| crate::scene::presets::preset(name))
        .map(|s| Layout::Single(SceneSpec::of(&s)))
        .collect();
    layouts.push(Layout::Compare(vec![SceneSpec::plain("square-2d", 2), SceneSpec::plain("asymmetric-2d", 2)]));
    layouts
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2D blast with an exact solution under individual stepping.
    fn sedov_2d_individual() -> SceneSpec {
        SceneSpec { has_profile: true, blast: true, individual: true, ..SceneSpec::plain("sedov-2d", 2) }
    }

    #[test]
    fn layouts_write_and_check_as_a_set() {
        let dir = std::env::temp_dir().join(format!("bw-layouts-{}", std::process::id()));
        let layouts = [
            Layout::Single(sedov_2d_individual()),
            Layout::Compare(vec![SceneSpec::plain("a b", 1), SceneSpec::plain("c", 3)]),
        ];
        assert_eq!(layouts[1].file_name(), "compare-a_b-c.rbl");
        assert_eq!(stale_files(&dir, &layouts).expect("blueprint test I/O").len(), 2);
        let written = write_all(&dir, &layouts).expect("blueprint test I/O");
        assert_eq!(written[0], dir.join("sedov-2d.rbl"));
        assert!(stale_files(&dir, &layouts).expect("blueprint test I/O").is_empty());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn uuids_are_found() {
        let s = "/view/0a1b2c3d-0000-4000-8000-00000000abcd/ViewContents";
        assert_eq!(uuids_in(s), vec!["0a1b2c3d-0000-4000-8000-00000000abcd"]);
        assert!(uuids_in("no-uuid-here").is_empty());
        assert_eq!(hyphenated(&[0xab; 16]), "abababab-abab-abab-abab-abababababab");
    }

    #[test]
    fn canonical_form_ignores_ids_but_not_layout() {
        let a = canonical(&single("sedov-2d", 2, true)).expect("blueprint test I/O");
        let b = canonical(&single("sedov-2d", 2, true)).expect("blueprint test I/O");
        assert_eq!(a, b);
        assert!(!a.contains("<unreachable>"), "{a}");
        assert!(a.contains("/sedov-2d/particles"));
        let c = canonical(&single("sedov-2d", 2, false)).expect("blueprint test I/O");
        assert_ne!(a, c);
        let d = canonical(&single("sedov-2d", 3, true)).expect("blueprint test I/O");
        assert_ne!(a, d);
        let blast = sedov_2d_individual();
        let e = canonical(&single_for(&blast)).expect("blueprint test I/O");
        assert!(e.contains("/sedov-2d/stats/shock_radius_exact"), "{e}");
        assert!(e.contains("/sedov-2d/stats/timebins") && e.contains("/sedov-2d/stats/active_fraction"), "{e}");
        assert!(!a.contains("/sedov-2d/stats/timebins"), "global stepping has no time bins");
        assert!(a.contains("/sedov-2d/profile/axes/velocity/**") && a.contains("/sedov-2d/map/**"), "{a}");
        assert!(d.contains("/sedov-2d/slice/**"), "{d}");
        assert!(a.contains("/sedov-2d/exact/**") && d.contains("/sedov-2d/exact/**"), "the exact outline is shown");
        let ellipse = SceneSpec { semi_axes: true, blast: false, ..blast };
        let f = canonical(&single_for(&ellipse)).expect("blueprint test I/O");
        assert!(f.contains("/sedov-2d/stats/axes/**") && f.contains("/sedov-2d/stats/axes_exact/**"), "{f}");
        let g = canonical(&compare_for(&[ellipse, SceneSpec::plain("gas-ball-2d", 2)])).expect("blueprint test I/O");
        assert!(g.contains("/gas-ball-2d/exact/**") && g.contains("/sedov-2d/stats/axes/**"), "{g}");
        assert!(!g.contains("/boundary"), "free space has no box: {g}");
        // a periodic box is drawn in the particle view (3D: its z = 0 square is under slice/**)
        for dim in [2, 3] {
            let boxed = SceneSpec { periodic: true, ..SceneSpec::plain("box", dim) };
            let h = canonical(&single_for(&boxed)).expect("blueprint test I/O");
            assert!(h.contains("/box/boundary"), "dim {dim}: {h}");
            let i = canonical(&compare_for(&[boxed, SceneSpec::plain("free", dim)])).expect("blueprint test I/O");
            assert!(i.contains("/box/boundary") && !i.contains("/free/boundary"), "dim {dim}: {i}");
        }
    }

    #[test]
    fn rbl_round_trip_and_staleness() {
        let dir = std::env::temp_dir().join(format!("bw-rbl-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("blueprint test I/O");
        let path = dir.join("compare.rbl");
        let layout = || compare(&[("gas-ball-3d", 3), ("sedov-2d", 2)]);
        assert!(!rbl_is_current(&path, &layout()).expect("blueprint test I/O"));
        write_rbl(&path, &layout()).expect("blueprint test I/O");
        let first = std::fs::read(&path).expect("blueprint test I/O");
        assert!(rbl_is_current(&path, &layout()).expect("blueprint test I/O"));
        write_rbl(&path, &layout()).expect("blueprint test I/O");
        let second = std::fs::read(&path).expect("blueprint test I/O");
        // The finding documented above: same layout, different bytes.
        assert_ne!(first, second);
        assert!(rbl_is_current(&path, &layout()).expect("blueprint test I/O"));
        assert!(!rbl_is_current(&path, &compare(&[("gas-ball-3d", 3)])).expect("blueprint test I/O"));
        assert!(!rbl_is_current(&path, &compare(&[("gas-ball-3d", 2), ("sedov-2d", 2)])).expect("blueprint test I/O"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
