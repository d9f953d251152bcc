//! Grid expansion: every parameter is a list; cases are the Cartesian product in a fixed key
//! order (the last key varies fastest), each with a `case_id` derived from its own parameters
//! only, so a case keeps its id when the grid grows.

use crate::scene::imperfection::{Imperfection, ImperfectionMode};
use crate::scene::membrane::Membrane;
use crate::scene::toggle::Toggle;
use crate::solver::{Method, SolverSettings};

/// The scenes a study can run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SceneKind {
    /// Williams's toggle (load P in N).
    Toggle,
    /// The sheared Kapton sheet (δ in mm).
    Shear,
    /// The stretched Kapton sheet (δ in mm).
    Tension,
}

/// Scene defaults used where a study leaves a key out.
#[derive(Clone, Copy, Debug)]
pub struct SceneDefaults {
    /// Elements along x (toggle: per member).
    pub nx: u64,
    /// Elements along y (toggle: across the width).
    pub ny: u64,
    /// Thickness, mm.
    pub thickness: f64,
    /// E, MPa.
    pub youngs_modulus: f64,
    /// ν.
    pub poisson_ratio: f64,
    /// δ (mm) or P (N).
    pub load: f64,
    /// Imperfection amplitude / thickness.
    pub amplitude: f64,
    /// Imperfection seed.
    pub seed: u64,
    /// Default method.
    pub method: Method,
    /// Hybrid initial tolerance (R and U).
    pub r_tol_initial: f64,
}

impl SceneKind {
    /// Name in study files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Toggle => "toggle",
            SceneKind::Shear => "shear",
            SceneKind::Tension => "tension",
        }
    }

    /// Sides lx × ly of a membrane scene, mm (None for the toggle).
    pub fn sides(self) -> Option<(f64, f64)> {
        match self {
            SceneKind::Toggle => None,
            SceneKind::Shear => Some((Membrane::shear().lx, Membrane::shear().ly)),
            SceneKind::Tension => Some((Membrane::tension().lx, Membrane::tension().ly)),
        }
    }

    /// Paper defaults (design.md §4), except the membranes' mesh (`Membrane::default_mesh`, the
    /// mesh-convergence rule); the hybrid's initial tolerances per §3.3.
    pub fn defaults(self) -> SceneDefaults {
        match self {
            SceneKind::Toggle => {
                let t = Toggle::default();
                SceneDefaults { nx: t.nx as u64, ny: t.ny as u64, thickness: t.thickness, youngs_modulus: t.material.youngs_modulus, poisson_ratio: t.material.poisson_ratio, load: 700.0, amplitude: 0.0, seed: 1, method: Method::Hybrid, r_tol_initial: 1e-5 }
            }
            SceneKind::Shear | SceneKind::Tension => {
                let m = if self == SceneKind::Shear { Membrane::shear() } else { Membrane::tension() };
                let (nx, ny) = Membrane::default_mesh(m.loading);
                SceneDefaults { nx: nx as u64, ny: ny as u64, thickness: m.thickness, youngs_modulus: m.material.youngs_modulus, poisson_ratio: m.material.poisson_ratio, load: m.delta, amplitude: 0.1, seed: 1, method: Method::Hybrid, r_tol_initial: 1e-7 }
            }
        }
    }
}

impl std::str::FromStr for SceneKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "toggle" => Ok(SceneKind::Toggle),
            "shear" => Ok(SceneKind::Shear),
            "tension" => Ok(SceneKind::Tension),
            other => Err(format!("unknown scene '{other}' (expected toggle, shear or tension)")),
        }
    }
}

/// The validated parameter lists of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Meshes (elements along x, along y): the Cartesian product of `nx` and `ny`, or one
    /// pair per `element_size`.
    pub mesh: Vec<(u64, u64)>,
    /// Thickness, mm.
    pub thickness: Vec<f64>,
    /// E, MPa.
    pub youngs_modulus: Vec<f64>,
    /// ν.
    pub poisson_ratio: Vec<f64>,
    /// δ (mm) or P (N).
    pub load: Vec<f64>,
    /// Imperfection amplitude / thickness.
    pub amplitude: Vec<f64>,
    /// Imperfection seeds.
    pub seed: Vec<u64>,
    /// Imperfection modes.
    pub mode: Vec<ImperfectionMode>,
    /// Toggle: antisymmetric imperfection, mm.
    pub antisymmetric: Vec<f64>,
    /// Methods.
    pub method: Vec<Method>,
    /// Hybrid α.
    pub alpha: Vec<f64>,
    /// Hybrid β.
    pub beta: Vec<f64>,
    /// Hybrid initial R_tol.
    pub r_tol_initial: Vec<f64>,
    /// Hybrid initial U_tol.
    pub u_tol_initial: Vec<f64>,
    /// Final R tolerance.
    pub r_tol: Vec<f64>,
    /// Final U tolerance.
    pub u_tol: Vec<f64>,
    /// Newton iteration cap.
    pub nr_max_iter: Vec<u64>,
    /// DR step budget.
    pub max_steps: Vec<u64>,
    /// Hybrid: energy line search in the Newton phases (extension; last key, so grids without
    /// it expand as before).
    pub line_search: Vec<bool>,
}

/// One case: a point of the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Stable identifier.
    pub id: String,
    /// Position in the expanded grid (0-based).
    pub index: usize,
    /// Scene.
    pub scene: SceneKind,
    /// Elements along x.
    pub nx: usize,
    /// Elements along y.
    pub ny: usize,
    /// Thickness, mm.
    pub thickness: f64,
    /// E, MPa.
    pub youngs_modulus: f64,
    /// ν.
    pub poisson_ratio: f64,
    /// δ (mm) or P (N).
    pub load: f64,
    /// Imperfection.
    pub imperfection: Imperfection,
    /// Toggle: antisymmetric imperfection, mm.
    pub antisymmetric: f64,
    /// Solver settings.
    pub solver: SolverSettings,
}

impl Case {
    /// The method as shown in reports: `hybrid + line search` for the hybrid with the energy
    /// line search, the method's name otherwise.
    pub fn method_label(&self) -> String {
        if self.solver.line_search { format!("{} + line search", self.solver.method) } else { self.solver.method.to_string() }
    }

    /// `key=value` pairs in canonical order (floats in shortest round-trip form).
    pub fn parameters(&self) -> Vec<(&'static str, String)> {
        let s = &self.solver;
        let load_key = if self.scene == SceneKind::Toggle { "load_N" } else { "delta_mm" };
        let mut p = vec![
            ("scene", self.scene.name().to_string()),
            ("nx", self.nx.to_string()),
            ("ny", self.ny.to_string()),
            ("thickness_mm", format!("{:?}", self.thickness)),
            ("E_MPa", format!("{:?}", self.youngs_modulus)),
            ("nu", format!("{:?}", self.poisson_ratio)),
            (load_key, format!("{:?}", self.load)),
            ("amplitude", format!("{:?}", self.imperfection.amplitude)),
            ("seed", self.imperfection.seed.to_string()),
            ("mode", self.imperfection.mode.name().to_string()),
            ("antisymmetric_mm", format!("{:?}", self.antisymmetric)),
            ("method", s.method.name().to_string()),
            ("alpha", format!("{:?}", s.alpha)),
            ("beta", format!("{:?}", s.beta)),
            ("r_tol_initial", format!("{:?}", s.r_tol_initial)),
            ("u_tol_initial", format!("{:?}", s.u_tol_initial)),
            ("r_tol", format!("{:?}", s.r_tol)),
            ("u_tol", format!("{:?}", s.u_tol)),
            ("nr_max_iter", s.nr_max_iter.to_string()),
            ("max_steps", s.max_steps.to_string()),
        ];
        // Extensions enter the canonical text only when they differ from the default, so the
        // ids of cases that do not use them stay what they were.
        if s.line_search {
            p.push(("line_search", "true".to_string()));
        }
        p
    }
}

/// FNV-1a, 64 bit: a fixed, portable hash (std's hasher may change between releases).
fn fnv1a(text: &str) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

impl Grid {
    /// Number of points of the full Cartesian product (before cases that do not apply, such
    /// as a line search for a method without Newton phases, are dropped by `expand`).
    pub fn len(&self) -> usize {
        self.mesh.len() * self.thickness.len() * self.youngs_modulus.len() * self.poisson_ratio.len() * self.load.len()
            * self.amplitude.len() * self.seed.len() * self.mode.len() * self.antisymmetric.len() * self.method.len() * self.alpha.len()
            * self.beta.len() * self.r_tol_initial.len() * self.u_tol_initial.len() * self.r_tol.len() * self.u_tol.len()
            * self.nr_max_iter.len() * self.max_steps.len() * self.line_search.len()
    }

    /// True when the grid has no case (validation prevents it).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Expand into cases in a stable order; `history_stride` goes into each case's settings.
    pub fn expand(&self, scene: SceneKind, history_stride: usize) -> Vec<Case> {
        let sizes = [
            self.mesh.len(), 1, self.thickness.len(), self.youngs_modulus.len(), self.poisson_ratio.len(), self.load.len(),
            self.amplitude.len(), self.seed.len(), self.mode.len(), self.antisymmetric.len(), self.method.len(), self.alpha.len(),
            self.beta.len(), self.r_tol_initial.len(), self.u_tol_initial.len(), self.r_tol.len(), self.u_tol.len(),
            self.nr_max_iter.len(), self.max_steps.len(), self.line_search.len(),
        ];
        let total: usize = sizes.iter().product();
        let mut cases = Vec::with_capacity(total);
        for index in 0..total {
            // Mixed-radix digits, the last key fastest.
            let mut rest = index;
            let mut k = [0usize; 20];
            for d in (0..sizes.len()).rev() {
                k[d] = rest % sizes[d];
                rest /= sizes[d];
            }
            // The line search is a setting of the hybrid's Newton phases: other methods do not
            // get a second, identical case for it.
            if self.line_search[k[19]] && self.method[k[10]] != Method::Hybrid {
                continue;
            }
            let solver = SolverSettings {
                method: self.method[k[10]],
                alpha: self.alpha[k[11]],
                beta: self.beta[k[12]],
                r_tol_initial: self.r_tol_initial[k[13]],
                u_tol_initial: self.u_tol_initial[k[14]],
                r_tol: self.r_tol[k[15]],
                u_tol: self.u_tol[k[16]],
                nr_max_iter: self.nr_max_iter[k[17]] as usize,
                max_steps: self.max_steps[k[18]] as usize,
                line_search: self.line_search[k[19]],
                history_stride,
                ..SolverSettings::default()
            };
            let mut case = Case {
                id: String::new(),
                index,
                scene,
                nx: self.mesh[k[0]].0 as usize,
                ny: self.mesh[k[0]].1 as usize,
                thickness: self.thickness[k[2]],
                youngs_modulus: self.youngs_modulus[k[3]],
                poisson_ratio: self.poisson_ratio[k[4]],
                load: self.load[k[5]],
                imperfection: Imperfection { amplitude: self.amplitude[k[6]], seed: self.seed[k[7]], mode: self.mode[k[8]] },
                antisymmetric: self.antisymmetric[k[9]],
                solver,
            };
            let canonical: Vec<String> = case.parameters().iter().map(|(k, v)| format!("{k}={v}")).collect();
            case.id = format!("{}-{:012x}", case.solver.method.name(), fnv1a(&canonical.join(";")) >> 16);
            cases.push(case);
        }
        cases
    }
}
