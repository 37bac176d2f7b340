//! `--set KEY=VALUE`: changes to a scene by the TOML path of a field, without editing a file.
//!
//! An override works on the scene's TOML value tree, the same tree `blastwave scenes --show`
//! prints: the scene is serialised to a [`toml::Value`], each `KEY=VALUE` replaces the value at
//! its path (keys joined by dots, array entries by their index: `region.1.density`,
//! `physics.eos.gamma`, `region.0.shape.semi_axes`), and the tree is deserialised back into a
//! [`Scene`] and validated. So every field a scene file has can be set, with the file's own types
//! and checks, and every refusal names the override (key and value) it comes from.
//!
//! VALUE is read as a TOML value (`3`, `1.4`, `[1.0, 0.3]`, `"m4"`, `{ kind = "ball", ... }`);
//! text that is not one is taken as a string (`physics.kernel=wendland-c2`). An index one past
//! the end of an array appends the value (`region.2={ ... }`). A key that names no field is
//! refused with the closest key that does (Levenshtein distance over the paths of the scene).

use std::fmt;

use toml::Value;

use super::Scene;
use crate::error::{Error, Result};

/// One `KEY=VALUE` override.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// The TOML path, as given (`region.1.density`).
    pub key: String,
    /// The value as typed (`3`), used in messages and scene names.
    pub text: String,
    /// The value read as TOML (a string if the text is not a TOML value).
    pub value: Value,
}

impl fmt::Display for Override {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.key, self.text)
    }
}

impl std::str::FromStr for Override {
    type Err = Error;
    fn from_str(s: &str) -> Result<Override> {
        Override::parse(s)
    }
}

impl Override {
    /// Reads `KEY=VALUE`; the key must be dot-separated non-empty parts.
    pub fn parse(arg: &str) -> Result<Override> {
        let (key, text) = arg
            .split_once('=')
            .ok_or_else(|| Error::input(format!("--set {arg}: expected KEY=VALUE (e.g. physics.hfact=1.3)")))?;
        let (key, text) = (key.trim(), text.trim());
        if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
            return Err(Error::input(format!("--set {arg}: the key must be a dotted path such as region.1.density")));
        }
        Ok(Override { key: key.to_string(), text: text.to_string(), value: parse_value(text) })
    }

    /// The key's parts.
    fn parts(&self) -> Vec<&str> {
        self.key.split('.').map(str::trim).collect()
    }

    /// A refusal of this override: one line naming it.
    fn refuse(&self, why: impl fmt::Display) -> Error {
        Error::input(format!("--set {self}: {why}"))
    }
}

/// `text` as a TOML value, or as a string if it is not one.
pub fn parse_value(text: &str) -> Value {
    toml::from_str::<toml::Table>(&format!("v = {text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(text.to_string()))
}

/// The scene with `overrides` applied in order, deserialised and validated. Errors name the
/// override that caused them (exit code 2).
pub fn apply(scene: &Scene, overrides: &[Override]) -> Result<Scene> {
    if overrides.is_empty() {
        return Ok(scene.clone());
    }
    let base = Value::try_from(scene).map_err(|e| Error::input(format!("scene '{}': {e}", scene.name)))?;
    let mut tree = base.clone();
    for o in overrides {
        set(&mut tree, o)?;
    }
    let resolved: Scene = match tree.try_into() {
        Ok(s) => s,
        Err(e) => return Err(blame_type_error(&base, overrides, &e.to_string())),
    };
    if let Err(invalid) = resolved.check() {
        let field = dotted(&invalid.field);
        let culprit = overrides.iter().rev().find(|o| related(&o.key, &field));
        let what = format!("scene '{}': {invalid}", resolved.name);
        return Err(match culprit {
            Some(o) => o.refuse(what),
            None => Error::input(format!("{what} (with --set {})", list(overrides))),
        });
    }
    resolved.validate().map_err(|e| Error::input(format!("{e} (with --set {})", list(overrides))))?;
    Ok(resolved)
}

/// The overrides as `k=v, k=v`.
pub fn list(overrides: &[Override]) -> String {
    overrides.iter().map(Override::to_string).collect::<Vec<_>>().join(", ")
}

/// Replaces (or adds) the value at `o.key` in `tree`.
fn set(tree: &mut Value, o: &Override) -> Result<()> {
    let parts = o.parts();
    let mut node = tree;
    for (depth, part) in parts.iter().enumerate() {
        let last = depth + 1 == parts.len();
        let here = parts[..depth].join(".");
        node = match node {
            Value::Table(t) => {
                if last {
                    t.insert(part.to_string(), o.value.clone());
                    return Ok(());
                }
                t.entry(part.to_string()).or_insert_with(|| Value::Table(toml::Table::new()))
            }
            Value::Array(a) => {
                let len = a.len();
                let indices = if len == 0 { "none".to_string() } else { format!("0 to {}", len - 1) };
                let k: usize = part.parse().map_err(|_| {
                    o.refuse(format!("{here} is a list: the next part of the key must be an index ({indices})"))
                })?;
                if last && k == len {
                    a.push(o.value.clone());
                    return Ok(());
                }
                if k >= len {
                    let append = if last { format!(" ({here}.{len}=... appends one)") } else { String::new() };
                    let entries = if len == 1 { "entry" } else { "entries" };
                    return Err(o.refuse(format!("{here} has {len} {entries} (indices {indices}){append}")));
                }
                if last {
                    a[k] = o.value.clone();
                    return Ok(());
                }
                &mut a[k]
            }
            other => {
                return Err(o.refuse(format!("{here} is a value ({}), not a table or list", other.type_str())));
            }
        };
    }
    Ok(())
}

/// The error of a tree that no longer deserialises: the first override after which it fails is
/// the culprit; an unknown field becomes an unknown key with the closest valid one suggested.
fn blame_type_error(base: &Value, overrides: &[Override], message: &str) -> Error {
    let mut tree = base.clone();
    for o in overrides {
        if set(&mut tree, o).is_err() {
            break;
        }
        let Err(e) = tree.clone().try_into::<Scene>() else { continue };
        let msg = one_line(&e.to_string());
        match unknown_field(&msg) {
            // the key itself names no field
            Some(field) if o.parts().contains(&field.as_str()) => return o.refuse(unknown_key(base, o, &field, &msg)),
            // a new `kind` whose fields differ from the old kind's
            Some(_) if o.key.ends_with(".kind") => {
                let table = o.key.trim_end_matches(".kind");
                return o.refuse(format!(
                    "{msg} (a new kind keeps the old kind's fields: set the whole table instead, \
                     {table}={{ kind = {}, ... }})",
                    o.value
                ));
            }
            _ => return o.refuse(msg),
        }
    }
    Error::input(format!("--set {}: {}", list(overrides), one_line(message)))
}

/// The name in serde's "unknown field `x`, expected ..." message.
fn unknown_field(msg: &str) -> Option<String> {
    let rest = msg.split("unknown field `").nth(1)?;
    Some(rest.split('`').next()?.to_string())
}

/// The fields serde lists after "expected one of" (or "expected").
fn expected_fields(msg: &str) -> Vec<String> {
    let Some(rest) = msg.split("expected").nth(1) else { return Vec::new() };
    rest.split('`').skip(1).step_by(2).map(str::to_string).collect()
}

/// "unknown key 'k' (did you mean 'closest'?)": the closest of the scene's paths and of the
/// fields serde says the table has, with the rest of the key kept.
fn unknown_key(base: &Value, o: &Override, field: &str, msg: &str) -> String {
    let parts = o.parts();
    let mut candidates = Vec::new();
    paths(base, String::new(), &mut candidates);
    if let Some(at) = parts.iter().rposition(|p| *p == field) {
        let (parent, rest) = (&parts[..at], &parts[at + 1..]);
        for f in expected_fields(msg) {
            let mut p: Vec<&str> = parent.to_vec();
            p.push(&f);
            p.extend_from_slice(rest);
            candidates.push(p.join("."));
        }
    }
    let best = candidates.iter().filter(|c| **c != o.key).min_by_key(|c| levenshtein(c, &o.key));
    match best {
        Some(b) => format!("unknown key '{}' (did you mean '{b}'?)", o.key),
        None => format!("unknown key '{}'", o.key),
    }
}

/// Every path in `v` (tables and their keys, list entries by index; not inside lists of numbers).
fn paths(v: &Value, prefix: String, out: &mut Vec<String>) {
    let join = |k: &str| if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
    match v {
        Value::Table(t) => {
            for (k, child) in t {
                let p = join(k);
                out.push(p.clone());
                paths(child, p, out);
            }
        }
        Value::Array(a) if a.iter().any(|x| x.is_table()) => {
            for (k, child) in a.iter().enumerate() {
                let p = join(&k.to_string());
                out.push(p.clone());
                paths(child, p, out);
            }
        }
        _ => {}
    }
}

/// Edit distance (insertions, deletions, substitutions) between `a` and `b`, by characters.
pub fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let next = (diag + usize::from(ca != *cb)).min(row[j] + 1).min(row[j + 1] + 1);
            diag = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// A validation path (`region[1].shape.radius`) in the dotted form of keys (`region.1.shape.radius`).
fn dotted(field: &str) -> String {
    field.replace('[', ".").replace(']', "")
}

/// Whether the override `key` can have caused a refusal of `field`: one is the other or inside it.
fn related(key: &str, field: &str) -> bool {
    let inside = |a: &str, b: &str| a == b || a.starts_with(&format!("{b}."));
    inside(key, field) || inside(field, key)
}

/// A parser message on one line.
fn one_line(s: &str) -> String {
    s.lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Shape, presets};

    fn with(name: &str, sets: &[&str]) -> Result<Scene> {
        let overrides = sets.iter().map(|s| Override::parse(s)).collect::<Result<Vec<_>>>()?;
        apply(&presets::load(name)?, &overrides)
    }

    fn refusal(name: &str, sets: &[&str]) -> String {
        match with(name, sets) {
            Ok(_) => panic!("{sets:?} accepted"),
            Err(e) => {
                assert_eq!(e.exit_code(), 2, "{e}");
                e.to_string()
            }
        }
    }

    #[test]
    fn the_issue_examples_set_their_fields() -> Result<()> {
        let s =
            with("asymmetric-2d", &["t_end=2", "physics.hfact=1.3", "physics.eos.gamma=1.4", "region.1.density=3"])?;
        assert_eq!((s.t_end, s.physics.hfact, s.regions[1].density), (2.0, Some(1.3), 3.0));
        assert!(matches!(s.physics.eos, crate::physics::Eos::Barotropic { gamma, k } if gamma == 1.4 && k == 0.6));
        let s = with("asymmetric-2d", &["region.0.shape.semi_axes=[1.0,0.3]"])?;
        assert_eq!(s.regions[0].shape, Shape::Ellipsoid { center: vec![0.0, 0.0], semi_axes: vec![1.0, 0.3] });
        // everything else is untouched, and the name stays
        let mut back = s.clone();
        back.regions[0].shape = presets::load("asymmetric-2d")?.regions[0].shape.clone();
        assert_eq!(back, presets::load("asymmetric-2d")?);
        Ok(())
    }

    #[test]
    fn values_are_toml_or_strings_and_lists_grow_by_one() -> Result<()> {
        let s = with("asymmetric-2d", &["physics.kernel=wendland-c2", "name=knot", "region.0.shape.semi_axes.1=0.3"])?;
        assert_eq!((s.physics.kernel, s.name.as_str()), (crate::kernel::KernelKind::WendlandC2, "knot"));
        assert_eq!(s.regions[0].shape, Shape::Ellipsoid { center: vec![0.0, 0.0], semi_axes: vec![1.0, 0.3] });
        let s = with(
            "asymmetric-2d",
            &["region.2={ density = 2.0, shape = { kind = \"ball\", center = [-0.5, 0.0], radius = 0.1 }, \
               layout = { kind = \"lattice\", spacing = 0.012 } }"],
        )?;
        assert_eq!(s.regions.len(), 3);
        assert_eq!(s.regions[2].shape, Shape::Ball { center: vec![-0.5, 0.0], radius: 0.1 });
        // a kind with other fields: the whole table, or a refusal that says so
        let s = with(
            "asymmetric-2d",
            &["physics.scheme={ kind = \"original\", relaxation = 0.1, reset_every = 0, \
               viscosity = { kind = \"monaghan-gingold\", alpha = 0.5, beta = 1.0 } }"],
        )?;
        assert!(matches!(s.physics.scheme, crate::physics::SchemeSpec::Original(ref p) if p.relaxation == 0.1));
        let e = refusal("sedov-2d", &["physics.scheme.kind=original"]);
        assert!(e.contains("unknown field `") && e.contains("physics.scheme={ kind = \"original\""), "{e}");
        // a field the preset leaves out (an empty velocity) can be set too
        assert_eq!(with("square-2d", &["region.0.velocity=[0.1, 0]"])?.regions[0].velocity, [0.1, 0.0]);
        Ok(())
    }

    #[test]
    fn a_wrong_type_names_the_key_and_the_value() {
        let e = refusal("asymmetric-2d", &["t_end=2", "physics.hfact=abc"]);
        assert!(e.starts_with("--set physics.hfact=abc:") && e.contains("string"), "{e}");
        let e = refusal("asymmetric-2d", &["seed=1.5"]);
        assert!(e.starts_with("--set seed=1.5:") && e.contains("u64"), "{e}");
        let e = refusal("asymmetric-2d", &["region.0.shape.semi_axes=1.0,0.3"]);
        assert!(e.starts_with("--set region.0.shape.semi_axes=1.0,0.3:"), "{e}");
        let e = refusal("asymmetric-2d", &["t_end.x=1"]);
        assert!(e.contains("--set t_end.x=1") && e.contains("t_end is a value"), "{e}");
    }

    #[test]
    fn an_out_of_range_value_names_the_key_and_the_field() {
        let e = refusal("asymmetric-2d", &["region.1.density=-3"]);
        assert!(e.starts_with("--set region.1.density=-3:") && e.contains("region[1].density must be positive"), "{e}");
        let e = refusal("asymmetric-2d", &["physics.eos.gamma=0.5"]);
        assert!(e.starts_with("--set physics.eos.gamma=0.5:") && e.contains("physics.eos.gamma"), "{e}");
        let e = refusal("asymmetric-2d", &["region.0.shape.semi_axes=[1.0]"]);
        assert!(e.starts_with("--set region.0.shape.semi_axes=[1.0]:") && e.contains("2 components"), "{e}");
        let e = refusal("asymmetric-2d", &["region.5.density=1"]);
        assert!(e.contains("region has 2 entries (indices 0 to 1)"), "{e}");
    }

    #[test]
    fn an_unknown_key_suggests_the_closest_one() {
        let e = refusal("asymmetric-2d", &["physcs.hfact=1.3"]);
        assert!(e.contains("unknown key 'physcs.hfact' (did you mean 'physics.hfact'?)"), "{e}");
        let e = refusal("asymmetric-2d", &["region.1.densty=3"]);
        assert!(e.contains("(did you mean 'region.1.density'?)"), "{e}");
        let e = refusal("asymmetric-2d", &["physics.eos.gama=1.4"]);
        assert!(e.contains("(did you mean 'physics.eos.gamma'?)"), "{e}");
        // a field the scene leaves out is suggested from the type's own field list
        let e = refusal("square-2d", &["region.0.velocty=[0.1, 0]"]);
        assert!(e.contains("(did you mean 'region.0.velocity'?)"), "{e}");
        assert!(Override::parse("=3").is_err() && Override::parse("a..b=3").is_err() && Override::parse("x").is_err());
    }

    #[test]
    fn levenshtein_counts_edits() {
        assert_eq!(levenshtein("kitten", "sitting"), 3);
        assert_eq!(levenshtein("", "abc"), 3);
        assert_eq!(levenshtein("physics.hfact", "physics.hfact"), 0);
    }
}
