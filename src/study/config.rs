//! Study files (design.md §5.2): TOML → a spanned document → values checked against the
//! parameter registry (`param`), every error naming the file, the line and the key → a
//! validated [`Study`]. The registry decides which keys exist, their types, defaults and
//! checks; this file knows only `name`, `scene`, `[mesh] element_size` and the seed range.

use super::grid::{Axis, Grid};
use super::StudyError;
use crate::param::{self, checks, InId, Kind, ParamDef, Params, Scope, Value};
use crate::scene::SceneKind;
use std::path::{Path, PathBuf};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// The most cases one study may expand to (a larger grid is refused before anything is
/// allocated; split it into several studies or shards).
pub const MAX_CASES: u64 = 10_000_000;

/// The most levels one load path may have.
pub const MAX_LEVELS: usize = 10_000;

fn section_check(v: &Value, scene: SceneKind) -> Result<(), String> {
    let x = checks::float(v);
    let Some((lx, ly)) = scene.sides() else { return Ok(()) };
    let (axis, len) = if scene == SceneKind::Shear { ("y", ly) } else { ("x", lx) };
    if x.is_finite() && (0.0..=len).contains(&x) { Ok(()) } else { Err(format!("the section {axis} = {x} mm lies outside the sheet [0, {len}]")) }
}

/// Write `fields/<case_id>.nc`.
pub static FIELDS: ParamDef = ParamDef {
    table: "output",
    key: "fields",
    column: None,
    kind: Kind::Bool,
    unit: "",
    doc: "write fields/<case_id>.nc",
    in_id: InId::Never,
    scope: Scope::Study,
    axis: None,
    range: false,
    default: |_| Value::Bool(true),
    check: checks::any,
    applies: checks::every_scene,
    relevant: checks::always,
    label: None,
};

/// Write `history.parquet`.
pub static HISTORY: ParamDef = ParamDef { key: "history", doc: "write history.parquet", ..FIELDS };

/// The section line of the wrinkle metrics, mm.
pub static SECTION_AT: ParamDef = ParamDef {
    key: "section_at",
    kind: Kind::Float,
    unit: "mm",
    doc: "section line of the wrinkle metrics: y = ... (shear) or x = ... (tension); default mid-height / mid-length",
    default: |s| {
        Value::Float(match s.sides() {
            None => 0.0,
            Some((lx, ly)) => 0.5 * if s == SceneKind::Shear { ly } else { lx },
        })
    },
    check: section_check,
    applies: SceneKind::is_membrane,
    ..FIELDS
};

/// Write `vtu/<case_id>.vtu` and `cases.pvd` (ParaView).
pub static VTU: ParamDef = ParamDef { key: "vtu", doc: "write vtu/<case_id>.vtu and cases.pvd for ParaView", default: |_| Value::Bool(false), ..FIELDS };

/// The `[output]` parameters, in registry order.
pub static OUTPUT_PARAMS: &[&ParamDef] = &[&FIELDS, &HISTORY, &SECTION_AT, &VTU];

/// What a study writes besides the summary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputSettings {
    /// Write `fields/<case_id>.nc`.
    pub fields: bool,
    /// Write `history.parquet`.
    pub history: bool,
    /// Section line for the wrinkle metrics, mm: y for shear, x for tension (None: toggle).
    pub section_at: Option<f64>,
    /// Write `vtu/<case_id>.vtu` and `cases.pvd`.
    pub vtu: bool,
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
    /// The study-wide values (scope `Study`) and every default.
    pub base: Params,
    /// Outputs.
    pub output: OutputSettings,
    /// `[mesh] element_size` as given (mm), when the meshes came from it.
    pub element_size: Option<Vec<f64>>,
    /// The file it came from.
    pub path: PathBuf,
}

/// Line (1-based) of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())].iter().filter(|&&b| b == b'\n').count() + 1
}

/// Turns spans into errors that name the file, the line and the key.
struct Checker<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Checker<'_> {
    fn err(&self, key: &str, span: std::ops::Range<usize>, message: impl Into<String>) -> StudyError {
        StudyError::Invalid { path: self.path.to_path_buf(), line: line_of(self.text, span.start), key: key.to_string(), message: message.into() }
    }

    /// One TOML scalar as a value of `def`'s kind.
    fn scalar(&self, def: &ParamDef, v: &Spanned<DeValue>) -> Result<Value, StudyError> {
        let key = def.dotted();
        let found = |what: &str| self.err(&key, v.span(), format!("expected {}, found {what}", def.kind.expecting()));
        match (def.kind, v.get_ref()) {
            (Kind::Float, DeValue::Float(f)) => f.as_str().replace('_', "").parse::<f64>().map(Value::Float).map_err(|_| found("an unreadable float")),
            (Kind::Float, DeValue::Integer(i)) => i64::from_str_radix(i.as_str(), i.radix()).map(|x| Value::Float(x as f64)).map_err(|_| found("an integer out of range")),
            (Kind::UInt, DeValue::Integer(i)) => match i64::from_str_radix(i.as_str(), i.radix()) {
                Ok(x) if x >= 0 => Ok(Value::UInt(x as u64)),
                Ok(x) => Err(found(&format!("{x}"))),
                Err(_) => Err(found("an integer out of range")),
            },
            (Kind::Bool, DeValue::Boolean(b)) => Ok(Value::Bool(*b)),
            (Kind::Levels, DeValue::Array(items)) => {
                if items.is_empty() {
                    return Err(self.err(&key, v.span(), "an empty list has no level (leave the key out for one solve)"));
                }
                if items.len() > MAX_LEVELS {
                    return Err(self.err(&key, v.span(), format!("{} levels are more than the {MAX_LEVELS} one case may take", items.len())));
                }
                let mut levels = Vec::with_capacity(items.len());
                for x in items {
                    let number = match x.get_ref() {
                        DeValue::Float(f) => f.as_str().replace('_', "").parse::<f64>().ok(),
                        DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix()).ok().map(|n| n as f64),
                        other => return Err(self.err(&key, x.span(), format!("expected a number as a level, found {}", article(other.type_str())))),
                    };
                    levels.push(number.ok_or_else(|| self.err(&key, x.span(), "an unreadable number"))?);
                }
                Ok(Value::levels(levels))
            }
            (Kind::Choice(names), DeValue::String(s)) => names
                .iter()
                .find(|n| **n == s.as_ref())
                .map(|n| Value::Text(n))
                .ok_or_else(|| self.err(&key, v.span(), format!("unknown value '{s}' (expected {})", def.kind.expecting()))),
            (_, other) => Err(found(&article(other.type_str()))),
        }
    }

    /// A parameter's values: a scalar, a list, or (seeds) an inclusive range.
    fn values(&self, def: &ParamDef, v: &Spanned<DeValue>) -> Result<Vec<Value>, StudyError> {
        let key = def.dotted();
        // A list of numbers is one value of a levels parameter; a list of lists, an axis.
        let axis_of_levels = |items: &[Spanned<DeValue>]| !items.is_empty() && items.iter().all(|x| matches!(x.get_ref(), DeValue::Array(_)));
        match v.get_ref() {
            DeValue::Array(items) if def.kind == Kind::Levels && !axis_of_levels(items) => Ok(vec![self.scalar(def, v)?]),
            DeValue::Array(items) => {
                if def.scope == Scope::Study {
                    return Err(self.err(&key, v.span(), "takes one value for the whole study, not a list"));
                }
                if items.is_empty() {
                    return Err(self.err(&key, v.span(), "an empty list gives an empty grid"));
                }
                if items.len() as u64 > MAX_CASES {
                    return Err(self.err(&key, v.span(), format!("a list of {} values is more than the {MAX_CASES} cases a study may have", items.len())));
                }
                items.iter().map(|x| self.scalar(def, x)).collect()
            }
            DeValue::Table(t) if def.range => {
                let bound = |name: &str| -> Result<u64, StudyError> {
                    let (_, x) = t.iter().find(|(k, _)| k.get_ref().as_ref() == name).ok_or_else(|| self.err(&key, v.span(), "a range needs both 'from' and 'to'"))?;
                    match self.scalar(def, x)? {
                        Value::UInt(n) => Ok(n),
                        _ => Err(self.err(&key, x.span(), "a range bound must be an integer")),
                    }
                };
                let (from, to) = (bound("from")?, bound("to")?);
                if let Some((k, _)) = t.iter().find(|(k, _)| !matches!(k.get_ref().as_ref(), "from" | "to")) {
                    return Err(self.err(&key, k.span(), format!("unknown key '{}' in a range (expected 'from' and 'to')", k.get_ref())));
                }
                if from > to {
                    return Err(self.err(&key, v.span(), format!("inverted range: from = {from} > to = {to}")));
                }
                if to - from >= MAX_CASES {
                    return Err(self.err(&key, v.span(), format!("the range {from}..={to} has more than the {MAX_CASES} cases a study may have")));
                }
                Ok((from..=to).map(Value::UInt).collect())
            }
            _ => Ok(vec![self.scalar(def, v)?]),
        }
    }
}

/// "a string", "an integer", … for a TOML type name.
fn article(type_str: &str) -> String {
    if type_str.starts_with(['a', 'e', 'i', 'o', 'u']) { format!("an {type_str}") } else { format!("a {type_str}") }
}

/// The scenes a parameter applies to, for messages.
fn scenes_of(def: &ParamDef) -> String {
    SceneKind::ALL.into_iter().filter(|s| (def.applies)(*s)).map(SceneKind::name).collect::<Vec<_>>().join(", ")
}

impl Study {
    /// Read and validate a study file.
    pub fn load(path: &Path) -> Result<Study, StudyError> {
        let bytes = std::fs::read(path).map_err(|e| StudyError::Io { path: path.to_path_buf(), message: e.to_string() })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let line = line_of(std::str::from_utf8(&e.as_bytes()[..at]).unwrap_or(""), at);
            StudyError::Parse { path: path.to_path_buf(), line, message: format!("not UTF-8 text (byte {at})") }
        })?;
        Study::parse(&text, path)
    }

    /// Validate study text (`path` names it in errors).
    pub fn parse(text: &str, path: &Path) -> Result<Study, StudyError> {
        let doc = DeTable::parse(text).map_err(|e| {
            let mut message = e.message().trim().to_string();
            // The parser's "duplicate key" does not say which: name it from the span.
            if let Some(span) = e.span().filter(|sp| sp.end <= text.len() && text.is_char_boundary(sp.start) && text.is_char_boundary(sp.end)) {
                let key = text[span].trim();
                if message.contains("duplicate") && !key.is_empty() && key.len() < 100 && !key.contains('\n') {
                    let table = text[..e.span().map_or(0, |s| s.start)].lines().rev().find_map(|l| l.trim().strip_prefix('[').and_then(|t| t.split(']').next()).map(|t| t.trim().trim_matches('[').to_string()));
                    message = match table {
                        Some(t) if !key.starts_with('[') => format!("{message} '{t}.{key}'"),
                        _ => format!("{message} '{key}'"),
                    };
                }
            }
            StudyError::Parse { path: path.to_path_buf(), line: e.span().map_or(0, |s| line_of(text, s.start)), message }
        })?;
        let c = Checker { path, text };
        let doc = doc.get_ref();
        let top = |key: &str| doc.iter().find(|(k, _)| k.get_ref().as_ref() == key);
        let text_of = |key: &str| -> Result<(String, std::ops::Range<usize>), StudyError> {
            let (_, v) = top(key).ok_or_else(|| StudyError::Invalid { path: path.to_path_buf(), line: 1, key: key.into(), message: format!("missing key '{key}'") })?;
            match v.get_ref() {
                DeValue::String(s) => Ok((s.to_string(), v.span())),
                other => Err(c.err(key, v.span(), format!("expected a string, found {}", article(other.type_str())))),
            }
        };
        let (name, name_span) = text_of("name")?;
        if name.is_empty() || name.contains(['/', '\\']) || name == "." || name == ".." || name.chars().any(char::is_control) || name.len() > 200 {
            return Err(c.err("name", name_span, format!("{name:?} is not a usable folder name (no '/', '\\', control characters, '.', '..'; at most 200 bytes)")));
        }
        let (scene_name, scene_span) = text_of("scene")?;
        let scene: SceneKind = scene_name.parse().map_err(|m: String| c.err("scene", scene_span, m))?;
        let registry = param::registry();

        // Every key of the file is either a registered parameter, `element_size` or a
        // top-level string; the values are kept per parameter with their spans.
        let mut given: Vec<(&'static ParamDef, Vec<Value>, std::ops::Range<usize>)> = Vec::new();
        let mut element_size: Option<(Vec<f64>, std::ops::Range<usize>)> = None;
        for (k, v) in doc.iter() {
            let table = k.get_ref().as_ref();
            if matches!(table, "name" | "scene") {
                continue;
            }
            if !registry.iter().any(|d| d.table == table) {
                return Err(c.err(table, k.span(), format!("unknown key '{table}' (expected name, scene or a table: mesh, geometry, material, load, imperfection, solver, output)")));
            }
            let DeValue::Table(entries) = v.get_ref() else {
                return Err(c.err(table, v.span(), format!("'{table}' must be a table ([{table}])")));
            };
            for (key, value) in entries.iter() {
                let key_name = key.get_ref().as_ref();
                let dotted = format!("{table}.{key_name}");
                if table == "mesh" && key_name == "element_size" {
                    let sizes = c.values(&ELEMENT_SIZE, value)?;
                    for x in &sizes {
                        (ELEMENT_SIZE.check)(x, scene).map_err(|m| c.err(&dotted, value.span(), m))?;
                    }
                    let sizes = sizes.iter().map(checks::float).collect();
                    element_size = Some((sizes, value.span()));
                    continue;
                }
                let Some(def) = registry.iter().copied().find(|d| d.table == table && d.key == key_name) else {
                    let known: Vec<&str> = registry.iter().filter(|d| d.table == table).map(|d| d.key).collect();
                    return Err(c.err(&dotted, key.span(), format!("unknown key '{key_name}' in [{table}] (expected one of: {})", known.join(", "))));
                };
                if !(def.applies)(scene) {
                    return Err(c.err(&dotted, value.span(), format!("does not apply to scene '{}' (it applies to: {})", scene.name(), scenes_of(def))));
                }
                let values = c.values(def, value)?;
                for (i, x) in values.iter().enumerate() {
                    (def.check)(x, scene).map_err(|m| c.err(&dotted, value.span(), m))?;
                    if values[..i].contains(x) {
                        return Err(c.err(&dotted, value.span(), format!("the value {} appears twice: two cases would have one id", x.canonical())));
                    }
                }
                given.push((def, values, value.span()));
            }
        }

        // A path sets the case's δ or P (its last level): both given would contradict.
        let load_def = crate::scene::load_param(scene);
        if let (Some(_), Some((_, _, span))) = (given.iter().find(|(d, _, _)| std::ptr::eq(*d, &crate::scene::PATH)), given.iter().find(|(d, _, _)| std::ptr::eq(*d, load_def))) {
            return Err(c.err(&load_def.dotted(), span.clone(), format!("give either {} or load.path, not both: a path's last level is the case's {}", load_def.dotted(), load_def.key)));
        }

        // The grid: one axis per case-scope parameter in registry order; parameters sharing
        // an axis name (the mesh) form one axis, a product of their lists or `element_size`.
        let mut base = Params::defaults(scene);
        for (def, values, _) in given.iter().filter(|(d, _, _)| d.scope == Scope::Study) {
            base.set(def, values[0]);
        }
        let list = |def: &'static ParamDef| given.iter().find(|(d, _, _)| std::ptr::eq(*d, def)).map_or_else(|| vec![base.value(def)], |(_, v, _)| v.clone());
        let mut axes: Vec<Axis> = Vec::new();
        for def in registry.iter().copied().filter(|d| d.scope == Scope::Case) {
            match def.axis.and_then(|name| axes.iter_mut().find(|a| a.name == Some(name))) {
                Some(axis) => axis.push_factor(def, list(def)),
                None => axes.push(Axis::new(def, list(def))),
            }
        }
        let mut sizes_given = None;
        if let Some((sizes, span)) = element_size {
            if given.iter().any(|(d, _, _)| d.axis == Some("mesh")) {
                return Err(c.err("mesh.element_size", span, "give either nx/ny or element_size, not both"));
            }
            let Some((lx, ly)) = scene.sides() else {
                return Err(c.err("mesh.element_size", span, "applies to the membrane scenes only"));
            };
            let mut pairs = Vec::new();
            for &h in &sizes {
                let (nx, ny) = ((lx / h).round().max(1.0), (ly / h).round().max(1.0));
                let limit = crate::scene::MAX_ELEMENTS_PER_SIDE as f64;
                if nx > limit || ny > limit {
                    return Err(c.err("mesh.element_size", span, format!("{h} mm gives {nx} x {ny} elements, more than {limit} along a side")));
                }
                pairs.push(vec![Value::UInt(nx as u64), Value::UInt(ny as u64)]);
            }
            let mesh = axes.iter_mut().find(|a| a.name == Some("mesh")).expect("the scene declares the mesh axis");
            mesh.points = pairs;
            sizes_given = Some(sizes);
        }
        let grid = Grid { scene, axes };
        grid.count().ok_or_else(|| c.err("grid", 0..0, format!("the grid has more than the {MAX_CASES} cases a study may have")))?;
        // A non-default value that no case can use (e.g. a line search without the hybrid)
        // would silently vanish from the grid: an error instead.
        let cases = grid.expand(&base);
        for (def, values, span) in &given {
            let default = base.value(def);
            if values.iter().any(|v| *v != default) && def.scope == Scope::Case && !cases.iter().any(|k| k.params.value(def) != default) {
                return Err(c.err(&def.dotted(), span.clone(), format!("no case of this study can use it, so no case is left ({})", def.doc)));
            }
        }
        let output = OutputSettings { fields: base.bool(&FIELDS), history: base.bool(&HISTORY), section_at: scene.is_membrane().then(|| base.f64(&SECTION_AT)), vtu: base.bool(&VTU) };
        Ok(Study { name, scene, grid, base, output, element_size: sizes_given, path: path.to_path_buf() })
    }

    /// The cases of the study, in grid order.
    pub fn cases(&self) -> Vec<super::Case> {
        self.grid.expand(&self.base)
    }

    /// The study with every default filled in, as TOML (written to `study.toml`); it parses
    /// back to the same cases.
    pub fn resolved_toml(&self) -> String {
        let mut doc = toml::Table::new();
        doc.insert("name".into(), toml::Value::String(self.name.clone()));
        doc.insert("scene".into(), toml::Value::String(self.scene.name().into()));
        let to_toml = |v: &Value| match v {
            Value::Float(x) => toml::Value::Float(*x),
            Value::UInt(x) => toml::Value::Integer(i64::try_from(*x).unwrap_or(i64::MAX)),
            Value::Bool(x) => toml::Value::Boolean(*x),
            Value::Text(x) => toml::Value::String(x.to_string()),
            Value::Levels(x) => toml::Value::Array(x.iter().map(|v| toml::Value::Float(*v)).collect()),
        };
        let mut put = |table: &str, key: &str, value: toml::Value| {
            let t = doc.entry(table.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let toml::Value::Table(t) = t {
                t.insert(key.to_string(), value);
            }
        };
        for def in param::registry().into_iter().filter(|d| (d.applies)(self.scene)) {
            let value = match def.scope {
                Scope::Study => to_toml(&self.base.value(def)),
                Scope::Case => {
                    if def.axis == Some("mesh") && self.element_size.is_some() {
                        continue;
                    }
                    // No path is the key left out (an empty path is refused); with a path,
                    // δ or P is its last level and is left out too.
                    let has_path = self.grid.factor(&crate::scene::PATH).iter().any(|v| *v != Value::Levels(&[]));
                    if (std::ptr::eq(def, &crate::scene::PATH) && !has_path) || (std::ptr::eq(def, crate::scene::load_param(self.scene)) && has_path) {
                        continue;
                    }
                    toml::Value::Array(self.grid.factor(def).iter().map(to_toml).collect())
                }
            };
            put(def.table, def.key, value);
        }
        if let Some(sizes) = &self.element_size {
            put("mesh", "element_size", toml::Value::Array(sizes.iter().map(|h| toml::Value::Float(*h)).collect()));
        }
        let body = toml::to_string(&doc).unwrap_or_default();
        format!("# Resolved from {} by wrinkle {}; units mm, N, MPa, s.\n{body}", self.path.display().to_string().replace(['\n', '\r'], " "), env!("CARGO_PKG_VERSION"))
    }
}

/// `[mesh] element_size`: not a case parameter but a generator of the mesh axis (one nx × ny
/// pair per size, mm); declared here for parsing only, outside the registry.
static ELEMENT_SIZE: ParamDef = ParamDef {
    table: "mesh",
    key: "element_size",
    kind: Kind::Float,
    unit: "mm",
    doc: "element side, mm: one mesh per size, nx = round(lx / size), ny = round(ly / size) (membranes)",
    scope: Scope::Case,
    check: checks::finite_positive,
    ..FIELDS
};
