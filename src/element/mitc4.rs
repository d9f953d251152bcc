//! Geometrically nonlinear MITC4 shell element (Dvorkin & Bathe 1984; Bathe & Dvorkin 1986),
//! total Lagrangian, St. Venant–Kirchhoff plane stress (design.md §2.1).
//!
//! ```text
//!  node DOFs (5):  u_x  u_y  u_z   α (about v₁)   β (about v₂)      element: 4 nodes × 5 = 20
//!  parametric:     4 (-1, 1) ── A (0, 1) ── 3 (1, 1)
//!                      │                      │         γ₁ (= 2E₁₃) tied at A and C
//!                  B (-1, 0)               D (1, 0)     γ₂ (= 2E₂₃) tied at B and D
//!                      │                      │         paper eqs 1–2
//!                  1 (-1,-1) ── C (0,-1) ── 2 (1,-1)
//!  strain rows at each Gauss point (covariant):
//!     membrane  ê = [½(a₁·a₁ − A₁·A₁), ½(a₂·a₂ − A₂·A₂), a₁·a₂ − A₁·A₂]
//!     bending   κ̂ = [a₁·b₁, a₂·b₂, a₁·b₂ + a₂·b₁] − reference
//!     shear     γ̂ = MITC4 interpolation of (a_α·d̄ − A_α·D̄) from the tying points
//! ```
//! Geometry x(r, s, z) = Σ Nₖ (xₖ + z dₖ), z ∈ [−h/2, h/2] the physical thickness coordinate,
//! dₖ the unit director. With a_α = Σ Nₖ,α xₖ, b_α = Σ Nₖ,α dₖ, d̄ = Σ Nₖ dₖ the Green–Lagrange
//! strain is E_αβ = ê_αβ + z κ̂_αβ (+ z², dropped), 2E_α3 = a_α·d̄ − A_α·D̄ (its z-linear part
//! dropped: constant shear through the thickness). The thickness is integrated analytically
//! with the mid-surface metric (membrane h, bending h³/12), exact for flat elements and
//! accurate to O(h/R) for curved ones.
//!
//! Every strain row is bilinear in the element's node positions x and directors d, so the
//! gradient with respect to (x, d) is exact and cheap, and its second derivative is a
//! constant pattern. The DOFs are the spatial rotation increments α v₁ + β v₂ applied through
//! the exponential map; Q = ∂W/∂(u, α, β) uses ∂dₖ/∂α = −v₂ₖ, ∂dₖ/∂β = v₁ₖ, and the tangent
//! K = ∂²W/∂(u, α, β)² includes the director's second variation ∂²dₖ/∂α² = ∂²dₖ/∂β² = −dₖ,
//! ∂²dₖ/∂α∂β = 0 (symmetrised second-order term of exp). K is the exact Hessian of the energy
//! in that chart, hence symmetric.

use super::tension_field::TensionField;
use super::{ElementKinematics, Formulation};
use crate::element::section::ShellSection;
use crate::math::vec3::{add, axpy, cross, dot, norm, normalize, scale, V3};

/// Number of DOFs of one element.
pub const ELEMENT_DOFS: usize = 20;

const G: f64 = 0.577_350_269_189_625_8; // 1/√3
const NODE_R: [f64; 4] = [-1.0, 1.0, 1.0, -1.0];
const NODE_S: [f64; 4] = [-1.0, -1.0, 1.0, 1.0];
/// 2×2 Gauss points (weights 1).
const GAUSS_RS: [(f64, f64); 4] = [(-G, -G), (G, -G), (G, G), (-G, G)];
/// Tying points in the order A, C (tie γ₁), D, B (tie γ₂).
const TYING_RS: [(f64, f64); 4] = [(0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0)];

/// Bilinear shape functions and their parametric derivatives at one point.
#[derive(Clone, Copy, Debug)]
struct Shape {
    n: [f64; 4],
    dr: [f64; 4],
    ds: [f64; 4],
}

const fn shape_at(r: f64, s: f64) -> Shape {
    let mut sh = Shape { n: [0.0; 4], dr: [0.0; 4], ds: [0.0; 4] };
    let mut k = 0;
    while k < 4 {
        sh.n[k] = 0.25 * (1.0 + NODE_R[k] * r) * (1.0 + NODE_S[k] * s);
        sh.dr[k] = 0.25 * NODE_R[k] * (1.0 + NODE_S[k] * s);
        sh.ds[k] = 0.25 * NODE_S[k] * (1.0 + NODE_R[k] * r);
        k += 1;
    }
    sh
}

const fn table(points: [(f64, f64); 4]) -> [Shape; 4] {
    [
        shape_at(points[0].0, points[0].1),
        shape_at(points[1].0, points[1].1),
        shape_at(points[2].0, points[2].1),
        shape_at(points[3].0, points[3].1),
    ]
}

const GAUSS: [Shape; 4] = table(GAUSS_RS);
const TYING: [Shape; 4] = table(TYING_RS);

/// Weights of the tying points A, C, D, B in the covariant shear at a Gauss point (r, s):
/// γ̂₁ = ½(1+s) γ_A + ½(1−s) γ_C,  γ̂₂ = ½(1+r) γ_D + ½(1−r) γ_B  (paper eq 2).
#[inline(always)]
fn tying_weights(g: usize) -> [f64; 4] {
    let (r, s) = GAUSS_RS[g];
    [0.5 * (1.0 + s), 0.5 * (1.0 - s), 0.5 * (1.0 + r), 0.5 * (1.0 - r)]
}

/// Precomputed reference data of one Gauss point.
#[derive(Clone, Copy, Debug)]
struct GaussData {
    /// Membrane stiffness h·J·TᵀCT for covariant ê (packed symmetric 00,11,22,01,02,12).
    dm: [f64; 6],
    /// Bending stiffness (h³/12)·J·TᵀCT for covariant κ̂ (packed symmetric).
    db: [f64; 6],
    /// Transverse shear stiffness h·kG·J·CsᵀCs for covariant γ̂ (00, 11, 01).
    ds: [f64; 3],
    /// Reference values of ê's dot products: [½A₁·A₁, ½A₂·A₂, A₁·A₂].
    e_ref: [f64; 3],
    /// Reference values of κ̂: [A₁·B₁, A₂·B₂, A₁·B₂ + A₂·B₁].
    k_ref: [f64; 3],
    /// T: covariant [ê₁₁, ê₂₂, ê₁₂] → local Cartesian [ε₁₁, ε₂₂, γ₁₂].
    t: [[f64; 3]; 3],
    /// Reference area of the Gauss point's share, J·w (mm²).
    area: f64,
}

/// f·A packed symmetric (00, 11, 22, 01, 02, 12), as `GaussData::dm` and `db` hold it.
#[inline(always)]
fn pack_sym(f: f64, a: &[[f64; 3]; 3]) -> [f64; 6] {
    [f * a[0][0], f * a[1][1], f * a[2][2], f * a[0][1], f * a[0][2], f * a[1][2]]
}

/// TᵀAT: a Cartesian modulus A in the covariant strain components (ε = T ê).
#[inline(always)]
fn congruence(t: &[[f64; 3]; 3], a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut out = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let mut s = 0.0;
            for p in 0..3 {
                for q in 0..3 {
                    s += t[p][i] * a[p][q] * t[q][j];
                }
            }
            out[i][j] = s;
        }
    }
    out
}

#[inline(always)]
fn sym3_mul(d: &[f64; 6], e: [f64; 3]) -> [f64; 3] {
    [
        d[0] * e[0] + d[3] * e[1] + d[4] * e[2],
        d[3] * e[0] + d[1] * e[1] + d[5] * e[2],
        d[4] * e[0] + d[5] * e[1] + d[2] * e[2],
    ]
}

#[inline(always)]
fn combine(c: &[f64; 4], v: &[V3; 4]) -> V3 {
    let mut a = scale(c[0], v[0]);
    a = axpy(a, c[1], v[1]);
    a = axpy(a, c[2], v[2]);
    axpy(a, c[3], v[3])
}

/// Kinematics of one Gauss point: the covariant base vectors and the strain rows.
struct GaussKinematics {
    a1: V3,
    a2: V3,
    b1: V3,
    b2: V3,
    /// Covariant membrane strain ê.
    e: [f64; 3],
    /// Covariant bending strain κ̂.
    k: [f64; 3],
    /// Covariant transverse shear γ̂ from the tying points.
    gam: [f64; 2],
    /// Tying-point weights A, C, D, B at this point.
    w: [f64; 4],
}

impl GaussData {
    /// Strain rows at Gauss point `g` of the current configuration.
    #[inline(always)]
    fn kinematics(&self, g: usize, x: &[V3; 4], d: &[V3; 4], gamma_t: &[f64; 4]) -> GaussKinematics {
        let sh = &GAUSS[g];
        let (a1, a2) = (combine(&sh.dr, x), combine(&sh.ds, x));
        let (b1, b2) = (combine(&sh.dr, d), combine(&sh.ds, d));
        let e = [0.5 * dot(a1, a1) - self.e_ref[0], 0.5 * dot(a2, a2) - self.e_ref[1], dot(a1, a2) - self.e_ref[2]];
        let k = [dot(a1, b1) - self.k_ref[0], dot(a2, b2) - self.k_ref[1], dot(a1, b2) + dot(a2, b1) - self.k_ref[2]];
        let w = tying_weights(g);
        let gam = [w[0] * gamma_t[0] + w[1] * gamma_t[1], w[2] * gamma_t[2] + w[3] * gamma_t[3]];
        GaussKinematics { a1, a2, b1, b2, e, k, gam, w }
    }
}

/// One MITC4 element: its node indices and its reference data. `Sync`; every kernel call takes
/// `&self` and writes into caller-owned buffers without allocating.
#[derive(Clone, Debug)]
pub struct Mitc4 {
    /// Global node indices.
    pub nodes: [usize; 4],
    gauss: [GaussData; 4],
    /// Reference covariant shear at the tying points A, C (A₁·D̄) and D, B (A₂·D̄).
    tying_ref: [f64; 4],
    /// How the membrane strains are formed.
    formulation: Formulation,
    /// `mitc4_notwist`: the reference twist T = X_h·D̄ (`Twist`).
    twist_ref: f64,
    /// `membrane_tf`: the tension-field law in place of S = C E (no bending, no shear).
    law: Option<TensionField>,
    /// `mitc4_rm`: the one-point membrane in place of the Gauss points' (their `dm` is zero).
    reduced: Option<ReducedMembrane>,
}

/// Hourglass weights hₖ = ¼ rₖ sₖ: x_h = Σ hₖ xₖ = ∂²x/∂r∂s, the element's twist vector.
const HOURGLASS: [f64; 4] = [0.25, -0.25, 0.25, -0.25];

/// The bilinear twist of `mitc4_notwist`. With a₁ = a₁⁰ + s x_h and a₂ = a₂⁰ + r x_h the
/// covariant membrane strains hold the terms ½s² x_h·x_h, ½r² x_h·x_h and rs x_h·x_h. Their
/// part along the normal, t² with t = x_h·d̄ (d̄ the mean director), is the squared twist
/// w,rs² of the bilinear surface: a Gaussian curvature −w,rs² that a smooth developable
/// surface does not have (it bends as it twists, w,rr w,ss = w,rs², which a bilinear w cannot),
/// so an isometric deformation would have to stretch (design.md §2.1a). `mitc4_notwist` takes
/// c_g (t² − T²) off ê at each Gauss point, c_g = [½s², ½r², rs].
#[derive(Clone, Copy, Debug)]
struct Twist {
    /// x_h.
    xh: V3,
    /// d̄ at the centre.
    dbar: V3,
    /// t = x_h·d̄.
    t: f64,
}

impl Twist {
    #[inline(always)]
    fn at(x: &[V3; 4], d: &[V3; 4]) -> Twist {
        let xh = combine(&HOURGLASS, x);
        let dbar = combine(&[0.25; 4], d);
        Twist { xh, dbar, t: dot(xh, dbar) }
    }

    /// c_g of Gauss point g.
    #[inline(always)]
    fn weights(g: usize) -> [f64; 3] {
        let (r, s) = GAUSS_RS[g];
        [0.5 * s * s, 0.5 * r * r, r * s]
    }

    /// ê less the twist of Gauss point g.
    #[inline(always)]
    fn corrected(&self, e: [f64; 3], g: usize, reference: f64) -> [f64; 3] {
        let c = Twist::weights(g);
        let excess = self.t * self.t - reference * reference;
        [e[0] - c[0] * excess, e[1] - c[1] * excess, e[2] - c[2] * excess]
    }
}

/// The centre of the element, r = s = 0.
const CENTRE: Shape = shape_at(0.0, 0.0);

/// The membrane of `mitc4_rm`: one-point quadrature with assumed-strain hourglass
/// stabilisation (Flanagan & Belytschko 1981; Belytschko, Wong & Chiang 1992).
///
/// The 2×2 Gauss points see the membrane strains of a bilinear surface, whose twist x_h
/// enters ê as ½s² x_h·x_h, ½r² x_h·x_h and rs x_h·x_h: a bilinear w twists without bending,
/// and that Gaussian curvature −w,rs² must stretch the sheet (design.md §2.1a). Here the
/// membrane energy is
///
///   W_m = ½ ê₀ᵀ D₀ ê₀ + ½ ε_hg [(D₀₁₁/3) h₁² + (D₀₂₂/3) h₂²],
///
/// ê₀ the covariant strain at the centre, D₀ = h A T₀ᵀCT₀ its modulus over the element's
/// area A (exact for constant strain: the centre gradient of a bilinear quad is its mean
/// gradient), and h_α = q·a_α⁰ − H_α the hourglass strains, q = Σ γₖ xₖ with the
/// Flanagan–Belytschko vector γ = h − (h·X_β) b_β, which vanishes on every affine field.
/// For a rectangle q = x_h and h₁, h₂ are the s- and r-linear parts of ê₁₁ and ê₂₂ that the
/// 2×2 points integrate (Σ s_g² = 4/3 over Gauss points of area A/4 gives the 1/3): in-plane
/// bending keeps its stiffness at ε_hg = 1. The linear parts of ê₁₂ are left out (in-plane
/// shear locking), and so are all quadratic parts, the twist among them.
///
/// Why ε_hg < 1 (`[element] hourglass_stiffness`, default 0.01): with the centre strain alone a
/// corrugation across the mesh lines is inextensional (on a square mesh at 45° the three
/// centre strains of every element are met by one in-plane displacement along the crests),
/// but the five strains per element at ε_hg = 1 over-constrain the two in-plane DOFs per node:
/// their O(h²) mismatch, times the membrane-to-bending ratio 12/t², stores 14 % of the bending
/// energy at 7 elements per wavelength. At 0.01 it is 0.15 %, at 0.001 0.02 % (README,
/// corrugation table); the element keeps exactly its six rigid-body zero modes (`element::tests`)
/// and the shell benchmarks pass at every value tried (1, 0.01).
#[derive(Clone, Copy, Debug)]
pub(crate) struct ReducedMembrane {
    /// D₀ packed like `GaussData::dm`.
    dm: [f64; 6],
    /// γ, the hourglass vector orthogonal to affine fields.
    gamma: [f64; 4],
    /// Reference values at the centre: [½A₁·A₁, ½A₂·A₂, A₁·A₂].
    e_ref: [f64; 3],
    /// Reference hourglass strains H_α = Q·A_α⁰ (zero for a flat element).
    h_ref: [f64; 2],
    /// T₀: covariant → local Cartesian strain at the centre.
    t: [[f64; 3]; 3],
    /// Stiffness of the hourglass strains, ε_hg [D₀₁₁/3, D₀₂₂/3] (ε_hg = `hourglass_stiffness`).
    hourglass: [f64; 2],
}

/// Current state of the one-point membrane.
struct ReducedKinematics {
    a1: V3,
    a2: V3,
    q: V3,
    /// ê₀.
    e: [f64; 3],
    /// [h₁, h₂].
    h: [f64; 2],
    /// D₀ ê₀.
    n: [f64; 3],
    /// [D₀₁₁/3 h₁, D₀₂₂/3 h₂].
    p: [f64; 2],
}

impl ReducedKinematics {
    /// W_m = ½ (ê₀·n + h·p).
    #[inline(always)]
    fn energy(&self) -> f64 {
        0.5 * (dot(self.e, self.n) + self.h[0] * self.p[0] + self.h[1] * self.p[1])
    }
}

impl ReducedMembrane {
    fn new(x: &[V3; 4], section_modulus: &[[f64; 3]; 3], thickness: f64, area: f64, hourglass: f64) -> ReducedMembrane {
        let a1 = combine(&CENTRE.dr, x);
        let a2 = combine(&CENTRE.ds, x);
        let e3 = normalize(cross(a1, a2));
        let e1 = normalize(a1);
        let e2 = cross(e3, e1);
        // J = ∂(X₁, X₂)/∂(r, s) in the centre's tangent frame; b_β = ∂N/∂X_β = [∂N/∂r, ∂N/∂s] J⁻¹.
        let j = [[dot(a1, e1), dot(a2, e1)], [dot(a1, e2), dot(a2, e2)]];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let inv = [[j[1][1] / det, -j[0][1] / det], [-j[1][0] / det, j[0][0] / det]];
        let p1 = x.map(|xk| dot(xk, e1));
        let p2 = x.map(|xk| dot(xk, e2));
        let hp1: f64 = (0..4).map(|k| HOURGLASS[k] * p1[k]).sum();
        let hp2: f64 = (0..4).map(|k| HOURGLASS[k] * p2[k]).sum();
        let mut gamma = [0.0; 4];
        for k in 0..4 {
            let b1 = CENTRE.dr[k] * inv[0][0] + CENTRE.ds[k] * inv[1][0];
            let b2 = CENTRE.dr[k] * inv[0][1] + CENTRE.ds[k] * inv[1][1];
            gamma[k] = HOURGLASS[k] - hp1 * b1 - hp2 * b2;
        }
        let (m11, m22, m12) = (dot(a1, a1), dot(a2, a2), dot(a1, a2));
        let t = covariant_to_local(&contravariant_components(a1, a2, e1, e2));
        let dm = pack_sym(thickness * area, &congruence(&t, section_modulus));
        let q = combine(&gamma, x);
        ReducedMembrane {
            dm,
            gamma,
            e_ref: [0.5 * m11, 0.5 * m22, m12],
            h_ref: [dot(q, a1), dot(q, a2)],
            t,
            hourglass: [hourglass * dm[0] / 3.0, hourglass * dm[1] / 3.0],
        }
    }

    #[inline(always)]
    fn kinematics(&self, x: &[V3; 4]) -> ReducedKinematics {
        let a1 = combine(&CENTRE.dr, x);
        let a2 = combine(&CENTRE.ds, x);
        let q = combine(&self.gamma, x);
        let e = [0.5 * dot(a1, a1) - self.e_ref[0], 0.5 * dot(a2, a2) - self.e_ref[1], dot(a1, a2) - self.e_ref[2]];
        let h = [dot(q, a1) - self.h_ref[0], dot(q, a2) - self.h_ref[1]];
        let c = self.hourglass;
        ReducedKinematics { a1, a2, q, e, h, n: sym3_mul(&self.dm, e), p: [c[0] * h[0], c[1] * h[1]] }
    }

    /// W_m and ∂W_m/∂xₖ added to `gx`.
    #[inline(always)]
    fn gradient(&self, x: &[V3; 4], gx: &mut [V3; 4]) -> f64 {
        let kin = self.kinematics(x);
        let ReducedKinematics { a1, a2, q, n, p, .. } = kin;
        // ∂ê₀/∂xₖ = [Nₖ,r a₁, Nₖ,s a₂, Nₖ,r a₂ + Nₖ,s a₁]; ∂h_α/∂xₖ = γₖ a_α + Nₖ,α q.
        let f1 = add(axpy(scale(n[0], a1), n[2], a2), scale(p[0], q));
        let f2 = add(axpy(scale(n[2], a1), n[1], a2), scale(p[1], q));
        let fg = axpy(scale(p[0], a1), p[1], a2);
        for c in 0..4 {
            gx[c] = axpy(axpy(axpy(gx[c], CENTRE.dr[c], f1), CENTRE.ds[c], f2), self.gamma[c], fg);
        }
        kin.energy()
    }

    /// W_m of the state, N·mm.
    fn energy(&self, x: &[V3; 4]) -> f64 {
        self.kinematics(x).energy()
    }

    /// Cartesian membrane strain [E₁₁, E₂₂, 2E₁₂] at parametric point (r, s): ê₀ + [s h₁, r h₂, 0].
    fn strain_at(&self, x: &[V3; 4], r: f64, s: f64) -> [f64; 3] {
        let k = self.kinematics(x);
        let e = [k.e[0] + s * k.h[0], k.e[1] + r * k.h[1], k.e[2]];
        [0, 1, 2].map(|i| self.t[i][0] * e[0] + self.t[i][1] * e[1] + self.t[i][2] * e[2])
    }

    /// The material rows (translations of the 20 DOFs) and the geometric part of the tangent:
    /// adds Bᵀ D B to the upper triangle of `k` and the stress times the constant second
    /// derivatives to `s_xx`.
    fn tangent(&self, x: &[V3; 4], k: &mut [[f64; ELEMENT_DOFS]; ELEMENT_DOFS], s_xx: &mut [[f64; 4]; 4]) {
        let ReducedKinematics { a1, a2, q, n, p, .. } = self.kinematics(x);
        let mut b = [[0.0; ELEMENT_DOFS]; 5];
        for c in 0..4 {
            let (dr, ds, g) = (CENTRE.dr[c], CENTRE.ds[c], self.gamma[c]);
            let rows = [
                scale(dr, a1),
                scale(ds, a2),
                add(scale(dr, a2), scale(ds, a1)),
                add(scale(g, a1), scale(dr, q)),
                add(scale(g, a2), scale(ds, q)),
            ];
            for (row, v) in b.iter_mut().zip(rows) {
                row[5 * c..5 * c + 3].copy_from_slice(&v);
            }
        }
        let c = self.hourglass;
        let mut db = [[0.0; ELEMENT_DOFS]; 5];
        for j in 0..ELEMENT_DOFS {
            let v = sym3_mul(&self.dm, [b[0][j], b[1][j], b[2][j]]);
            db[0][j] = v[0];
            db[1][j] = v[1];
            db[2][j] = v[2];
            db[3][j] = c[0] * b[3][j];
            db[4][j] = c[1] * b[4][j];
        }
        for i in 0..ELEMENT_DOFS {
            if i % 5 > 2 {
                continue;
            }
            for j in i..ELEMENT_DOFS {
                k[i][j] += (0..5).map(|r| b[r][i] * db[r][j]).sum::<f64>();
            }
        }
        for a in 0..4 {
            for bb in 0..4 {
                let (dra, dsa, ga) = (CENTRE.dr[a], CENTRE.ds[a], self.gamma[a]);
                let (drb, dsb, gb) = (CENTRE.dr[bb], CENTRE.ds[bb], self.gamma[bb]);
                s_xx[a][bb] += n[0] * dra * drb
                    + n[1] * dsa * dsb
                    + n[2] * (dra * dsb + dsa * drb)
                    + p[0] * (ga * drb + dra * gb)
                    + p[1] * (ga * dsb + dsa * gb);
            }
        }
    }
}

/// cc[i][α] = eᵢ·A^α: the contravariant basis A^α = M⁻¹ A_β of the metric M = [A_α·A_β] in
/// the local Cartesian frame e₁, e₂.
#[inline(always)]
fn contravariant_components(a1: V3, a2: V3, e1: V3, e2: V3) -> [[f64; 2]; 2] {
    let (m11, m22, m12) = (dot(a1, a1), dot(a2, a2), dot(a1, a2));
    let det = m11 * m22 - m12 * m12;
    let up1 = scale(1.0 / det, add(scale(m22, a1), scale(-m12, a2)));
    let up2 = scale(1.0 / det, add(scale(-m12, a1), scale(m11, a2)));
    [[dot(e1, up1), dot(e1, up2)], [dot(e2, up1), dot(e2, up2)]]
}

/// T: covariant [ê₁₁, ê₂₂, ê₁₂] → local Cartesian [ε₁₁, ε₂₂, γ₁₂], from cc[i][α] = eᵢ·A^α.
#[inline(always)]
fn covariant_to_local(cc: &[[f64; 2]; 2]) -> [[f64; 3]; 3] {
    [
        [cc[0][0] * cc[0][0], cc[0][1] * cc[0][1], cc[0][0] * cc[0][1]],
        [cc[1][0] * cc[1][0], cc[1][1] * cc[1][1], cc[1][0] * cc[1][1]],
        [2.0 * cc[0][0] * cc[1][0], 2.0 * cc[0][1] * cc[1][1], cc[0][0] * cc[1][1] + cc[0][1] * cc[1][0]],
    ]
}

/// Which tangent `Mitc4::tangent_of` assembles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stiffness {
    /// The consistent tangent ∂Q/∂u (Newton, the stability gate, PTC).
    Consistent,
    /// The consistent tangent with the tension field's material part D replaced by the
    /// elastic (1 + η) C, which bounds it (uᵀDu ≤ uᵀCu for every u; `tension_field`). DR's
    /// fictitious mass comes from it: a slack region, nearly free of stiffness when the mass
    /// is built, may tighten to the full elastic stiffness before the next rebuild, and a mass
    /// from the consistent tangent would then let Δt = 1 diverge. The same as `Consistent`
    /// for the shells.
    ElasticBound,
}

/// Gradient of the element energy with respect to node positions and directors.
#[derive(Clone, Copy, Debug, Default)]
pub struct DirectorGradient {
    /// ∂W/∂xₖ, N.
    pub gx: [V3; 4],
    /// ∂W/∂dₖ, N·mm.
    pub gd: [V3; 4],
}

impl Mitc4 {
    /// Precompute the element from its reference nodes (mm) and unit directors.
    pub fn new(
        nodes: [usize; 4],
        x: [V3; 4],
        d: [V3; 4],
        section: &ShellSection,
        formulation: Formulation,
    ) -> Result<Mitc4, String> {
        let h = section.thickness;
        let c = section.plane_stress_modulus();
        let kg = section.transverse_shear_modulus();
        let mut gauss = [GaussData {
            dm: [0.0; 6],
            db: [0.0; 6],
            ds: [0.0; 3],
            e_ref: [0.0; 3],
            k_ref: [0.0; 3],
            t: [[0.0; 3]; 3],
            area: 0.0,
        }; 4];
        for (g, sh) in GAUSS.iter().enumerate() {
            let a1 = combine(&sh.dr, &x);
            let a2 = combine(&sh.ds, &x);
            let b1 = combine(&sh.dr, &d);
            let b2 = combine(&sh.ds, &d);
            let dbar = combine(&sh.n, &d);
            let n = cross(a1, a2);
            let jac = norm(n);
            if !(jac > 1e-14 * (dot(a1, a1) + dot(a2, a2))) || !jac.is_finite() {
                return Err(format!("zero or non-finite area at Gauss point {g}"));
            }
            let e3 = scale(1.0 / jac, n);
            if dot(e3, dbar) <= 0.2 {
                return Err("element normal opposes or nearly crosses the director (clockwise node order?)".into());
            }
            let e1 = normalize(a1);
            let e2 = cross(e3, e1);
            let (m11, m22, m12) = (dot(a1, a1), dot(a2, a2), dot(a1, a2));
            let cc = contravariant_components(a1, a2, e1, e2);
            let t = covariant_to_local(&cc);
            let tct = congruence(&t, &c);
            let pack = |f: f64| pack_sym(f, &tct);
            // CsᵀCs for [γ₁₃, γ₂₃] = Cs [γ̂₁, γ̂₂]
            let cs00 = cc[0][0] * cc[0][0] + cc[1][0] * cc[1][0];
            let cs11 = cc[0][1] * cc[0][1] + cc[1][1] * cc[1][1];
            let cs01 = cc[0][0] * cc[0][1] + cc[1][0] * cc[1][1];
            let fs = h * kg * jac;
            gauss[g] = GaussData {
                dm: pack(h * jac),
                db: pack(h * h * h / 12.0 * jac),
                ds: [fs * cs00, fs * cs11, fs * cs01],
                e_ref: [0.5 * m11, 0.5 * m22, m12],
                k_ref: [dot(a1, b1), dot(a2, b2), dot(a1, b2) + dot(a2, b1)],
                t,
                area: jac,
            };
        }
        let mut tying_ref = [0.0; 4];
        for (p, sh) in TYING.iter().enumerate() {
            let a = if p < 2 { combine(&sh.dr, &x) } else { combine(&sh.ds, &x) };
            tying_ref[p] = dot(a, combine(&sh.n, &d));
        }
        let twist_ref = Twist::at(&x, &d).t;
        let law = formulation
            .is_tension_field()
            .then(|| TensionField::new(&section.material, h, section.element.slack_stiffness));
        if law.is_some() {
            for gp in gauss.iter_mut() {
                gp.db = [0.0; 6];
                gp.ds = [0.0; 3];
            }
        }
        let reduced = (formulation == Formulation::Mitc4Rm).then(|| {
            let area = gauss.iter().map(|g| g.area).sum();
            for gp in gauss.iter_mut() {
                gp.dm = [0.0; 6];
            }
            ReducedMembrane::new(&x, &c, h, area, section.element.hourglass_stiffness)
        });
        Ok(Mitc4 { nodes, gauss, tying_ref, formulation, twist_ref, law, reduced })
    }

    /// The formulation of this element.
    pub fn formulation(&self) -> Formulation {
        self.formulation
    }

    /// The tension-field law (`membrane_tf`), None for the shells.
    pub fn tension_field(&self) -> Option<&TensionField> {
        self.law.as_ref()
    }

    /// The tension-field membrane response at Gauss point g with covariant strain ê: the
    /// energy h J W(ε), the covariant resultant n = h J Tᵀ S and, when asked, the covariant
    /// tangent h J Tᵀ D T (packed like `dm`), with ε = T ê.
    #[inline(always)]
    fn tension_field_response(
        law: &TensionField,
        gp: &GaussData,
        e: [f64; 3],
        tangent: bool,
    ) -> (f64, [f64; 3], [f64; 6]) {
        let t = &gp.t;
        let eps = [0, 1, 2].map(|i| t[i][0] * e[0] + t[i][1] * e[1] + t[i][2] * e[2]);
        let r = law.response(eps);
        let hj = law.thickness * gp.area;
        let n = [0, 1, 2].map(|j| hj * (t[0][j] * r.stress[0] + t[1][j] * r.stress[1] + t[2][j] * r.stress[2]));
        let mut dm = [0.0; 6];
        if tangent {
            let f = congruence(t, &r.tangent);
            dm = [f[0][0], f[1][1], f[2][2], f[0][1], f[0][2], f[1][2]].map(|v| hj * v);
        }
        (hj * r.energy, n, dm)
    }

    /// Whether the Gauss points carry the membrane. `mitc4_rm` carries it at one point
    /// (`ReducedMembrane`) and its Gauss points' D_m is zero, so their membrane rows' part of
    /// the tangent, Bₘᵀ Dₘ Bₘ, and their resultant's geometric part vanish. The tangent skips
    /// them there: the terms are zero and adding zero leaves every sum as it was (0 + a = a).
    /// (The force pass keeps its zero terms: skipping them was measured no faster.)
    #[inline(always)]
    fn gauss_membrane(&self) -> bool {
        self.reduced.is_none()
    }

    /// The twist of the current state (`mitc4_notwist` only).
    #[inline(always)]
    fn twist(&self, x: &[V3; 4], d: &[V3; 4]) -> Option<Twist> {
        (self.formulation == Formulation::Mitc4NoTwist).then(|| Twist::at(x, d))
    }

    /// Element strain energy W (N·mm) and its gradient with respect to positions and directors.
    pub fn director_gradient(&self, x: &[V3; 4], d: &[V3; 4], out: &mut DirectorGradient) -> f64 {
        let mut gx = [[0.0; 3]; 4];
        let mut gd = [[0.0; 3]; 4];
        let mut a_t = [[0.0; 3]; 4];
        let mut dbar_t = [[0.0; 3]; 4];
        let mut gamma_t = [0.0; 4];
        for p in 0..4 {
            let sh = &TYING[p];
            a_t[p] = if p < 2 { combine(&sh.dr, x) } else { combine(&sh.ds, x) };
            dbar_t[p] = combine(&sh.n, d);
            gamma_t[p] = dot(a_t[p], dbar_t[p]) - self.tying_ref[p];
        }
        let mut q_t = [0.0; 4];
        let twist = self.twist(x, d);
        // Σ_g n_g·c_g: the resultant conjugate to −(t² − T²) (`mitc4_notwist`).
        let mut n_c = 0.0;
        let mut energy = 0.0;
        for g in 0..4 {
            let sh = &GAUSS[g];
            let gp = &self.gauss[g];
            let GaussKinematics { a1, a2, b1, b2, mut e, k, gam, w } = gp.kinematics(g, x, d, &gamma_t);
            if let Some(tw) = &twist {
                e = tw.corrected(e, g, self.twist_ref);
            }
            let m = sym3_mul(&gp.db, k);
            let q = [gp.ds[0] * gam[0] + gp.ds[2] * gam[1], gp.ds[2] * gam[0] + gp.ds[1] * gam[1]];
            let n = match &self.law {
                None => {
                    let n = sym3_mul(&gp.dm, e);
                    energy += 0.5 * (dot(e, n) + dot(k, m) + gam[0] * q[0] + gam[1] * q[1]);
                    n
                }
                Some(law) => {
                    let (w, n, _) = Self::tension_field_response(law, gp, e, false);
                    energy += w;
                    n
                }
            };
            if twist.is_some() {
                n_c += dot(n, Twist::weights(g));
            }
            q_t[0] += w[0] * q[0];
            q_t[1] += w[1] * q[0];
            q_t[2] += w[2] * q[1];
            q_t[3] += w[3] * q[1];
            // Coefficients of Nₖ,r and Nₖ,s in ∂W/∂xₖ and ∂W/∂dₖ.
            let fx1 = add(axpy(scale(n[0], a1), n[2], a2), axpy(scale(m[0], b1), m[2], b2));
            let fx2 = add(axpy(scale(n[2], a1), n[1], a2), axpy(scale(m[2], b1), m[1], b2));
            let fd1 = axpy(scale(m[0], a1), m[2], a2);
            let fd2 = axpy(scale(m[2], a1), m[1], a2);
            for c in 0..4 {
                gx[c] = axpy(axpy(gx[c], sh.dr[c], fx1), sh.ds[c], fx2);
                gd[c] = axpy(axpy(gd[c], sh.dr[c], fd1), sh.ds[c], fd2);
            }
        }
        for p in 0..4 {
            let sh = &TYING[p];
            let der = if p < 2 { &sh.dr } else { &sh.ds };
            for c in 0..4 {
                gx[c] = axpy(gx[c], q_t[p] * der[c], dbar_t[p]);
                gd[c] = axpy(gd[c], q_t[p] * sh.n[c], a_t[p]);
            }
        }
        if let Some(rm) = &self.reduced {
            energy += rm.gradient(x, &mut gx);
        }
        if let Some(tw) = &twist {
            // ∂t/∂xₖ = hₖ d̄, ∂t/∂dₖ = ¼ x_h; the energy's factor is −2 n_c t.
            let f = -2.0 * n_c * tw.t;
            for c in 0..4 {
                gx[c] = axpy(gx[c], f * HOURGLASS[c], tw.dbar);
                gd[c] = axpy(gd[c], 0.25 * f, tw.xh);
            }
        }
        out.gx = gx;
        out.gd = gd;
        energy
    }

    /// The element energy split into its membrane, bending and transverse-shear parts, N·mm
    /// (their sum is `director_gradient`'s W).
    pub fn energy_parts(&self, x: &[V3; 4], d: &[V3; 4]) -> [f64; 3] {
        let mut gamma_t = [0.0; 4];
        for p in 0..4 {
            let sh = &TYING[p];
            let a = if p < 2 { combine(&sh.dr, x) } else { combine(&sh.ds, x) };
            gamma_t[p] = dot(a, combine(&sh.n, d)) - self.tying_ref[p];
        }
        let twist = self.twist(x, d);
        let mut parts = [0.0; 3];
        for g in 0..4 {
            let gp = &self.gauss[g];
            let GaussKinematics { mut e, k, gam, .. } = gp.kinematics(g, x, d, &gamma_t);
            if let Some(tw) = &twist {
                e = tw.corrected(e, g, self.twist_ref);
            }
            let q = [gp.ds[0] * gam[0] + gp.ds[2] * gam[1], gp.ds[2] * gam[0] + gp.ds[1] * gam[1]];
            parts[0] += match &self.law {
                None => 0.5 * dot(e, sym3_mul(&gp.dm, e)),
                Some(law) => Self::tension_field_response(law, gp, e, false).0,
            };
            parts[1] += 0.5 * dot(k, sym3_mul(&gp.db, k));
            parts[2] += 0.5 * (gam[0] * q[0] + gam[1] * q[1]);
        }
        if let Some(rm) = &self.reduced {
            parts[0] += rm.energy(x);
        }
        parts
    }

    /// Internal force Q = ∂W/∂(u, α, β) (N and N·mm, 20 entries, node-major) and the energy W.
    pub fn internal_force(&self, kin: &ElementKinematics, q: &mut [f64; ELEMENT_DOFS]) -> f64 {
        let mut g = DirectorGradient::default();
        let w = self.director_gradient(&kin.x, &kin.d, &mut g);
        project_gradient(kin, &g, q);
        w
    }

    /// Internal force and the consistent tangent K = ∂Q/∂(u, α, β) (full 20×20, symmetric).
    pub fn tangent(
        &self,
        kin: &ElementKinematics,
        q: &mut [f64; ELEMENT_DOFS],
        k: &mut [[f64; ELEMENT_DOFS]; ELEMENT_DOFS],
    ) -> f64 {
        self.tangent_of(kin, q, k, Stiffness::Consistent)
    }

    /// Internal force and a tangent of the requested kind.
    pub fn tangent_of(
        &self,
        kin: &ElementKinematics,
        q: &mut [f64; ELEMENT_DOFS],
        k: &mut [[f64; ELEMENT_DOFS]; ELEMENT_DOFS],
        kind: Stiffness,
    ) -> f64 {
        let x = &kin.x;
        let d = &kin.d;
        let mut g = DirectorGradient::default();
        let energy = self.director_gradient(x, d, &mut g);
        project_gradient(kin, &g, q);
        for row in k.iter_mut() {
            *row = [0.0; ELEMENT_DOFS];
        }
        // Rotation DOF columns of a director-space row: ∂dₖ/∂α = −v₂ₖ, ∂dₖ/∂β = v₁ₖ.
        let to_u = |bx: &[V3; 4], bd: &[V3; 4]| -> [f64; ELEMENT_DOFS] {
            let mut b = [0.0; ELEMENT_DOFS];
            for c in 0..4 {
                b[5 * c] = bx[c][0];
                b[5 * c + 1] = bx[c][1];
                b[5 * c + 2] = bx[c][2];
                b[5 * c + 3] = -dot(bd[c], kin.v2[c]);
                b[5 * c + 4] = dot(bd[c], kin.v1[c]);
            }
            b
        };
        // Tying-point shear rows and their strains.
        let mut b_t = [[0.0; ELEMENT_DOFS]; 4];
        let mut a_t = [[0.0; 3]; 4];
        let mut gamma_t = [0.0; 4];
        for p in 0..4 {
            let sh = &TYING[p];
            let der = if p < 2 { &sh.dr } else { &sh.ds };
            let a = combine(der, x);
            let dbar = combine(&sh.n, d);
            a_t[p] = a;
            gamma_t[p] = dot(a, dbar) - self.tying_ref[p];
            let bx = [scale(der[0], dbar), scale(der[1], dbar), scale(der[2], dbar), scale(der[3], dbar)];
            let bd = [scale(sh.n[0], a), scale(sh.n[1], a), scale(sh.n[2], a), scale(sh.n[3], a)];
            b_t[p] = to_u(&bx, &bd);
        }
        let mut s_xx = [[0.0; 4]; 4];
        let mut s_xd = [[0.0; 4]; 4];
        let mut q_t = [0.0; 4];
        let twist = self.twist(x, d);
        // The twist's row ∂t/∂(u, α, β) (`mitc4_notwist`).
        let b_tw = twist.map(|tw| to_u(&HOURGLASS.map(|h| scale(h, tw.dbar)), &[scale(0.25, tw.xh); 4]));
        let mut n_c = 0.0;
        for gi in 0..4 {
            let sh = &GAUSS[gi];
            let gp = &self.gauss[gi];
            let GaussKinematics { a1, a2, b1, b2, mut e, k: kap, gam, w } = gp.kinematics(gi, x, d, &gamma_t);
            if let Some(tw) = &twist {
                e = tw.corrected(e, gi, self.twist_ref);
            }
            // The membrane resultant and material stiffness: S = C E, or the tension field's.
            let (n, dm) = match &self.law {
                None => (sym3_mul(&gp.dm, e), gp.dm),
                Some(law) => match kind {
                    Stiffness::Consistent => {
                        let (_, n, dm) = Self::tension_field_response(law, gp, e, true);
                        (n, dm)
                    }
                    Stiffness::ElasticBound => {
                        let (_, n, _) = Self::tension_field_response(law, gp, e, false);
                        (n, gp.dm.map(|v| (1.0 + law.eta) * v))
                    }
                },
            };
            if twist.is_some() {
                n_c += dot(n, Twist::weights(gi));
            }
            let m = sym3_mul(&gp.db, kap);
            let qs = [gp.ds[0] * gam[0] + gp.ds[2] * gam[1], gp.ds[2] * gam[0] + gp.ds[1] * gam[1]];
            q_t[0] += w[0] * qs[0];
            q_t[1] += w[1] * qs[0];
            q_t[2] += w[2] * qs[1];
            q_t[3] += w[3] * qs[1];
            // B rows: membrane (3), bending (3), shear (2).
            let zero = [[0.0; 3]; 4];
            let mut bm = [[0.0; ELEMENT_DOFS]; 3];
            let mut bb = [[0.0; ELEMENT_DOFS]; 3];
            // Membrane rows only where the Gauss points carry the membrane (`gauss_membrane`).
            let membrane = self.gauss_membrane();
            if membrane {
                let mut x0 = zero;
                let mut x1 = zero;
                let mut x2 = zero;
                for c in 0..4 {
                    x0[c] = scale(sh.dr[c], a1);
                    x1[c] = scale(sh.ds[c], a2);
                    x2[c] = add(scale(sh.dr[c], a2), scale(sh.ds[c], a1));
                }
                bm[0] = to_u(&x0, &zero);
                bm[1] = to_u(&x1, &zero);
                bm[2] = to_u(&x2, &zero);
                if let (Some(tw), Some(bt)) = (&twist, &b_tw) {
                    // ∂ê/∂q −= 2 t c_g ∂t/∂q.
                    let c = Twist::weights(gi);
                    for i in 0..3 {
                        for j in 0..ELEMENT_DOFS {
                            bm[i][j] -= 2.0 * tw.t * c[i] * bt[j];
                        }
                    }
                }
            }
            // Bending rows.
            {
                let (mut y0, mut y1, mut y2) = (zero, zero, zero);
                let (mut z0, mut z1, mut z2) = (zero, zero, zero);
                for c in 0..4 {
                    y0[c] = scale(sh.dr[c], b1);
                    z0[c] = scale(sh.dr[c], a1);
                    y1[c] = scale(sh.ds[c], b2);
                    z1[c] = scale(sh.ds[c], a2);
                    y2[c] = add(scale(sh.dr[c], b2), scale(sh.ds[c], b1));
                    z2[c] = add(scale(sh.ds[c], a1), scale(sh.dr[c], a2));
                }
                bb[0] = to_u(&y0, &z0);
                bb[1] = to_u(&y1, &z1);
                bb[2] = to_u(&y2, &z2);
            }
            let mut bs = [[0.0; ELEMENT_DOFS]; 2];
            for j in 0..ELEMENT_DOFS {
                bs[0][j] = w[0] * b_t[0][j] + w[1] * b_t[1][j];
                bs[1][j] = w[2] * b_t[2][j] + w[3] * b_t[3][j];
            }
            // Material part Bᵀ D B, upper triangle.
            let mut dbm = [[0.0; ELEMENT_DOFS]; 3];
            let mut dbb = [[0.0; ELEMENT_DOFS]; 3];
            let mut dbs = [[0.0; ELEMENT_DOFS]; 2];
            for j in 0..ELEMENT_DOFS {
                if membrane {
                    let v = sym3_mul(&dm, [bm[0][j], bm[1][j], bm[2][j]]);
                    for r in 0..3 {
                        dbm[r][j] = v[r];
                    }
                }
                let u = sym3_mul(&gp.db, [bb[0][j], bb[1][j], bb[2][j]]);
                for r in 0..3 {
                    dbb[r][j] = u[r];
                }
                dbs[0][j] = gp.ds[0] * bs[0][j] + gp.ds[2] * bs[1][j];
                dbs[1][j] = gp.ds[2] * bs[0][j] + gp.ds[1] * bs[1][j];
            }
            for i in 0..ELEMENT_DOFS {
                let (bm0, bm1, bm2) = (bm[0][i], bm[1][i], bm[2][i]);
                let (bb0, bb1, bb2) = (bb[0][i], bb[1][i], bb[2][i]);
                let (bs0, bs1) = (bs[0][i], bs[1][i]);
                let row = &mut k[i];
                if membrane {
                    for j in i..ELEMENT_DOFS {
                        row[j] += bm0 * dbm[0][j]
                            + bm1 * dbm[1][j]
                            + bm2 * dbm[2][j]
                            + bb0 * dbb[0][j]
                            + bb1 * dbb[1][j]
                            + bb2 * dbb[2][j]
                            + bs0 * dbs[0][j]
                            + bs1 * dbs[1][j];
                    }
                } else {
                    // The same sum without the zero membrane terms (`gauss_membrane`).
                    for j in i..ELEMENT_DOFS {
                        row[j] +=
                            bb0 * dbb[0][j] + bb1 * dbb[1][j] + bb2 * dbb[2][j] + bs0 * dbs[0][j] + bs1 * dbs[1][j];
                    }
                }
            }
            // Geometric part: stress resultants times the constant second derivatives.
            for a in 0..4 {
                for b in 0..4 {
                    let rr = sh.dr[a] * sh.dr[b];
                    let ss = sh.ds[a] * sh.ds[b];
                    let rs = sh.dr[a] * sh.ds[b] + sh.ds[a] * sh.dr[b];
                    if membrane {
                        s_xx[a][b] += n[0] * rr + n[1] * ss + n[2] * rs;
                    }
                    s_xd[a][b] += m[0] * rr + m[1] * ss + m[2] * rs;
                }
            }
        }
        for p in 0..4 {
            let sh = &TYING[p];
            let der = if p < 2 { &sh.dr } else { &sh.ds };
            for a in 0..4 {
                for b in 0..4 {
                    s_xd[a][b] += q_t[p] * der[a] * sh.n[b];
                }
            }
        }
        if let Some(rm) = &self.reduced {
            rm.tangent(x, k, &mut s_xx);
        }
        if let (Some(tw), Some(bt)) = (&twist, &b_tw) {
            // Second derivative of −n_c (t² − T²): −2 n_c (∂t ⊗ ∂t + t ∂²t), ∂²t/∂xₐ∂d_b = hₐ/4.
            for a in 0..4 {
                for b in 0..4 {
                    s_xd[a][b] += -2.0 * n_c * tw.t * HOURGLASS[a] * 0.25;
                }
            }
            for i in 0..ELEMENT_DOFS {
                for j in i..ELEMENT_DOFS {
                    k[i][j] += -2.0 * n_c * bt[i] * bt[j];
                }
            }
        }
        for a in 0..4 {
            for b in 0..4 {
                for i in 0..3 {
                    let (r, c) = (5 * a + i, 5 * b + i);
                    if r <= c {
                        k[r][c] += s_xx[a][b];
                    }
                    // x_a – rotations of node b (through d_b), and its transpose.
                    let t1 = -s_xd[a][b] * kin.v2[b][i];
                    let t2 = s_xd[a][b] * kin.v1[b][i];
                    let (ra, cb3, cb4) = (5 * a + i, 5 * b + 3, 5 * b + 4);
                    if ra <= cb3 {
                        k[ra][cb3] += t1
                    } else {
                        k[cb3][ra] += t1
                    }
                    if ra <= cb4 {
                        k[ra][cb4] += t2
                    } else {
                        k[cb4][ra] += t2
                    }
                }
            }
            // Second variation of the director: ∂²d/∂α² = ∂²d/∂β² = −d.
            let s = -dot(g.gd[a], d[a]);
            k[5 * a + 3][5 * a + 3] += s;
            k[5 * a + 4][5 * a + 4] += s;
        }
        for i in 0..ELEMENT_DOFS {
            for j in 0..i {
                k[i][j] = k[j][i];
            }
        }
        energy
    }

    /// Membrane Green–Lagrange strain [E₁₁, E₂₂, 2E₁₂] at each Gauss point in the local
    /// Cartesian frame (e₁ along ∂x/∂r of the reference; for `mitc4_rm` the strain its energy
    /// uses, ê₀ + [s h₁, r h₂, 0], in the centre's frame).
    pub fn membrane_strains(&self, x: &[V3; 4]) -> [[f64; 3]; 4] {
        if let Some(rm) = &self.reduced {
            return GAUSS_RS.map(|(r, s)| rm.strain_at(x, r, s));
        }
        let mut out = [[0.0; 3]; 4];
        for g in 0..4 {
            let gp = &self.gauss[g];
            // Membrane rows only depend on x; the directors enter κ̂ and γ̂, unused here. (The
            // twist correction of `mitc4_notwist` needs the directors: it is left out of these
            // post-processed strains, where it is of relative order (κh)².)
            let e = gp.kinematics(g, x, x, &[0.0; 4]).e;
            for i in 0..3 {
                out[g][i] = gp.t[i][0] * e[0] + gp.t[i][1] * e[1] + gp.t[i][2] * e[2];
            }
        }
        out
    }

    /// Reference area carried by each Gauss point (mm²).
    pub fn gauss_areas(&self) -> [f64; 4] {
        self.gauss.map(|g| g.area)
    }
}

/// Q from the director-space gradient: translations pass through, rotations use
/// ∂dₖ/∂α = −v₂ₖ, ∂dₖ/∂β = v₁ₖ.
#[inline(always)]
fn project_gradient(kin: &ElementKinematics, g: &DirectorGradient, q: &mut [f64; ELEMENT_DOFS]) {
    for c in 0..4 {
        q[5 * c] = g.gx[c][0];
        q[5 * c + 1] = g.gx[c][1];
        q[5 * c + 2] = g.gx[c][2];
        q[5 * c + 3] = -dot(g.gd[c], kin.v2[c]);
        q[5 * c + 4] = dot(g.gd[c], kin.v1[c]);
    }
}

/// ∫ Nₖ dA over a quadrilateral (mm²): the consistent nodal shares of a uniform area load.
pub fn nodal_area_shares(x: &[V3; 4]) -> [f64; 4] {
    let mut s = [0.0; 4];
    for sh in GAUSS.iter() {
        let jac = norm(cross(combine(&sh.dr, x), combine(&sh.ds, x)));
        for c in 0..4 {
            s[c] += sh.n[c] * jac;
        }
    }
    s
}
