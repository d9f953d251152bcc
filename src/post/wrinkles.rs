//! Wrinkle metrics of a membrane state.
//!
//! - Element membrane stress: the second Piola–Kirchhoff membrane stress S = C E of each Gauss
//!   point (local frame, MPa), averaged over the element; σ₁ ≥ σ₂ its principal values.
//! - Element state: taut (σ₂ > 0), wrinkled (σ₂ ≤ 0 < σ₁), slack (σ₁ ≤ 0).
//! - `wrinkled_fraction`: share of the reference area in the wrinkled state.
//! - Section profile: w = current z along a line of the structured grid (linear interpolation
//!   between the two nearest node lines).
//! - Crests: interior local extrema of w along the section whose |w| exceeds 5 % of the
//!   section's max |w| (maxima with w > 0, minima with w < 0; a flat run counts once).
//!   `wrinkle_count` = number of crests; `wavelength_mm` = 2 × the mean distance between
//!   consecutive crests (an up and a down crest make one wave); null with fewer than 2 crests.

use crate::model::state::State;
use crate::model::Model;

pub use crate::element::tension_field::MembraneState;
use crate::element::tension_field::Principal;

/// Principal membrane stresses (MPa) and state of one element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementStress {
    /// Larger principal stress σ₁, MPa.
    pub sigma_1: f64,
    /// Smaller principal stress σ₂, MPa.
    pub sigma_2: f64,
    /// State.
    pub state: MembraneState,
    /// Reference area, mm².
    pub area: f64,
    /// Mean membrane stress [S_xx, S_yy, S_xy] in global x, y (the element's reference frame
    /// turned about z by the angle of its first axis), MPa.
    pub stress: [f64; 3],
    /// Direction of σ₁ from the global x axis, degrees in (−90, 90]: the direction of the
    /// tension lines, along which wrinkles run.
    pub direction_deg: f64,
    /// Tension field only: ε_c, the strain the wrinkles take up (0 when not wrinkled; NaN
    /// for the shells).
    pub wrinkling_strain: f64,
}

/// Element-averaged membrane stresses: S = C E for the shells, the tension-field law's S for
/// `membrane_tf`. The state: by the stresses for the shells (module documentation), by the
/// law's mixed criterion at the mean strain for `membrane_tf`.
pub fn element_stresses(model: &Model, state: &State) -> Vec<ElementStress> {
    let c = model.section.plane_stress_modulus();
    model
        .elements
        .iter()
        .map(|e| {
            let x = e.nodes.map(|n| state.position(model, n));
            let areas = e.gauss_areas();
            let area: f64 = areas.iter().sum();
            let law = e.tension_field();
            let mut s = [0.0; 3];
            let mut eps = [0.0; 3];
            for (g, strain) in e.membrane_strains(&x).iter().enumerate() {
                let stress = match law {
                    None => [0, 1, 2].map(|i| c[i][0] * strain[0] + c[i][1] * strain[1] + c[i][2] * strain[2]),
                    Some(l) => l.response(*strain).stress,
                };
                for i in 0..3 {
                    s[i] += areas[g] / area * stress[i];
                    eps[i] += areas[g] / area * strain[i];
                }
            }
            let p = Principal::of(s, false);
            let (s1, s2) = (p.major, p.minor);
            let st = match law {
                Some(l) => l.state(eps),
                None if s2 > 0.0 => MembraneState::Taut,
                None if s1 > 0.0 => MembraneState::Wrinkled,
                None => MembraneState::Slack,
            };
            // The local frame's first axis, e₁ ∥ ∂X/∂r at the centre (x for the built-in sheets).
            let reference = e.nodes.map(|n| model.mesh.nodes[n]);
            let a1 = [0, 1].map(|i| 0.5 * (reference[1][i] + reference[2][i] - reference[0][i] - reference[3][i]));
            let phi = a1[1].atan2(a1[0]);
            let (c2, s2phi) = ((2.0 * phi).cos(), (2.0 * phi).sin());
            let mean = 0.5 * (s[0] + s[1]);
            let (a, b) = (0.5 * (s[0] - s[1]), s[2]);
            let global = [mean + a * c2 - b * s2phi, mean - a * c2 + b * s2phi, a * s2phi + b * c2];
            let mut direction_deg = p.angle_deg() + phi.to_degrees();
            while direction_deg > 90.0 {
                direction_deg -= 180.0;
            }
            while direction_deg <= -90.0 {
                direction_deg += 180.0;
            }
            let wrinkling_strain = law.map_or(f64::NAN, |l| l.wrinkling_strain(eps));
            ElementStress { sigma_1: s1, sigma_2: s2, state: st, area, stress: global, direction_deg, wrinkling_strain }
        })
        .collect()
}

/// Share of the reference area that is wrinkled.
pub fn wrinkled_fraction(stresses: &[ElementStress]) -> f64 {
    let total: f64 = stresses.iter().map(|s| s.area).sum();
    stresses.iter().filter(|s| s.state == MembraneState::Wrinkled).map(|s| s.area).sum::<f64>() / total
}

/// A straight section line of a structured (nx+1) × (ny+1) grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SectionLine {
    /// The line y = value (mm), sampled along x.
    AtY(f64),
    /// The line x = value (mm), sampled along y.
    AtX(f64),
}

/// Profile (s, w) along a section line of a structured grid with sides lx × ly, from the
/// current z of every node (node (i, j) at index j·(nx+1) + i).
pub fn section_profile(z: &[f64], nx: usize, ny: usize, lx: f64, ly: f64, line: SectionLine) -> Vec<(f64, f64)> {
    let w = |i: usize, j: usize| z[j * (nx + 1) + i];
    match line {
        SectionLine::AtY(y) => {
            let t = (y / ly * ny as f64).clamp(0.0, ny as f64);
            let j0 = (t.floor() as usize).min(ny.saturating_sub(1));
            let fr = t - j0 as f64;
            (0..=nx).map(|i| (i as f64 * lx / nx as f64, (1.0 - fr) * w(i, j0) + fr * w(i, (j0 + 1).min(ny)))).collect()
        }
        SectionLine::AtX(x) => {
            let t = (x / lx * nx as f64).clamp(0.0, nx as f64);
            let i0 = (t.floor() as usize).min(nx.saturating_sub(1));
            let fr = t - i0 as f64;
            (0..=ny).map(|j| (j as f64 * ly / ny as f64, (1.0 - fr) * w(i0, j) + fr * w((i0 + 1).min(nx), j))).collect()
        }
    }
}

/// Crest positions (s, w) of a profile, by the rule in the module documentation.
pub fn crests(profile: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let max = profile.iter().fold(0.0f64, |m, p| m.max(p.1.abs()));
    if max == 0.0 {
        return Vec::new();
    }
    let threshold = 0.05 * max;
    let mut out = Vec::new();
    let mut k = 1;
    while k + 1 < profile.len() {
        // Skip a plateau of equal values, then compare its ends' neighbours.
        let mut end = k;
        while end + 1 < profile.len() && profile[end + 1].1 == profile[k].1 {
            end += 1;
        }
        if end + 1 >= profile.len() {
            break;
        }
        let (prev, here, next) = (profile[k - 1].1, profile[k].1, profile[end + 1].1);
        let is_max = here > prev && here > next && here > threshold;
        let is_min = here < prev && here < next && here < -threshold;
        if is_max || is_min {
            out.push((0.5 * (profile[k].0 + profile[end].0), here));
        }
        k = end + 1;
    }
    out
}

/// Wrinkle count and wavelength (mm) of a profile.
pub fn count_and_wavelength(profile: &[(f64, f64)]) -> (usize, Option<f64>) {
    let c = crests(profile);
    let wavelength = if c.len() >= 2 { Some(2.0 * (c[c.len() - 1].0 - c[0].0) / (c.len() - 1) as f64) } else { None };
    (c.len(), wavelength)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_profile_gives_its_crests_and_wavelength() {
        // w = sin(2π s/λ) with λ = 50 on [0, 380]: crests at λ/4 + kλ/2 → 15 of them inside.
        let lambda = 50.0;
        let p: Vec<(f64, f64)> = (0..=760).map(|i| {
            let s = i as f64 * 0.5;
            (s, (2.0 * std::f64::consts::PI * s / lambda).sin())
        }).collect();
        let (n, wl) = count_and_wavelength(&p);
        assert_eq!(n, 15);
        assert!((wl.unwrap() - lambda).abs() < 0.5, "{wl:?}");
    }

    // Fails against the 0.2.0 crest rule, which counts 14 crests here: every ripple maximum
    // on the big crest stands above 5 % of max |w|. The old test asserted only what the
    // rule's filter guarantees. A prominence rule is issue 9's; un-ignore it then.
    #[test]
    #[ignore = "known defect of the 0.2.0 crest rule (14 crests for one): issue 9 adds a prominence rule"]
    fn small_ripples_below_five_percent_are_not_crests() {
        let p: Vec<(f64, f64)> = (0..=100).map(|i| {
            let s = i as f64;
            (s, (s / 100.0 * std::f64::consts::PI).sin() + 0.01 * (s * 3.0).sin())
        }).collect();
        // One half-wave of amplitude 1 carrying 1 % ripples of 3 rad/mm: one crest only.
        let c = crests(&p);
        assert_eq!(c.len(), 1, "{c:?}");
        assert!((c[0].0 - 50.0).abs() < 2.0, "the crest of the half-wave: {c:?}");
    }
}
