//! What `compare` runs: scene arguments with their own overrides (`SCENE@KEY=VALUE`), the
//! overrides shared by every scene (`--set`), and sweeps (`--vary KEY=V1,V2,...`, repeatable for a
//! grid), expanded into at most [`MAX_SCENES`] scenes, each named after what sets it apart
//! (`asymmetric-2d[region.1.density=3]`).

use super::Scene;
use super::overrides::{self, Override};
use super::presets;
use crate::error::{Error, Result};

/// Most scenes one comparison runs (side by side, their views get narrow beyond this).
pub const MAX_SCENES: usize = 8;

/// One `--vary KEY=V1,V2,...`: a key and the values it takes, one scene each.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// The TOML path.
    pub key: String,
    /// The values, each as an override of `key`.
    pub values: Vec<Override>,
}

impl std::str::FromStr for Vary {
    type Err = Error;
    fn from_str(s: &str) -> Result<Vary> {
        Vary::parse(s)
    }
}

impl Vary {
    /// Reads `KEY=V1,V2,...`; commas inside brackets, braces or quotes belong to a value
    /// (`region.0.shape.semi_axes=[1.0,0.4],[1.0,0.3]`).
    pub fn parse(arg: &str) -> Result<Vary> {
        let bad = |why: &str| Error::input(format!("--vary {arg}: {why}"));
        let (key, list) =
            arg.split_once('=').ok_or_else(|| bad("expected KEY=V1,V2,... (e.g. region.1.density=2,4,8)"))?;
        let texts = split_top_level(list);
        if texts.iter().any(|t| t.trim().is_empty()) {
            return Err(bad("a value is empty"));
        }
        let values = texts
            .iter()
            .map(|t| Override::parse(&format!("{key}={t}")).map_err(|e| bad(&e.to_string())))
            .collect::<Result<Vec<_>>>()?;
        Ok(Vary { key: key.trim().to_string(), values })
    }
}

/// `text` split at the commas outside brackets, braces and quotes.
fn split_top_level(text: &str) -> Vec<String> {
    let (mut out, mut cur, mut depth, mut quote) = (Vec::new(), String::new(), 0i32, None);
    for c in text.chars() {
        match (quote, c) {
            (Some(q), _) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                out.push(std::mem::take(&mut cur));
                continue;
            }
            _ => {}
        }
        cur.push(c);
    }
    out.push(cur);
    out
}

/// A scene argument of `compare`: a preset or file, and the overrides given with it after `@`.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneArg {
    /// The preset name or file path.
    pub source: String,
    /// `SCENE@KEY=VALUE@KEY=VALUE`: overrides of this scene only.
    pub overrides: Vec<Override>,
}

impl SceneArg {
    /// Reads `SCENE[@KEY=VALUE]...`. An argument that is a preset or an existing file as a whole
    /// is taken as it is (a file name may contain `@`).
    pub fn parse(arg: &str) -> Result<SceneArg> {
        if presets::preset(arg).is_some() || std::path::Path::new(arg).exists() || !arg.contains('@') {
            return Ok(SceneArg { source: arg.to_string(), overrides: Vec::new() });
        }
        let mut parts = arg.split('@');
        let source = parts.next().unwrap_or_default().to_string();
        let overrides = parts
            .map(|p| Override::parse(p).map_err(|e| Error::input(format!("{arg}: {e}"))))
            .collect::<Result<Vec<_>>>()?;
        Ok(SceneArg { source, overrides })
    }
}

/// One scene of a comparison: where it comes from, every override in the order applied (shared,
/// then its own, then its sweep values), and the ones that set it apart (its name's suffix).
#[derive(Clone, Debug, PartialEq)]
pub struct Planned {
    /// The preset name or file path.
    pub source: String,
    /// The overrides, in the order they are applied.
    pub overrides: Vec<Override>,
    /// The overrides named in the scene's name.
    pub label: Vec<Override>,
}

impl Planned {
    /// Loads the scene and applies the overrides; with a label (and no override of `name`), the
    /// scene is named `<name>[k=v,k=v]`.
    pub fn resolve(&self) -> Result<Scene> {
        let mut scene = overrides::apply(&presets::load(&self.source)?, &self.overrides)?;
        if !self.label.is_empty() && !self.overrides.iter().any(|o| o.key == "name") {
            // one entity path part and one file name: no '/', no whitespace
            let label: Vec<String> = self
                .label
                .iter()
                .map(|o| o.to_string().replace('/', "_").chars().filter(|c| !c.is_whitespace()).collect())
                .collect();
            scene.name = format!("{}[{}]", scene.name, label.join(","));
        }
        Ok(scene)
    }
}

/// Expands `compare`'s scene arguments, shared overrides and sweeps into the scenes to run:
/// every argument times every combination of the sweeps' values (the first `--vary` slowest).
/// More than [`MAX_SCENES`] is refused before anything is loaded.
pub fn plan(args: &[String], shared: &[Override], vary: &[Vary]) -> Result<Vec<Planned>> {
    let scenes = args.iter().map(|a| SceneArg::parse(a)).collect::<Result<Vec<_>>>()?;
    let combos = vary.iter().try_fold(1usize, |n, v| n.checked_mul(v.values.len())).unwrap_or(usize::MAX);
    let total = scenes.len().saturating_mul(combos);
    if total > MAX_SCENES {
        let sizes: Vec<String> = vary.iter().map(|v| format!("{} values of {}", v.values.len(), v.key)).collect();
        let how = if sizes.is_empty() { String::new() } else { format!(" x {}", sizes.join(" x ")) };
        return Err(Error::input(format!(
            "compare: {} scene(s){how} make {total} scenes, more than the {MAX_SCENES} one comparison shows",
            scenes.len()
        )));
    }
    let mut grid: Vec<Vec<Override>> = vec![Vec::new()];
    for v in vary {
        grid = grid
            .iter()
            .flat_map(|done| {
                v.values.iter().map(move |o| {
                    let mut next = done.clone();
                    next.push(o.clone());
                    next
                })
            })
            .collect();
    }
    let mut out = Vec::new();
    for s in &scenes {
        for combo in &grid {
            let label: Vec<Override> = s.overrides.iter().chain(combo).cloned().collect();
            let overrides = shared.iter().chain(&label).cloned().collect();
            out.push(Planned { source: s.source.clone(), overrides, label });
        }
    }
    if out.len() < 2 {
        return Err(Error::input("compare needs at least two scenes: name two or more, or --vary KEY=V1,V2"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn vary_splits_at_top_level_commas_only() -> Result<()> {
        let v = Vary::parse("region.0.shape.semi_axes=[1.0,0.4],[1.0, 0.3]")?;
        let texts: Vec<&str> = v.values.iter().map(|o| o.text.as_str()).collect();
        assert_eq!(texts, ["[1.0,0.4]", "[1.0, 0.3]"]);
        let v = Vary::parse("name=\"a,b\",c")?;
        assert_eq!(v.values.len(), 2);
        assert!(Vary::parse("region.1.density=2,,4").is_err());
        assert!(Vary::parse("region.1.density").is_err());
        Ok(())
    }

    #[test]
    fn a_sweep_names_each_scene_after_its_value() -> Result<()> {
        let plan = plan(&strings(&["asymmetric-2d"]), &[], &[Vary::parse("region.1.density=2,4,8")?])?;
        let names: Vec<String> = plan.iter().map(|p| p.resolve().map(|s| s.name)).collect::<Result<_>>()?;
        assert_eq!(
            names,
            [
                "asymmetric-2d[region.1.density=2]",
                "asymmetric-2d[region.1.density=4]",
                "asymmetric-2d[region.1.density=8]"
            ]
        );
        let densities: Vec<f64> =
            plan.iter().map(|p| p.resolve().map(|s| s.regions[1].density)).collect::<Result<_>>()?;
        assert_eq!(densities, [2.0, 4.0, 8.0]);
        Ok(())
    }

    #[test]
    fn a_grid_is_every_combination_and_shared_overrides_apply_to_all() -> Result<()> {
        let vary = [Vary::parse("region.1.density=2,4")?, Vary::parse("physics.hfact=1.2,1.3")?];
        let shared = [Override::parse("t_end=0.5")?];
        let plan = plan(&strings(&["asymmetric-2d"]), &shared, &vary)?;
        assert_eq!(plan.len(), 4);
        let s = plan[1].resolve()?;
        assert_eq!(s.name, "asymmetric-2d[region.1.density=2,physics.hfact=1.3]");
        assert_eq!((s.t_end, s.regions[1].density, s.physics.hfact), (0.5, 2.0, Some(1.3)));
        Ok(())
    }

    #[test]
    fn an_at_override_applies_to_its_scene_only() -> Result<()> {
        let plan = plan(&strings(&["square-2d", "square-2d@region.0.density=2@seed=7"]), &[], &[])?;
        let (a, b) = (plan[0].resolve()?, plan[1].resolve()?);
        assert_eq!((a.name.as_str(), a.regions[0].density, a.seed), ("square-2d", 1.0, 1));
        assert_eq!((b.name.as_str(), b.regions[0].density, b.seed), ("square-2d[region.0.density=2,seed=7]", 2.0, 7));
        Ok(())
    }

    #[test]
    fn more_than_eight_scenes_or_fewer_than_two_are_refused() -> Result<()> {
        let vary = [Vary::parse("region.1.density=1,2,3")?, Vary::parse("physics.hfact=1.1,1.2,1.3")?];
        let e = plan(&strings(&["asymmetric-2d"]), &[], &vary).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("9 scenes") && e.contains("8"), "{e}");
        assert_eq!(plan(&strings(&["a", "b", "c", "d"]), &[], &vary[..1]).err().map(|e| e.exit_code()), Some(2));
        assert!(plan(&strings(&["asymmetric-2d"]), &[], &[]).is_err());
        assert_eq!(plan(&strings(&["asymmetric-2d"; 8]), &[], &[])?.len(), 8);
        Ok(())
    }
}
