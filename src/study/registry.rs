//! The registry of every study parameter, assembled here, at the top, from the declarations
//! that stay beside their owners (`param` says how one is declared). Its order is fixed: it is
//! the order of grid expansion (the last case-scope parameter varies fastest), of the summary's
//! parameter columns and of the `column=value` text a case id hashes, so it is part of the
//! case-id contract (`tests/data/case_ids.tsv`).

use crate::param::{ParamDef, Params, SceneKind};

/// Every registered parameter, in the fixed order.
pub fn registry() -> Vec<&'static ParamDef> {
    let owners: [&[&'static ParamDef]; 8] = [
        crate::scene::PARAMS,
        crate::scene::elements::PARAMS,
        crate::scene::imperfection::PARAMS,
        crate::scene::toggle::PARAMS,
        crate::solver::params::PARAMS,
        // Grid sequencing came after the solver's keys when ids were first hashed with it.
        super::params::CASE_PARAMS,
        super::params::OUTPUT_PARAMS,
        super::params::CENSUS_PARAMS,
    ];
    owners.into_iter().flatten().copied().collect()
}

/// Every registered parameter at its default for the scene.
pub fn defaults(scene: SceneKind) -> Params {
    Params::defaults(scene, &registry())
}

/// The registered parameter `table.key`.
pub fn find(table: &str, key: &str) -> Option<&'static ParamDef> {
    registry().into_iter().find(|d| d.table == table && d.key == key)
}

/// The study keys as a Markdown table (`wrinkle keys`, checked in as `docs/keys.md`): key,
/// type, unit, the default per scene it applies to, and the declaration's description.
pub fn markdown() -> String {
    let mut out = String::from("| key | type | unit | default | scenes | description |\n|---|---|---|---|---|---|\n");
    for d in registry() {
        let scenes: Vec<SceneKind> = SceneKind::ALL.into_iter().filter(|s| (d.applies)(*s)).collect();
        let defaults: Vec<(SceneKind, String)> = scenes.iter().map(|s| (*s, shown(&d.default_in(*s)))).collect();
        let default = if defaults.windows(2).all(|w| w[0].1 == w[1].1) {
            defaults.first().map_or(String::new(), |(_, v)| v.clone())
        } else {
            defaults.iter().map(|(s, v)| format!("{}: {v}", s.name())).collect::<Vec<_>>().join("; ")
        };
        let names: Vec<&str> = scenes.iter().map(|s| s.name()).collect();
        let scenes = if names.len() == SceneKind::ALL.len() { "all".to_string() } else { names.join(", ") };
        let kind = match d.kind {
            crate::param::Kind::Choice(names) => names.join(" \\| "),
            k => k.expecting(),
        };
        let unit = if d.unit.is_empty() { "" } else { d.unit };
        out.push_str(&format!(
            "| `{}` | {kind} | {unit} | {default} | {scenes} | {} |\n",
            d.dotted(),
            d.doc.replace('|', "\\|")
        ));
    }
    out
}

/// A default as a study file would spell it.
fn shown(v: &crate::param::Value) -> String {
    match v {
        crate::param::Value::Text(t) => format!("`\"{t}\"`"),
        crate::param::Value::Float(x) if x.is_infinite() => "`inf`".into(),
        other => format!("`{}`", other.canonical()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_and_column_is_declared_once() {
        let all = registry();
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                assert!(a.dotted() != b.dotted(), "{} declared twice", a.dotted());
                assert!(a.column.is_none() || a.column != b.column, "column {:?} declared twice", a.column);
            }
        }
    }

    #[test]
    fn every_default_has_its_kind_and_passes_its_check() {
        for scene in SceneKind::ALL {
            for d in registry() {
                let v = d.default_in(scene);
                assert!(d.accepts(&v), "{}: default {v:?} is not {:?}", d.dotted(), d.kind);
                if (d.applies)(scene) {
                    assert_eq!((d.check)(&v, scene), Ok(()), "{} default in {scene:?}", d.dotted());
                }
            }
        }
    }
}
