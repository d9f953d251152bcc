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
