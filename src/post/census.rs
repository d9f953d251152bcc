//! A census of equilibria: which of the converged cases of one group (cases equal but for the
//! seed) ended in the same state.
//!
//! **Rule.** Two cases are in the same state when
//! - their tangents have the same number of negative pivots (a minimum and a saddle are
//!   different equilibria), when both are known,
//! - their strain energies agree to `energy_tol` relative to the state's representative
//!   (|E − E_r| ≤ energy_tol · |E_r|), and
//! - their fields agree: d(a, b) = ‖a − b‖ / max(‖a‖, ‖b‖) ≤ `field_tol` over the nodes, where
//!   the membranes' field is the current out-of-plane position z and the mirror image counts
//!   as the same state (d = min over b and −b: a flat sheet is symmetric about its plane), and
//!   the toggle's field is its displacement vector (no mirror: the load has a direction).
//!
//! Without fields (a study with `[output] fields = false`) energy and inertia decide.
//!
//! Defaults (`study::ensemble`), measured on the sheared sheet. 20 seeds at 8 mm (δ = 3 mm):
//! cases with the same crest pattern differ in energy by up to 9e-6 relative (each seed is its
//! own imperfect sheet) and in field by up to 0.09; distinct patterns differ by 1.6e-4 and
//! 0.36 (same crest count) or 3.7e-4 and 1.3 (another crest count), and patterns of one crest
//! count only 1.7e-5 apart in energy differ by 0.17–0.6 in field. 6 seeds at 10 mm (δ = 2 and
//! 3 mm): one pattern (field within 0.008) spreads over 3.5e-5 in energy, and two patterns
//! 2.6e-5 apart differ by 0.37 in field. The field decides; the energy is a guard: so
//! field_tol = 0.1 and energy_tol = 1e-4.
//!
//! **Clustering.** Cases are taken in order of increasing energy (ties by their order in the
//! input); each joins the first existing state whose representative — its lowest-energy case
//! — it matches, or founds a new one. States are numbered 0, 1, … in order of energy, so state
//! 0 is the lowest found. The result depends only on the cases, not on the order given.

/// The rule's tolerances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rule {
    /// Relative energy tolerance.
    pub energy_tol: f64,
    /// Relative field distance tolerance.
    pub field_tol: f64,
    /// The field's mirror image −f counts as the same state.
    pub mirror: bool,
}

/// One converged case: its energy and, when available, its field.
#[derive(Clone, Copy, Debug)]
pub struct Candidate<'a> {
    /// Strain energy, mJ.
    pub energy: f64,
    /// Nodal field (same nodes for every candidate of a group).
    pub field: Option<&'a [f64]>,
    /// Negative pivots of the final tangent.
    pub negative_pivots: Option<u64>,
}

/// d(a, b) of the module rule (0 for two zero fields; 1 for fields of different sizes).
pub fn field_distance(a: &[f64], b: &[f64], mirror: bool) -> f64 {
    if a.len() != b.len() {
        return 1.0;
    }
    let (mut minus, mut plus, mut na, mut nb) = (0.0, 0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        minus += (x - y) * (x - y);
        plus += (x + y) * (x + y);
        na += x * x;
        nb += y * y;
    }
    let scale = na.max(nb).sqrt();
    if scale == 0.0 {
        return 0.0;
    }
    let d = if mirror { minus.min(plus) } else { minus };
    d.sqrt() / scale
}

fn same(a: &Candidate, representative: &Candidate, rule: &Rule) -> bool {
    let energy = (a.energy - representative.energy).abs() <= rule.energy_tol * representative.energy.abs();
    let field = match (a.field, representative.field) {
        (Some(x), Some(y)) => field_distance(x, y, rule.mirror) <= rule.field_tol,
        _ => true,
    };
    let inertia = match (a.negative_pivots, representative.negative_pivots) {
        (Some(x), Some(y)) => x == y,
        _ => true,
    };
    inertia && energy && field
}

/// The state of every candidate (module rule and clustering).
pub fn census(candidates: &[Candidate], rule: &Rule) -> Vec<usize> {
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    order.sort_by(|&i, &j| candidates[i].energy.total_cmp(&candidates[j].energy).then(i.cmp(&j)));
    let mut representatives: Vec<usize> = Vec::new();
    let mut state = vec![0; candidates.len()];
    for i in order {
        match representatives.iter().position(|&r| same(&candidates[i], &candidates[r], rule)) {
            Some(s) => state[i] = s,
            None => {
                state[i] = representatives.len();
                representatives.push(i);
            }
        }
    }
    state
}
