//! Study files (design.md §5.2): TOML → raw serde structs (`deny_unknown_fields`, every value
//! spanned so that errors can name the line) → a validated, typed [`Study`].

use super::grid::{Grid, SceneKind};
use super::StudyError;
use crate::scene::imperfection::ImperfectionMode;
use crate::solver::Method;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::fmt;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A scalar that study files may give alone or in a list.
pub trait Scalar: Sized + Clone {
    /// What the visitor expects (for error messages).
    const EXPECTING: &'static str;
    /// From a TOML integer.
    fn from_int(_v: i64) -> Result<Self, String> {
        Err(format!("expected {}, found an integer", Self::EXPECTING))
    }
    /// From a TOML float.
    fn from_float(_v: f64) -> Result<Self, String> {
        Err(format!("expected {}, found a float", Self::EXPECTING))
    }
    /// From a TOML string.
    fn from_text(_v: &str) -> Result<Self, String> {
        Err(format!("expected {}, found a string", Self::EXPECTING))
    }
    /// From a TOML boolean.
    fn from_bool(_v: bool) -> Result<Self, String> {
        Err(format!("expected {}, found a boolean", Self::EXPECTING))
    }
}

impl Scalar for f64 {
    const EXPECTING: &'static str = "a number";
    fn from_int(v: i64) -> Result<Self, String> {
        Ok(v as f64)
    }
    fn from_float(v: f64) -> Result<Self, String> {
        Ok(v)
    }
}

impl Scalar for u64 {
    const EXPECTING: &'static str = "a non-negative integer";
    fn from_int(v: i64) -> Result<Self, String> {
        u64::try_from(v).map_err(|_| format!("expected a non-negative integer, found {v}"))
    }
}

impl Scalar for bool {
    const EXPECTING: &'static str = "a boolean";
    fn from_bool(v: bool) -> Result<Self, String> {
        Ok(v)
    }
}

impl Scalar for String {
    const EXPECTING: &'static str = "a string";
    fn from_text(v: &str) -> Result<Self, String> {
        Ok(v.to_string())
    }
}

/// One value or a list of values.
#[derive(Clone, Debug, PartialEq)]
pub struct OneOrMany<T>(pub Vec<T>);

impl<'de, T: Scalar> Deserialize<'de> for OneOrMany<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        impl<'de, T: Scalar> Visitor<'de> for V<T> {
            type Value = OneOrMany<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "{} or a list of them", T::EXPECTING)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                T::from_int(v).map(|x| OneOrMany(vec![x])).map_err(E::custom)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                let i = i64::try_from(v).map_err(|_| E::custom(format!("integer {v} is too large")))?;
                self.visit_i64(i)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                T::from_float(v).map(|x| OneOrMany(vec![x])).map_err(E::custom)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                T::from_text(v).map(|x| OneOrMany(vec![x])).map_err(E::custom)
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<Self::Value, E> {
                T::from_bool(v).map(|x| OneOrMany(vec![x])).map_err(E::custom)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some(Item(x)) = seq.next_element::<Item<T>>()? {
                    out.push(x);
                }
                Ok(OneOrMany(out))
            }
        }
        d.deserialize_any(V(PhantomData))
    }
}

/// A single list element (no nested lists).
struct Item<T>(T);

impl<'de, T: Scalar> Deserialize<'de> for Item<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        impl<'de, T: Scalar> Visitor<'de> for V<T> {
            type Value = Item<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(T::EXPECTING)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                T::from_int(v).map(Item).map_err(E::custom)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                let i = i64::try_from(v).map_err(|_| E::custom(format!("integer {v} is too large")))?;
                self.visit_i64(i)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                T::from_float(v).map(Item).map_err(E::custom)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                T::from_text(v).map(Item).map_err(E::custom)
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<Self::Value, E> {
                T::from_bool(v).map(Item).map_err(E::custom)
            }
        }
        d.deserialize_any(V(PhantomData))
    }
}

/// Seeds: one integer, a list, or an inclusive range `{ from = 1, to = 20 }`.
#[derive(Clone, Debug, PartialEq)]
pub enum Seeds {
    /// Explicit seeds.
    List(Vec<u64>),
    /// Inclusive range.
    Range {
        /// First seed.
        from: u64,
        /// Last seed (inclusive).
        to: u64,
    },
}

impl<'de> Deserialize<'de> for Seeds {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Seeds;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a non-negative integer, a list of them, or { from = A, to = B }")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Seeds, E> {
                u64::from_int(v).map(|s| Seeds::List(vec![s])).map_err(E::custom)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Seeds, E> {
                Ok(Seeds::List(vec![v]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Seeds, A::Error> {
                let mut out = Vec::new();
                while let Some(Item(x)) = seq.next_element::<Item<u64>>()? {
                    out.push(x);
                }
                Ok(Seeds::List(out))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Seeds, A::Error> {
                let (mut from, mut to) = (None, None);
                while let Some(k) = map.next_key::<String>()? {
                    let v: Item<u64> = map.next_value()?;
                    match k.as_str() {
                        "from" => from = Some(v.0),
                        "to" => to = Some(v.0),
                        other => return Err(de::Error::custom(format!("unknown key '{other}' in a seed range (expected 'from' and 'to')"))),
                    }
                }
                match (from, to) {
                    (Some(from), Some(to)) => Ok(Seeds::Range { from, to }),
                    _ => Err(de::Error::custom("a seed range needs both 'from' and 'to'")),
                }
            }
        }
        d.deserialize_any(V)
    }
}

type P<T> = Option<Spanned<OneOrMany<T>>>;

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawStudy {
    name: Spanned<String>,
    scene: Spanned<String>,
    mesh: Option<RawMesh>,
    geometry: Option<RawGeometry>,
    material: Option<RawMaterial>,
    load: Option<RawLoad>,
    imperfection: Option<RawImperfection>,
    solver: Option<RawSolver>,
    output: Option<RawOutput>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RawMesh {
    nx: P<u64>,
    ny: P<u64>,
    element_size: P<f64>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RawGeometry {
    thickness: P<f64>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    #[serde(rename = "E")]
    e: P<f64>,
    nu: P<f64>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RawLoad {
    delta: P<f64>,
    #[serde(rename = "P")]
    p: P<f64>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RawImperfection {
    amplitude: P<f64>,
    seed: Option<Spanned<Seeds>>,
    mode: P<String>,
    antisymmetric: P<f64>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RawSolver {
    method: P<String>,
    alpha: P<f64>,
    beta: P<f64>,
    r_tol_initial: P<f64>,
    u_tol_initial: P<f64>,
    r_tol: P<f64>,
    u_tol: P<f64>,
    nr_max_iter: P<u64>,
    max_steps: P<u64>,
    history_stride: Option<Spanned<u64>>,
    line_search: P<bool>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    fields: Option<bool>,
    history: Option<bool>,
    section_at: Option<Spanned<f64>>,
}

/// What a study writes besides the summary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputSettings {
    /// Write `fields/<case_id>.nc`.
    pub fields: bool,
    /// Write `history.parquet`.
    pub history: bool,
    /// Section line for the wrinkle metrics, mm: y for shear, x for tension (None = middle).
    pub section_at: Option<f64>,
}

/// A validated study.
#[derive(Clone, Debug)]
pub struct Study {
    /// Output folder name.
    pub name: String,
    /// Scene of every case.
    pub scene: SceneKind,
    /// The parameter grid.
    pub grid: Grid,
    /// Outputs.
    pub output: OutputSettings,
    /// Record every n-th DR step in the history.
    pub history_stride: usize,
    /// The file it came from.
    pub path: PathBuf,
}

/// Line (1-based) of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].bytes().filter(|&b| b == b'\n').count() + 1
}

/// Validates values against rules, naming the key and its line.
struct Checker<'a> {
    path: &'a Path,
    text: &'a str,
}

impl<'a> Checker<'a> {
    fn err(&self, key: &str, span: std::ops::Range<usize>, message: String) -> StudyError {
        StudyError::Invalid { path: self.path.to_path_buf(), line: line_of(self.text, span.start), key: key.to_string(), message }
    }

    /// Take a list parameter, defaulting to `default`, checking each value with `ok`.
    fn list<T: Clone + fmt::Debug>(&self, key: &str, raw: P<T>, default: T, ok: impl Fn(&T) -> Result<(), String>) -> Result<Vec<T>, StudyError> {
        match raw {
            None => Ok(vec![default]),
            Some(s) => {
                let span = s.span();
                let v = s.into_inner().0;
                if v.is_empty() {
                    return Err(self.err(key, span, "an empty list gives an empty grid".into()));
                }
                for x in &v {
                    ok(x).map_err(|m| self.err(key, span.clone(), m))?;
                }
                Ok(v)
            }
        }
    }
}

fn finite_positive(x: &f64) -> Result<(), String> {
    if x.is_finite() && *x > 0.0 { Ok(()) } else { Err(format!("must be finite and > 0, got {x}")) }
}

fn finite(x: &f64) -> Result<(), String> {
    if x.is_finite() { Ok(()) } else { Err(format!("must be finite, got {x}")) }
}

impl Study {
    /// Read and validate a study file.
    pub fn load(path: &Path) -> Result<Study, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|e| StudyError::Io { path: path.to_path_buf(), message: e.to_string() })?;
        Study::parse(&text, path)
    }

    /// Validate study text (`path` names it in errors).
    pub fn parse(text: &str, path: &Path) -> Result<Study, StudyError> {
        let raw: RawStudy = toml::from_str(text).map_err(|e| StudyError::Parse {
            path: path.to_path_buf(),
            line: e.span().map_or(0, |s| line_of(text, s.start)),
            message: e.message().trim().to_string(),
        })?;
        let c = Checker { path, text };
        let name_span = raw.name.span();
        let name = raw.name.into_inner();
        if name.is_empty() || name.contains(['/', '\\']) || name == "." || name == ".." {
            return Err(c.err("name", name_span, format!("'{name}' is not a usable folder name")));
        }
        let scene_span = raw.scene.span();
        let scene: SceneKind = raw.scene.get_ref().parse().map_err(|m: String| c.err("scene", scene_span, m))?;
        let d = scene.defaults();
        let mesh = raw.mesh.unwrap_or_default();
        let geometry = raw.geometry.unwrap_or_default();
        let material = raw.material.unwrap_or_default();
        let load = raw.load.unwrap_or_default();
        let imp = raw.imperfection.unwrap_or_default();
        let solver = raw.solver.unwrap_or_default();
        let output = raw.output.unwrap_or_default();
        let at_least_one = |x: &u64| if *x >= 1 { Ok(()) } else { Err(format!("must be >= 1, got {x}")) };
        // The load key of the scene; the other one is an error, not silently ignored.
        let (load_key, load_raw, other) = match scene {
            SceneKind::Toggle => ("load.P", load.p, load.delta.map(|s| ("load.delta", s.span()))),
            _ => ("load.delta", load.delta, load.p.map(|s| ("load.P", s.span()))),
        };
        if let Some((k, span)) = other {
            return Err(c.err(k, span, format!("does not apply to scene '{}' (use {load_key})", scene.name())));
        }
        let seeds = match imp.seed {
            None => vec![d.seed],
            Some(s) => {
                let span = s.span();
                match s.into_inner() {
                    Seeds::List(v) if v.is_empty() => return Err(c.err("imperfection.seed", span, "an empty list gives an empty grid".into())),
                    Seeds::List(v) => v,
                    Seeds::Range { from, to } if from > to => {
                        return Err(c.err("imperfection.seed", span, format!("inverted range: from = {from} > to = {to}")));
                    }
                    Seeds::Range { from, to } => (from..=to).collect(),
                }
            }
        };
        let methods = c.list("solver.method", solver.method, d.method.name().to_string(), |m| m.parse::<Method>().map(|_| ()).map_err(|e| e.to_string()))?;
        let modes = c.list("imperfection.mode", imp.mode, "geometry".to_string(), |m| match m.as_str() {
            "geometry" | "displacement" => Ok(()),
            other => Err(format!("unknown mode '{other}' (expected geometry or displacement)")),
        })?;
        let amplitude_span = imp.amplitude.as_ref().map(|s| s.span());
        let amplitude = c.list("imperfection.amplitude", imp.amplitude, d.amplitude, |x| {
            if x.is_finite() && *x >= 0.0 { Ok(()) } else { Err(format!("must be finite and >= 0, got {x}")) }
        })?;
        if scene == SceneKind::Toggle && amplitude.iter().any(|&a| a > 0.0) {
            return Err(c.err("imperfection.amplitude", amplitude_span.unwrap_or(0..0), "the toggle takes no random imperfection; use imperfection.antisymmetric (mm)".into()));
        }
        let antisymmetric_span = imp.antisymmetric.as_ref().map(|s| s.span());
        let antisymmetric = c.list("imperfection.antisymmetric", imp.antisymmetric, 0.0, finite)?;
        if scene != SceneKind::Toggle && antisymmetric.iter().any(|&a| a != 0.0) {
            return Err(c.err("imperfection.antisymmetric", antisymmetric_span.unwrap_or(0..0), "applies to the toggle only".into()));
        }
        let tolerance = |x: &f64| if x.is_finite() && *x > 0.0 && *x < 1.0 { Ok(()) } else { Err(format!("must lie in (0, 1), got {x}")) };
        let fraction = |x: &f64| if x.is_finite() && *x > 0.0 && *x <= 1.0 { Ok(()) } else { Err(format!("must lie in (0, 1], got {x}")) };
        let meshes = match mesh.element_size {
            None => {
                let nx = c.list("mesh.nx", mesh.nx, d.nx, at_least_one)?;
                let ny = c.list("mesh.ny", mesh.ny, d.ny, at_least_one)?;
                nx.iter().flat_map(|&a| ny.iter().map(move |&b| (a, b))).collect()
            }
            Some(size) => {
                let span = size.span();
                if mesh.nx.is_some() || mesh.ny.is_some() {
                    return Err(c.err("mesh.element_size", span, "give either nx/ny or element_size, not both".into()));
                }
                let Some((lx, ly)) = scene.sides() else {
                    return Err(c.err("mesh.element_size", span, "applies to the membrane scenes only".into()));
                };
                let sizes = c.list("mesh.element_size", Some(size), 0.0, finite_positive)?;
                let mut pairs = Vec::new();
                for h in sizes {
                    let (nx, ny) = ((lx / h).round().max(1.0) as u64, (ly / h).round().max(1.0) as u64);
                    pairs.push((nx, ny));
                }
                pairs
            }
        };
        let line_search_span = solver.line_search.as_ref().map(|s| s.span());
        let grid = Grid {
            mesh: meshes,
            thickness: c.list("geometry.thickness", geometry.thickness, d.thickness, finite_positive)?,
            youngs_modulus: c.list("material.E", material.e, d.youngs_modulus, finite_positive)?,
            poisson_ratio: c.list("material.nu", material.nu, d.poisson_ratio, |x| {
                if x.is_finite() && *x > -1.0 && *x < 0.5 { Ok(()) } else { Err(format!("must lie in (-1, 0.5), got {x}")) }
            })?,
            load: c.list(load_key, load_raw, d.load, finite)?,
            amplitude,
            seed: seeds,
            mode: modes.iter().map(|m| if m == "displacement" { ImperfectionMode::Displacement } else { ImperfectionMode::Geometry }).collect(),
            antisymmetric,
            method: methods.iter().map(|m| m.parse().expect("validated above")).collect(),
            alpha: c.list("solver.alpha", solver.alpha, 0.1, fraction)?,
            beta: c.list("solver.beta", solver.beta, 0.1, fraction)?,
            r_tol_initial: c.list("solver.r_tol_initial", solver.r_tol_initial, d.r_tol_initial, tolerance)?,
            u_tol_initial: c.list("solver.u_tol_initial", solver.u_tol_initial, d.r_tol_initial, tolerance)?,
            r_tol: c.list("solver.r_tol", solver.r_tol, 1e-10, tolerance)?,
            u_tol: c.list("solver.u_tol", solver.u_tol, 1e-10, tolerance)?,
            nr_max_iter: c.list("solver.nr_max_iter", solver.nr_max_iter, 30, at_least_one)?,
            max_steps: c.list("solver.max_steps", solver.max_steps, 2_000_000, at_least_one)?,
            line_search: c.list("solver.line_search", solver.line_search, false, |_| Ok(()))?,
        };
        if let Some(span) = line_search_span.filter(|_| grid.expand(scene, 1).is_empty()) {
            return Err(c.err("solver.line_search", span, "applies to the hybrid only, and no method of this study is the hybrid: no case is left".into()));
        }
        let history_stride = match solver.history_stride {
            None => 1,
            Some(s) if *s.get_ref() >= 1 => *s.get_ref() as usize,
            Some(s) => return Err(c.err("solver.history_stride", s.span(), "must be >= 1".into())),
        };
        let section_at = match output.section_at {
            None => None,
            Some(s) => {
                let span = s.span();
                let v = s.into_inner();
                let Some((lx, ly)) = scene.sides() else {
                    return Err(c.err("output.section_at", span, "applies to the membrane scenes only".into()));
                };
                let (axis, len) = if scene == SceneKind::Shear { ("y", ly) } else { ("x", lx) };
                if !(v.is_finite() && (0.0..=len).contains(&v)) {
                    return Err(c.err("output.section_at", span, format!("the section {axis} = {v} mm lies outside the sheet [0, {len}]")));
                }
                Some(v)
            }
        };
        Ok(Study {
            name,
            scene,
            grid,
            output: OutputSettings { fields: output.fields.unwrap_or(true), history: output.history.unwrap_or(true), section_at },
            history_stride,
            path: path.to_path_buf(),
        })
    }

    /// The study with every default filled in, as TOML (written to `study.toml`).
    pub fn resolved_toml(&self) -> String {
        let g = &self.grid;
        let f = |v: &[f64]| format!("[{}]", v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", "));
        let u = |v: &[u64]| format!("[{}]", v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", "));
        let s = |v: Vec<&str>| format!("[{}]", v.iter().map(|x| format!("\"{x}\"")).collect::<Vec<_>>().join(", "));
        let b = |v: &[bool]| format!("[{}]", v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", "));
        let load_key = if self.scene == SceneKind::Toggle { "P" } else { "delta" };
        let mut out = String::new();
        out.push_str(&format!("# Resolved from {} by wrinkle {}; units mm, N, MPa.\n", self.path.display(), env!("CARGO_PKG_VERSION")));
        out.push_str(&format!("name = \"{}\"\nscene = \"{}\"\n\n", self.name, self.scene.name()));
        // Pairs cannot be written as nx × ny lists in general: one [[mesh]] entry each is not
        // part of the study format, so write the pairs as element counts when they form a
        // product, and as a comment otherwise.
        let nx: Vec<u64> = g.mesh.iter().map(|m| m.0).collect();
        let ny: Vec<u64> = g.mesh.iter().map(|m| m.1).collect();
        let (mut ux, mut uy) = (nx.clone(), ny.clone());
        ux.dedup();
        uy.sort();
        uy.dedup();
        if ux.len() * uy.len() == g.mesh.len() {
            out.push_str(&format!("[mesh]\nnx = {}\nny = {}\n\n", u(&ux), u(&uy)));
        } else {
            let sizes: Vec<f64> = g.mesh.iter().map(|m| self.scene.sides().map_or(0.0, |(lx, _)| lx / m.0 as f64)).collect();
            out.push_str(&format!("[mesh]\n# meshes (nx, ny): {:?}\nelement_size = {}\n\n", g.mesh, f(&sizes)));
        }
        out.push_str(&format!("[geometry]\nthickness = {}\n\n", f(&g.thickness)));
        out.push_str(&format!("[material]\nE = {}\nnu = {}\n\n", f(&g.youngs_modulus), f(&g.poisson_ratio)));
        out.push_str(&format!("[load]\n{load_key} = {}\n\n", f(&g.load)));
        out.push_str(&format!(
            "[imperfection]\namplitude = {}\nseed = {}\nmode = {}\nantisymmetric = {}\n\n",
            f(&g.amplitude),
            u(&g.seed),
            s(g.mode.iter().map(|m| m.name()).collect()),
            f(&g.antisymmetric)
        ));
        out.push_str(&format!(
            "[solver]\nmethod = {}\nalpha = {}\nbeta = {}\nr_tol_initial = {}\nu_tol_initial = {}\nr_tol = {}\nu_tol = {}\nnr_max_iter = {}\nmax_steps = {}\nline_search = {}\nhistory_stride = {}\n\n",
            s(g.method.iter().map(|m| m.name()).collect()),
            f(&g.alpha),
            f(&g.beta),
            f(&g.r_tol_initial),
            f(&g.u_tol_initial),
            f(&g.r_tol),
            f(&g.u_tol),
            u(&g.nr_max_iter),
            u(&g.max_steps),
            b(&g.line_search),
            self.history_stride
        ));
        out.push_str(&format!("[output]\nfields = {}\nhistory = {}\n", self.output.fields, self.output.history));
        if let Some(v) = self.output.section_at {
            out.push_str(&format!("section_at = {v:?}\n"));
        }
        out
    }
}
