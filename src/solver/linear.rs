//! Sparse symmetric LDLᵀ (faer, unpivoted, AMD ordering) with the inertia of the factor.
//!
//! By Sylvester's law of inertia the number of negative entries of D is the number of
//! negative eigenvalues of K; its parity is the sign of det K (paper eq 11).

use crate::assembly::Assembler;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::{LdltParams, LdltRegularization};
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side, Spec};

/// A factorization that could not be completed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FactorError {
    /// A pivot was exactly zero: K is singular (or the ordering hit a zero pivot).
    #[error("zero pivot at elimination step {index}")]
    ZeroPivot {
        /// Elimination step.
        index: usize,
    },
    /// K or D holds NaN or ±∞.
    #[error("non-finite entry in the tangent or its factor")]
    NonFinite,
    /// Symbolic analysis failed (out of memory or index overflow).
    #[error("symbolic analysis failed: {0}")]
    Symbolic(String),
}

/// Inertia of a factorized symmetric matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Inertia {
    /// Number of negative pivots (= negative eigenvalues).
    pub negative: usize,
    /// Number of positive pivots.
    pub positive: usize,
}

impl Inertia {
    /// Sign of det K: +1 or −1 (the parity of the negative pivots).
    pub fn det_sign(&self) -> i8 {
        if self.negative % 2 == 0 { 1 } else { -1 }
    }
}

/// Symbolic analysis done once per pattern; numeric factorizations reuse it.
pub struct SparseLdlt {
    symbolic: SymbolicCholesky<usize>,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    l_values: Vec<f64>,
    mem: MemBuffer,
    factored: bool,
}

impl std::fmt::Debug for SparseLdlt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseLdlt").field("n", &self.symbolic.nrows()).field("len_l", &self.l_values.len()).finish()
    }
}

impl SparseLdlt {
    /// Analyse the pattern of an assembler (AMD ordering).
    pub fn new(pattern: &Assembler) -> Result<SparseLdlt, FactorError> {
        SparseLdlt::from_pattern(pattern.n(), pattern.col_ptr().to_vec(), pattern.row_idx().to_vec())
    }

    /// Analyse an upper-triangle CSC pattern of order n (rows sorted within each column).
    pub fn from_pattern(n: usize, col_ptr: Vec<usize>, row_idx: Vec<usize>) -> Result<SparseLdlt, FactorError> {
        if col_ptr.len() != n + 1 || col_ptr.last() != Some(&row_idx.len()) || row_idx.iter().any(|&r| r >= n) {
            return Err(FactorError::Symbolic(format!("malformed CSC pattern of order {n}")));
        }
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let symbolic = factorize_symbolic_cholesky(sym, Side::Upper, SymmetricOrdering::Amd, CholeskySymbolicParams::default())
            .map_err(|e| FactorError::Symbolic(format!("{e:?}")))?;
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Spec::<LdltParams, f64>::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        let mem = MemBuffer::try_new(req).map_err(|e| FactorError::Symbolic(format!("{e:?}")))?;
        let l_values = vec![0.0; symbolic.len_val()];
        Ok(SparseLdlt { symbolic, col_ptr, row_idx, l_values, mem, factored: false })
    }

    /// Factorize K (values in the pattern's order) and return its inertia.
    pub fn factorize(&mut self, k_values: &[f64]) -> Result<Inertia, FactorError> {
        self.factored = false;
        if k_values.iter().any(|v| !v.is_finite()) {
            return Err(FactorError::NonFinite);
        }
        let n = self.symbolic.nrows();
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let a = SparseColMatRef::new(sym, k_values);
        let stack = MemStack::new(&mut self.mem);
        self.symbolic
            .factorize_numeric_ldlt(&mut self.l_values, a, Side::Upper, LdltRegularization::default(), Par::Seq, stack, Spec::default())
            .map_err(|e| match e {
                faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index } => FactorError::ZeroPivot { index },
            })?;
        let mut inertia = Inertia::default();
        let mut count = |d: f64| -> Result<(), FactorError> {
            if !d.is_finite() {
                return Err(FactorError::NonFinite);
            }
            if d < 0.0 {
                inertia.negative += 1;
            } else {
                inertia.positive += 1;
            }
            Ok(())
        };
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                let (cp, ri) = (s.col_ptr(), s.row_idx());
                for j in 0..n {
                    let pos = (cp[j]..cp[j + 1]).find(|&p| ri[p] == j).ok_or(FactorError::NonFinite)?;
                    count(self.l_values[pos])?;
                }
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let ldlt = faer::sparse::linalg::cholesky::supernodal::SupernodalLdltRef::new(s, &self.l_values);
                for sn in 0..s.n_supernodes() {
                    let node = ldlt.supernode(sn).val();
                    for i in 0..node.ncols() {
                        count(node[(i, i)])?;
                    }
                }
            }
        }
        self.factored = true;
        Ok(inertia)
    }

    /// The number of stored entries of L (with D): the factor's size, and the bytes a solve
    /// streams twice (forward and back), 8 each.
    pub fn factor_len(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Solve K x = b in place with the last successful factorization.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) {
        assert!(self.factored, "solve_in_place needs a successful factorization");
        let n = rhs.len();
        let ldlt = LdltRef::new(&self.symbolic, &self.l_values);
        let stack = MemStack::new(&mut self.mem);
        ldlt.solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(rhs, n, 1), Par::Seq, stack);
    }
}
