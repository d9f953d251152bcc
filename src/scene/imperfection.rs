//! Pseudo-bifurcation imperfection (paper §II.B; design.md §2.2): every node whose u_z is free
//! gets an out-of-plane offset drawn uniformly from [−A, A], A = amplitude × thickness, from a
//! seeded ChaCha8 stream in node order — the same seed gives the same imperfection on every
//! machine.

use super::SceneKind;
use crate::param::{checks, InId, Kind, ParamDef, Params, Scope, Value};
use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// How the offsets enter the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImperfectionMode {
    /// The offsets change the stress-free reference geometry (default).
    Geometry,
    /// The offsets are an initial out-of-plane displacement of a flat, stress-free sheet.
    Displacement,
}

crate::param::spellings!(ImperfectionMode { Geometry => "geometry", Displacement => "displacement" });

fn amplitude_check(v: &Value, scene: SceneKind) -> Result<(), String> {
    checks::finite_non_negative(v, scene)?;
    if scene == SceneKind::Toggle && checks::float(v) > 0.0 {
        return Err("the toggle takes no random imperfection; use imperfection.antisymmetric (mm)".into());
    }
    Ok(())
}

/// Amplitude A / thickness of the random offsets.
pub static AMPLITUDE: ParamDef = ParamDef {
    table: "imperfection",
    key: "amplitude",
    column: Some("amplitude"),
    kind: Kind::Float,
    unit: "x thickness",
    doc: "offsets uniform in [-A, A], A = amplitude x thickness, per free node (membranes; toggle: 0)",
    in_id: InId::Always,
    scope: Scope::Case,
    axis: None,
    range: false,
    default: |s| Value::Float(if s.is_membrane() { Imperfection::default().amplitude } else { 0.0 }),
    check: amplitude_check,
    applies: checks::every_scene,
    // The tension-field membrane stays flat: its cases keep the defaults (one case, not one
    // per seed).
    relevant: |p| !crate::element::is_tension_field(p),
    label: None,
};

/// Seed of the ChaCha8 stream.
pub static SEED: ParamDef = ParamDef {
    key: "seed",
    column: Some("seed"),
    kind: Kind::UInt,
    unit: "",
    doc: "seed of the ChaCha8 stream; a list or a range { from = A, to = B }",
    range: true,
    default: |_| Value::UInt(Imperfection::default().seed),
    check: checks::any,
    ..AMPLITUDE
};

/// Geometry or initial displacement.
pub static MODE: ParamDef = ParamDef {
    key: "mode",
    column: Some("mode"),
    kind: Kind::Choice(ImperfectionMode::NAMES),
    unit: "",
    doc: "geometry (stress-free reference) or displacement (initial displacement of a flat sheet)",
    default: |_| Value::Text(Imperfection::default().mode.name()),
    check: checks::any,
    ..AMPLITUDE
};

/// The imperfection parameters, in registry order.
pub static PARAMS: &[&ParamDef] = &[&AMPLITUDE, &SEED, &MODE];

/// Imperfection settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Imperfection {
    /// Amplitude as a fraction of the thickness (the paper: at most 0.1).
    pub amplitude: f64,
    /// Seed of the ChaCha8 stream.
    pub seed: u64,
    /// Geometry or initial displacement.
    pub mode: ImperfectionMode,
}

impl Default for Imperfection {
    fn default() -> Self {
        Imperfection { amplitude: 0.1, seed: 1, mode: ImperfectionMode::Geometry }
    }
}

impl Imperfection {
    /// The imperfection of a case.
    pub fn from_params(p: &Params) -> Imperfection {
        let mode = ImperfectionMode::from_name(p.text(&MODE)).unwrap_or(ImperfectionMode::Geometry);
        Imperfection { amplitude: p.f64(&AMPLITUDE), seed: p.u64(&SEED), mode }
    }

    /// Offsets (mm) for the nodes flagged `free`, zero elsewhere; one draw per free node in
    /// node order.
    pub fn offsets(&self, free: &[bool], thickness: f64) -> Vec<f64> {
        let a = self.amplitude * thickness;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        free.iter()
            .map(|&f| {
                if f {
                    // 53 random bits → [0, 1) → [−A, A).
                    let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                    a * (2.0 * u - 1.0)
                } else {
                    0.0
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_are_reproducible_bounded_and_zero_on_supports() {
        let free = [true, false, true, true, true, false, true, true];
        let imp = Imperfection { amplitude: 0.1, seed: 42, mode: ImperfectionMode::Geometry };
        let a = imp.offsets(&free, 0.025);
        assert_eq!(a, imp.offsets(&free, 0.025));
        assert_ne!(a, Imperfection { seed: 43, ..imp }.offsets(&free, 0.025));
        for (o, f) in a.iter().zip(free) {
            assert!(o.abs() <= 0.0025);
            if !f {
                assert_eq!(*o, 0.0);
            }
        }
        // Pinned values (seed 42, A = 0.1): a change of generator, of the 53-bit mapping or of
        // the draw order would change every study's imperfection, so it must fail here.
        let b = imp.offsets(&[true; 3], 1.0);
        assert_eq!(b, vec![0.036379238461334285, 0.0900550815344968, -0.01449671942869606]);
    }
}
