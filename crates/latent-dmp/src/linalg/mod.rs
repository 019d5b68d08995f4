//! Dense linear algebra: the only module that calls into `faer`.
//!
//! The rest of the crate works on [`nalgebra::DMatrix<f64>`] (column-major, serde-able);
//! the decompositions here view those buffers as `faer` matrices without copying the input
//! and run sequentially (`Par::Seq`): on matrices of a few hundred rows, threads only cost.
//!
//! * [`Cholesky`] — $A = L L^\top$ with GPmat's jitter escalation (`ndlutil/jitChol.m`):
//!   a plain factorisation first, then $A + \epsilon_k I$ with
//!   $\epsilon_k = |\overline{\operatorname{diag} A}| \cdot 10^{-6} \cdot 10^{k}$, $k = 1, 2, \dots$,
//!   at most `max_tries` attempts in all. $\log|A| = 2 \sum_i \log L_{ii}$.
//! * [`sym_eigen`] — $A = U \Lambda U^\top$ for symmetric $A$, eigenvalues ascending.
//! * [`matmul`] — $C = \alpha\, \mathrm{op}(A)\, \mathrm{op}(B)$.
//! * [`SpdInverseWorkspace`] — $A^{-1}$ and $\log|A|$ of an SPD matrix for the GP gradient,
//!   with the same jitter escalation: on 8 × 8 register tiles where the CPU has fused
//!   multiply–add (AVX-512F or AVX2 with FMA, aarch64; `spd_tiles`, written by hand, bitwise
//!   the same result on all of them), otherwise by a recursion of faer products.
//!
//! # Example
//! ```
//! use latent_dmp::linalg::Cholesky;
//! use nalgebra::DMatrix;
//! let a = DMatrix::from_row_slice(2, 2, &[4.0, 2.0, 2.0, 3.0]);
//! let chol = Cholesky::new(&a).unwrap();
//! assert!((chol.log_det() - (8.0f64).ln()).abs() < 1e-12);
//! let x = chol.solve(&DMatrix::from_row_slice(2, 1, &[1.0, 2.0]));
//! assert!(((&a * &x)[(1, 0)] - 2.0).abs() < 1e-12);
//! ```

use faer::linalg::solvers::Solve;
use faer::prelude::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatMut, MatRef, Par, Side};
use nalgebra::{DMatrix, DVector};

mod spd_tiles;

/// Errors of the linear-algebra layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LinalgError {
    /// The matrix is not positive definite even after the last jitter attempt.
    #[error(
        "matrix of size {size} is not positive definite even with jitter {last_jitter:e} \
         ({tries} attempts; first failing pivot {pivot})"
    )]
    NotPositiveDefinite {
        /// Matrix dimension.
        size: usize,
        /// Number of factorisation attempts made.
        tries: usize,
        /// Jitter of the last attempt.
        last_jitter: f64,
        /// Index of the failing pivot in the last attempt.
        pivot: usize,
    },
    /// The input contains NaN or infinite entries.
    #[error("matrix contains a non-finite entry at ({row}, {col})")]
    NonFinite {
        /// Row of the first offending entry.
        row: usize,
        /// Column of the first offending entry.
        col: usize,
    },
    /// The eigen-solver did not converge.
    #[error("symmetric eigen-decomposition did not converge")]
    EigenNoConvergence,
    /// Shapes do not fit.
    #[error("dimension mismatch: {0}")]
    Shape(String),
}

/// View a column-major nalgebra matrix as a faer matrix (no copy).
#[inline]
pub(crate) fn as_faer(a: &DMatrix<f64>) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(a.as_slice(), a.nrows(), a.ncols())
}

/// Mutable faer view of a column-major nalgebra matrix (no copy).
#[inline]
pub(crate) fn as_faer_mut(a: &mut DMatrix<f64>) -> MatMut<'_, f64> {
    let (r, c) = a.shape();
    MatMut::from_column_major_slice_mut(a.as_mut_slice(), r, c)
}

#[inline]
fn to_nalgebra(m: MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// First non-finite entry of a matrix, if any.
pub fn find_non_finite(a: &DMatrix<f64>) -> Option<(usize, usize)> {
    let r = a.nrows();
    a.as_slice()
        .iter()
        .position(|v| !v.is_finite())
        .map(|k| (k % r.max(1), k / r.max(1)))
}

/// GPmat's jitter escalation (`jitChol`): `attempt(0)` first, then
/// `attempt(|mean diag a| · 1e-6 · 10^k)` for k = 1, 2, …, at most `max_tries` calls in all,
/// until one succeeds; `attempt` returns the failing pivot otherwise. Returns the jitter of
/// the successful attempt.
fn escalate_jitter(
    a: &DMatrix<f64>,
    max_tries: usize,
    mut attempt: impl FnMut(f64) -> Result<(), usize>,
) -> Result<f64, LinalgError> {
    let n = a.nrows();
    let mean_diag = if n == 0 {
        0.0
    } else {
        (0..n).map(|i| a[(i, i)]).sum::<f64>().abs() / n as f64
    };
    let tries = max_tries.max(1);
    let mut jitter = 0.0;
    let mut last_pivot = 0;
    for k in 0..tries {
        if k > 0 {
            jitter = mean_diag * 1e-6 * 10f64.powi(k as i32);
        }
        match attempt(jitter) {
            Ok(()) => return Ok(jitter),
            Err(pivot) => last_pivot = pivot,
        }
    }
    Err(LinalgError::NotPositiveDefinite {
        size: n,
        tries,
        last_jitter: jitter,
        pivot: last_pivot,
    })
}

/// The input of a workspace made for `n × n` matrices: the shape, then a finite lower
/// triangle (all that the factorisations read).
fn check_workspace_input(what: &str, n: usize, a: &DMatrix<f64>) -> Result<(), LinalgError> {
    if a.shape() != (n, n) {
        return Err(LinalgError::Shape(format!(
            "{what} of size {n} given a {}x{} matrix",
            a.nrows(),
            a.ncols()
        )));
    }
    match lower_non_finite(a) {
        Some((row, col)) => Err(LinalgError::NonFinite { row, col }),
        None => Ok(()),
    }
}

/// First non-finite entry of the lower triangle (diagonal included) of a square matrix.
///
/// Each column is first summed as $\sum_i 0 \cdot a_i$, zero exactly when every entry is
/// finite (NaN otherwise: $0 \cdot \infty$ and $0 \cdot \text{NaN}$ are NaN); the
/// branch-free sum vectorises, and only a column that fails it is searched for the entry.
fn lower_non_finite(a: &DMatrix<f64>) -> Option<(usize, usize)> {
    let n = a.nrows();
    (0..n).find_map(|j| {
        let col = &a.as_slice()[j * n + j..(j + 1) * n];
        if col.iter().map(|v| 0.0 * v).sum::<f64>() == 0.0 {
            return None;
        }
        col.iter().position(|v| !v.is_finite()).map(|k| (j + k, j))
    })
}

/// Cholesky factor $L$ of a symmetric positive definite matrix, with the jitter that was
/// needed to obtain it.
#[derive(Debug, Clone)]
pub struct Cholesky {
    l: Mat<f64>,
    jitter: f64,
}

impl Cholesky {
    /// Default number of attempts, as GPmat's `jitChol`.
    pub const DEFAULT_MAX_TRIES: usize = 10;

    /// Factorise with GPmat's jitter escalation and [`Self::DEFAULT_MAX_TRIES`] attempts.
    pub fn new(a: &DMatrix<f64>) -> Result<Self, LinalgError> {
        Self::with_max_tries(a, Self::DEFAULT_MAX_TRIES)
    }

    /// Factorise with at most `max_tries` attempts (the first without jitter).
    pub fn with_max_tries(a: &DMatrix<f64>, max_tries: usize) -> Result<Self, LinalgError> {
        let _simd = SimdStateGuard;
        let n = a.nrows();
        if a.ncols() != n {
            return Err(LinalgError::Shape(format!(
                "Cholesky of a {}x{} matrix",
                n,
                a.ncols()
            )));
        }
        if let Some((row, col)) = find_non_finite(a) {
            return Err(LinalgError::NonFinite { row, col });
        }
        let base = as_faer(a);
        let mut l = None;
        let jitter = escalate_jitter(a, max_tries, |jitter| {
            let res = if jitter == 0.0 {
                base.llt(Side::Lower)
            } else {
                let mut m = base.to_owned();
                for i in 0..n {
                    m[(i, i)] += jitter;
                }
                m.llt(Side::Lower)
            };
            match res {
                Ok(llt) => {
                    l = Some(llt.L().to_owned());
                    Ok(())
                }
                Err(faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index }) => {
                    Err(index)
                }
            }
        })?;
        Ok(Self {
            l: l.expect("set by the successful attempt"),
            jitter,
        })
    }

    /// Dimension of the factorised matrix.
    pub fn dim(&self) -> usize {
        self.l.nrows()
    }

    /// Jitter added to the diagonal (0 when the plain factorisation succeeded).
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// $\log |A + \epsilon I| = 2 \sum_i \log L_{ii}$.
    pub fn log_det(&self) -> f64 {
        2.0 * (0..self.dim()).map(|i| self.l[(i, i)].ln()).sum::<f64>()
    }

    /// The lower-triangular factor as an nalgebra matrix.
    pub fn l(&self) -> DMatrix<f64> {
        to_nalgebra(self.l.as_ref())
    }

    /// $A^{-1} B$.
    pub fn solve(&self, b: &DMatrix<f64>) -> DMatrix<f64> {
        let mut x = b.clone();
        self.solve_in_place(&mut x);
        x
    }

    /// $B \leftarrow A^{-1} B$ in place.
    pub fn solve_in_place(&self, b: &mut DMatrix<f64>) {
        let _simd = SimdStateGuard;
        // L Lᵀ x = b: forward then backward substitution with the stored factor.
        let mut bm = as_faer_mut(b);
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(
            self.l.as_ref(),
            bm.as_mut(),
            Par::Seq,
        );
        faer::linalg::triangular_solve::solve_upper_triangular_in_place(
            self.l.as_ref().transpose(),
            bm.as_mut(),
            Par::Seq,
        );
    }

    /// $L^{-1} B$ (forward substitution only).
    pub fn solve_lower(&self, b: &DMatrix<f64>) -> DMatrix<f64> {
        let _simd = SimdStateGuard;
        let mut x = b.clone();
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(
            self.l.as_ref(),
            as_faer_mut(&mut x),
            Par::Seq,
        );
        x
    }

    /// $A^{-1}$ (symmetric), as GPmat's `pdinv`.
    pub fn inverse(&self) -> DMatrix<f64> {
        let n = self.dim();
        let mut out = DMatrix::<f64>::zeros(n, n);
        self.inverse_into(&mut out);
        out
    }

    /// $A^{-1}$ written into `out` (resized if needed).
    pub fn inverse_into(&self, out: &mut DMatrix<f64>) {
        let _simd = SimdStateGuard;
        let n = self.dim();
        if out.shape() != (n, n) {
            *out = DMatrix::zeros(n, n);
        }
        let mut mem = faer::dyn_stack::MemBuffer::new(
            faer::linalg::cholesky::llt::inverse::inverse_scratch::<f64>(n, Par::Seq),
        );
        let stack = faer::dyn_stack::MemStack::new(&mut mem);
        let mut o = as_faer_mut(out);
        faer::linalg::cholesky::llt::inverse::inverse(o.as_mut(), self.l.as_ref(), Par::Seq, stack);
        // faer fills the lower triangle; mirror it.
        for j in 0..n {
            for i in 0..j {
                o[(i, j)] = o[(j, i)];
            }
        }
    }
}

/// Symmetric eigen-decomposition $A = U \operatorname{diag}(\lambda) U^\top$ with eigenvalues
/// in ascending order; the columns of `U` are orthonormal eigenvectors.
pub fn sym_eigen(a: &DMatrix<f64>) -> Result<(DVector<f64>, DMatrix<f64>), LinalgError> {
    let _simd = SimdStateGuard;
    let n = a.nrows();
    if a.ncols() != n {
        return Err(LinalgError::Shape(format!(
            "eigen-decomposition of a {}x{} matrix",
            n,
            a.ncols()
        )));
    }
    if let Some((row, col)) = find_non_finite(a) {
        return Err(LinalgError::NonFinite { row, col });
    }
    // Symmetrise explicitly so that only the lower triangle matters.
    let evd = as_faer(a)
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| LinalgError::EigenNoConvergence)?;
    let s = evd.S();
    let vals = DVector::from_fn(n, |i, _| s[i]);
    Ok((vals, to_nalgebra(evd.U())))
}

/// `(U, s, V)` of a thin SVD.
pub type SvdParts = (DMatrix<f64>, DVector<f64>, DMatrix<f64>);

/// Thin singular value decomposition $A = U \operatorname{diag}(s) V^\top$, singular values
/// descending.
pub fn thin_svd(a: &DMatrix<f64>) -> Result<SvdParts, LinalgError> {
    let _simd = SimdStateGuard;
    if let Some((row, col)) = find_non_finite(a) {
        return Err(LinalgError::NonFinite { row, col });
    }
    let svd = as_faer(a)
        .thin_svd()
        .map_err(|_| LinalgError::EigenNoConvergence)?;
    let s = svd.S();
    let k = a.nrows().min(a.ncols());
    Ok((
        to_nalgebra(svd.U()),
        DVector::from_fn(k, |i, _| s[i]),
        to_nalgebra(svd.V()),
    ))
}

/// Whether an operand enters a product transposed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    /// As is.
    N,
    /// Transposed.
    T,
}

/// $C \leftarrow \alpha\, \mathrm{op}(A)\, \mathrm{op}(B) + \beta_{\text{acc}} C$ where the
/// accumulate flag keeps the old $C$ (`accumulate = true`) or replaces it.
pub fn gemm_into(
    c: &mut DMatrix<f64>,
    accumulate: bool,
    alpha: f64,
    a: &DMatrix<f64>,
    op_a: Op,
    b: &DMatrix<f64>,
    op_b: Op,
) {
    let fa = as_faer(a);
    let fb = as_faer(b);
    let fa = if op_a == Op::T { fa.transpose() } else { fa };
    let fb = if op_b == Op::T { fb.transpose() } else { fb };
    let acc = if accumulate {
        Accum::Add
    } else {
        Accum::Replace
    };
    gemm_view(as_faer_mut(c), acc, fa, fb, alpha);
}

/// Clear the upper halves of the vector registers after faer's matrix-product kernels.
///
/// The AVX-512 micro-kernels of faer's x86 matrix product return with the upper register
/// state dirty; until a `vzeroupper`, every legacy-SSE instruction that follows (most of
/// this crate and libm's `exp` wrapper are compiled for baseline x86-64) pays a
/// state-transition penalty. Measured on an AVX-512 Xeon: a DMP's response build (5 000
/// `exp` calls after one product) took 570 µs instead of 100 µs.
#[inline]
pub(crate) fn clear_upper_simd_state() {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX (checked just above).
        unsafe { zero_upper() }
    }
}

/// Calls [`clear_upper_simd_state`] when dropped: put at the top of every function that
/// runs faer kernels, so that each return path clears the state.
struct SimdStateGuard;

impl Drop for SimdStateGuard {
    #[inline]
    fn drop(&mut self) {
        clear_upper_simd_state();
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn zero_upper() {
    std::arch::x86_64::_mm256_zeroupper();
}

/// $\mathrm{op}(A)\, \mathrm{op}(B)$ as a new matrix.
pub fn matmul(a: &DMatrix<f64>, op_a: Op, b: &DMatrix<f64>, op_b: Op) -> DMatrix<f64> {
    let rows = if op_a == Op::N { a.nrows() } else { a.ncols() };
    let cols = if op_b == Op::N { b.ncols() } else { b.nrows() };
    let mut c = DMatrix::zeros(rows, cols);
    gemm_into(&mut c, false, 1.0, a, op_a, b, op_b);
    c
}

/// Solve the symmetric positive (semi)definite system $(A + \lambda I) X = B$ by Cholesky
/// with jitter; a convenience for regularised least squares.
pub fn solve_spd(
    a: &DMatrix<f64>,
    ridge: f64,
    b: &DMatrix<f64>,
) -> Result<DMatrix<f64>, LinalgError> {
    let mut m = a.clone();
    for i in 0..m.nrows() {
        m[(i, i)] += ridge;
    }
    Ok(Cholesky::new(&m)?.solve(b))
}

/// General dense solve $A X = B$ by LU with partial pivoting.
pub fn solve_general(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    let _simd = SimdStateGuard;
    if a.nrows() != a.ncols() || a.nrows() != b.nrows() {
        return Err(LinalgError::Shape(format!(
            "solve of {}x{} with rhs {}x{}",
            a.nrows(),
            a.ncols(),
            b.nrows(),
            b.ncols()
        )));
    }
    let lu = as_faer(a).partial_piv_lu();
    let mut x = b.clone();
    lu.solve_in_place(as_faer_mut(&mut x));
    if let Some((row, col)) = find_non_finite(&x) {
        return Err(LinalgError::NonFinite { row, col });
    }
    Ok(x)
}

// ===========================================================================================
// Preallocated routines for hot loops (GP objectives evaluated thousands of times).
// ===========================================================================================

/// A Cholesky factorisation working in preallocated buffers: the factor, the scratch memory
/// of `faer` and the jitter of the last factorisation are kept and reused, so that repeated
/// factorisations of matrices of one size allocate nothing.
///
/// Jitter escalation is GPmat's (`jitChol`, see [`Cholesky`]).
///
/// # Example
/// ```
/// use latent_dmp::linalg::CholeskyWorkspace;
/// use nalgebra::DMatrix;
/// let a = DMatrix::from_row_slice(2, 2, &[4.0, 2.0, 2.0, 3.0]);
/// let mut ws = CholeskyWorkspace::new(2);
/// ws.factor(&a, 10).unwrap();
/// assert!((ws.log_det() - 8f64.ln()).abs() < 1e-12);
/// let mut inv = DMatrix::zeros(2, 2);
/// ws.inverse_into(&mut inv);
/// assert!(((&a * &inv) - DMatrix::identity(2, 2)).abs().max() < 1e-12);
/// ```
pub struct CholeskyWorkspace {
    n: usize,
    l: DMatrix<f64>,
    mem: faer::dyn_stack::MemBuffer,
    jitter: f64,
}

impl std::fmt::Debug for CholeskyWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CholeskyWorkspace")
            .field("n", &self.n)
            .field("jitter", &self.jitter)
            .finish_non_exhaustive()
    }
}

impl Clone for CholeskyWorkspace {
    fn clone(&self) -> Self {
        let mut c = Self::new(self.n);
        c.l.copy_from(&self.l);
        c.jitter = self.jitter;
        c
    }
}

impl CholeskyWorkspace {
    /// Buffers for `n × n` matrices.
    pub fn new(n: usize) -> Self {
        use faer::dyn_stack::StackReq;
        let req = StackReq::any_of(&[
            faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(
                n,
                Par::Seq,
                Default::default(),
            ),
            faer::linalg::cholesky::llt::inverse::inverse_scratch::<f64>(n, Par::Seq),
        ]);
        Self {
            n,
            l: DMatrix::zeros(n, n),
            mem: faer::dyn_stack::MemBuffer::new(req),
            jitter: 0.0,
        }
    }

    /// Matrix size the buffers are made for.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Factorise `a` (only its lower triangle is read) with GPmat's jitter escalation, at most
    /// `max_tries` attempts. Returns the jitter added to the diagonal (0 for the plain
    /// factorisation).
    pub fn factor(&mut self, a: &DMatrix<f64>, max_tries: usize) -> Result<f64, LinalgError> {
        let _simd = SimdStateGuard;
        check_workspace_input("Cholesky workspace", self.n, a)?;
        escalate_jitter(a, max_tries, |jitter| self.factor_once(a, jitter))
    }

    /// One factorisation of the lower triangle of `a` plus `jitter` on the diagonal (no
    /// finiteness check); the failing pivot otherwise.
    fn factor_once(&mut self, a: &DMatrix<f64>, jitter: f64) -> Result<(), usize> {
        let _simd = SimdStateGuard;
        let n = self.n;
        for j in 0..n {
            let src = &a.as_slice()[j * n + j..(j + 1) * n];
            let dst = &mut self.l.as_mut_slice()[j * n + j..(j + 1) * n];
            dst.copy_from_slice(src);
            dst[0] += jitter;
        }
        let stack = faer::dyn_stack::MemStack::new(&mut self.mem);
        match faer::linalg::cholesky::llt::factor::cholesky_in_place(
            as_faer_mut(&mut self.l),
            Default::default(),
            Par::Seq,
            stack,
            Default::default(),
        ) {
            Ok(_) => {
                self.jitter = jitter;
                Ok(())
            }
            Err(faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index }) => {
                Err(index)
            }
        }
    }

    /// Jitter of the last successful factorisation.
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// $\log|A + \epsilon I| = 2\sum_i \log L_{ii}$ of the last factorisation.
    pub fn log_det(&self) -> f64 {
        2.0 * (0..self.n).map(|i| self.l[(i, i)].ln()).sum::<f64>()
    }

    /// $B \leftarrow L^{-1} B$.
    pub fn solve_lower_in_place(&self, b: &mut DMatrix<f64>) {
        let _simd = SimdStateGuard;
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(
            as_faer(&self.l),
            as_faer_mut(b),
            Par::Seq,
        );
    }

    /// $B \leftarrow L^{-\top} B$.
    pub fn solve_upper_in_place(&self, b: &mut DMatrix<f64>) {
        let _simd = SimdStateGuard;
        faer::linalg::triangular_solve::solve_upper_triangular_in_place(
            as_faer(&self.l).transpose(),
            as_faer_mut(b),
            Par::Seq,
        );
    }

    /// $B \leftarrow A^{-1} B$.
    pub fn solve_in_place(&self, b: &mut DMatrix<f64>) {
        self.solve_lower_in_place(b);
        self.solve_upper_in_place(b);
    }

    /// $A^{-1}$ (full symmetric matrix) written into `out` (resized if needed).
    pub fn inverse_into(&mut self, out: &mut DMatrix<f64>) {
        let _simd = SimdStateGuard;
        let n = self.n;
        if out.shape() != (n, n) {
            *out = DMatrix::zeros(n, n);
        }
        let stack = faer::dyn_stack::MemStack::new(&mut self.mem);
        faer::linalg::cholesky::llt::inverse::inverse(
            as_faer_mut(out),
            as_faer(&self.l),
            Par::Seq,
            stack,
        );
        mirror_lower(out);
    }
}

/// Inverse and log-determinant of a symmetric positive definite matrix, in preallocated
/// buffers, with GPmat's jitter escalation (see [`Cholesky`]); the same arithmetic as
/// LAPACK's `potrf` + `potri`, organised so that nearly all of it is matrix products.
///
/// The inverse Cholesky factor is built recursively: for
/// $A = \begin{pmatrix} A_{11} & A_{21}^\top \\ A_{21} & A_{22}\end{pmatrix}$,
///
/// $$L_{11}^{-1} \text{ (recursively)}, \quad L_{21} = A_{21}L_{11}^{-\top}, \quad
///   S = A_{22} - L_{21}L_{21}^\top, \quad L_{22}^{-1} \text{ (recursively, from } S),
///   \quad (L^{-1})_{21} = -L_{22}^{-1}L_{21}L_{11}^{-1},$$
///
/// down to blocks of at most 16 rows (unblocked Cholesky and `dtrti2`); then
/// $A^{-1} = L^{-\top}L^{-1}$ and $\log|A| = 2\sum_i \log L_{ii}$. The flop count is $n^3$,
/// as for `potrf` + `potri`, but at the sizes of a GPLVM (n ≈ 100) the products run at
/// several times the speed of triangular solves. On CPUs with fused multiply–add (AVX-512F
/// or AVX2 with FMA, aarch64) the same three steps (Cholesky, inverse factor,
/// $L^{-\top}L^{-1}$) run instead on 8 × 8 register tiles with fused multiply–adds
/// (`spd_tiles`: 35 against 53 µs at n = 99 on AVX-512), bitwise the same on every such CPU;
/// the recursion agrees with it to rounding. A non-positive pivot fails the attempt exactly as a failed Cholesky does, and
/// the next attempt adds jitter. Matrices above 512 rows (256 without the tile kernel) go
/// through faer's Cholesky and inverse instead. Written by hand: `faer` has the kernels (used here) but no explicit SPD
/// inverse in this form, and its products spend most of their time in setup and packing on
/// blocks this small.
///
/// # References
/// * N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., SIAM 2002,
///   §10 (Cholesky) and §14 (inverting triangular and SPD matrices).
/// * E. Elmroth, F. Gustavson, I. Jonsson, B. Kågström, "Recursive blocked algorithms and
///   hybrid data structures for dense matrix library software", *SIAM Review* 46(1), 2004.
///
/// # Example
/// ```
/// use latent_dmp::linalg::SpdInverseWorkspace;
/// use nalgebra::DMatrix;
/// let a = DMatrix::from_fn(40, 40, |i, j| if i == j { 2.0 } else { 1.0 / (1 + i + j) as f64 });
/// let mut ws = SpdInverseWorkspace::new(40);
/// assert_eq!(ws.invert(&a, 10).unwrap(), 0.0);
/// let id = &a * ws.inverse();
/// assert!((id - DMatrix::identity(40, 40)).abs().max() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct SpdInverseWorkspace {
    n: usize,
    inv: DMatrix<f64>,
    path: SpdPath,
    log_det: f64,
    jitter: f64,
}

/// How [`SpdInverseWorkspace`] inverts, chosen by size and CPU, with its buffers.
#[derive(Debug, Clone)]
enum SpdPath {
    /// 8 × 8 register tiles (`spd_tiles`).
    Tiles(spd_tiles::SpdTiles),
    /// The recursion of faer products, with its scratch for the off-diagonal blocks.
    Recursive(Vec<f64>),
    /// faer's blocked Cholesky and inverse.
    Faer(CholeskyWorkspace),
}

/// Largest block factorised and inverted unblocked by [`SpdInverseWorkspace`].
const SPD_LEAF: usize = 16;

/// Largest matrix [`SpdInverseWorkspace`] inverts by its own recursion; above it the
/// doubled product flops outweigh the savings and faer's Cholesky + inverse are used
/// (measured: 63 vs 77 µs at n = 99, 312 vs 354 µs at n = 200, 3.9 vs 3.2 ms at n = 500).
const SPD_BLOCKED_MAX: usize = 256;

/// Largest matrix [`SpdInverseWorkspace`] inverts on register tiles (where the CPU has
/// them); above it faer's blocked kernels win (measured on an AVX-512 Xeon with jitter-free
/// SPD matrices: tiles 8.7 / 39 / 202 / 394 / 651 µs and 2.9 ms against faer's Cholesky +
/// inverse 24 / 80 / 369 / 632 / 973 µs and 3.3 ms at n = 50 / 99 / 200 / 256 / 300 / 500;
/// 14.5 against 12.6 ms at n = 800; on a Zen 3 EPYC with AVX2, tiles 52 / 277 / 549 / 863 /
/// 1956 / 4131 µs against 87 / 414 / 755 / 1154 / 2372 / 5835 µs at n = 99 / 200 / 256 / 300 /
/// 400 / 512). The bound is the same on every CPU, so that which kernel a size gets, and
/// with it the rounding, does not depend on the machine.
const SPD_TILES_MAX: usize = 512;

impl SpdInverseWorkspace {
    /// Buffers for `n × n` matrices.
    pub fn new(n: usize) -> Self {
        let path = if n <= SPD_TILES_MAX && spd_tiles::available() {
            SpdPath::Tiles(spd_tiles::SpdTiles::new(n))
        } else {
            Self::without_tiles(n)
        };
        Self {
            n,
            inv: DMatrix::zeros(n, n),
            path,
            log_det: 0.0,
            jitter: 0.0,
        }
    }

    /// The path of a CPU without the tile kernel: the recursion of faer products up to
    /// 256 rows, faer's Cholesky and inverse above.
    fn without_tiles(n: usize) -> SpdPath {
        if n > SPD_BLOCKED_MAX {
            SpdPath::Faer(CholeskyWorkspace::new(n))
        } else {
            SpdPath::Recursive(vec![0.0; Self::scratch_len(n)])
        }
    }

    /// Buffers for `n × n` matrices that never use the tile kernel, as on a CPU without it
    /// (tests of both paths on one machine).
    #[cfg(test)]
    pub(crate) fn new_recursive(n: usize) -> Self {
        Self {
            path: Self::without_tiles(n),
            ..Self::new(n)
        }
    }

    fn scratch_len(n: usize) -> usize {
        if n <= SPD_LEAF {
            0
        } else {
            let (n1, n2) = Self::split(n);
            n1 * n2 + Self::scratch_len(n1.max(n2))
        }
    }

    /// Block sizes of one recursion step: the leading block a multiple of 8 rows (aligned
    /// SIMD panels in the products).
    fn split(n: usize) -> (usize, usize) {
        let n1 = ((n / 2).div_ceil(8) * 8).min(n - 1);
        (n1, n - n1)
    }

    /// Matrix size the buffers are made for.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Invert `a` (only its lower triangle is read) with GPmat's jitter escalation, at most
    /// `max_tries` attempts. Returns the jitter added to the diagonal (0 without).
    pub fn invert(&mut self, a: &DMatrix<f64>, max_tries: usize) -> Result<f64, LinalgError> {
        let _simd = SimdStateGuard;
        let n = self.n;
        check_workspace_input("SPD inverse workspace", n, a)?;
        let (inv, path) = (&mut self.inv, &mut self.path);
        let mut log_det = 0.0;
        let jitter = escalate_jitter(a, max_tries, |jitter| {
            let scratch = match path {
                SpdPath::Tiles(t) => {
                    log_det = t.invert(a, jitter, inv)?;
                    return Ok(());
                }
                SpdPath::Faer(chol) => {
                    // Large matrices: faer's blocked Cholesky and inverse (triangular kernels
                    // win once the blocks are big; see `SPD_BLOCKED_MAX`).
                    chol.factor_once(a, jitter)?;
                    log_det = chol.log_det();
                    chol.inverse_into(inv);
                    return Ok(());
                }
                SpdPath::Recursive(scratch) => scratch,
            };
            // Lower triangle (with jitter) in, strict upper triangle zero.
            for j in 0..n {
                let src = &a.as_slice()[j * n + j..(j + 1) * n];
                let col = &mut inv.as_mut_slice()[j * n..(j + 1) * n];
                col[..j].fill(0.0);
                col[j..].copy_from_slice(src);
                col[j] += jitter;
            }
            log_det = chol_inverse_rec(as_faer_mut(inv), scratch, 0)?;
            // A⁻¹ = L⁻ᵀ L⁻¹ (LAPACK `dlauum`), lower triangle, then mirrored.
            lauum_rec(as_faer_mut(inv), scratch);
            mirror_lower(inv);
            Ok(())
        })?;
        self.log_det = log_det;
        self.jitter = jitter;
        Ok(jitter)
    }

    /// $(A + \epsilon I)^{-1}$ of the last successful [`invert`](Self::invert) (full
    /// symmetric matrix).
    pub fn inverse(&self) -> &DMatrix<f64> {
        &self.inv
    }

    /// $\log|A + \epsilon I|$ of the last successful inversion.
    pub fn log_det(&self) -> f64 {
        self.log_det
    }

    /// Jitter of the last successful inversion.
    pub fn jitter(&self) -> f64 {
        self.jitter
    }
}

/// Overwrite the lower triangle of the SPD block `w` with $L^{-1}$, the inverse of its
/// Cholesky factor; returns $\log|w|$, or the (global) index of the first non-positive pivot.
///
/// The strict upper triangle of `w` must be zero and stays zero, so that triangular
/// operands are plain matrices for the products (twice the flops of triangular products,
/// but without the copies those make at these sizes).
///
/// With $L_{21} = A_{21}L_{11}^{-\top}$ and $S = A_{22} - L_{21}L_{21}^\top = L_{22}L_{22}^\top$:
/// $(L^{-1})_{21} = -L_{22}^{-1}L_{21}L_{11}^{-1}$.
fn chol_inverse_rec(
    mut w: MatMut<'_, f64>,
    scratch: &mut [f64],
    offset: usize,
) -> Result<f64, usize> {
    let n = w.nrows();
    if n <= SPD_LEAF {
        return chol_inverse_leaf(w, offset);
    }
    let (n1, n2) = SpdInverseWorkspace::split(n);
    let (p_buf, rest) = scratch.split_at_mut(n1 * n2);
    let (mut a11, _, mut a21, mut a22) = w.rb_mut().split_at_mut(n1, n1);
    let ld1 = chol_inverse_rec(a11.rb_mut(), rest, offset)?;
    let mut p = MatMut::from_column_major_slice_mut(p_buf, n2, n1);
    // P = L21 = A21 L11⁻ᵀ.
    gemm_view(
        p.rb_mut(),
        Accum::Replace,
        a21.rb(),
        a11.rb().transpose(),
        1.0,
    );
    // S = A22 − L21 L21ᵀ (lower triangle).
    syrk_lower_view(a22.rb_mut(), Accum::Add, p.rb(), -1.0);
    let ld2 = chol_inverse_rec(a22.rb_mut(), rest, offset + n1)?;
    // A21 ← L22⁻¹ L21, then P ← −A21 L11⁻¹ and back into A21.
    gemm_view(a21.rb_mut(), Accum::Replace, a22.rb(), p.rb(), 1.0);
    gemm_view(p.rb_mut(), Accum::Replace, a21.rb(), a11.rb(), -1.0);
    a21.copy_from(p.rb());
    Ok(ld1 + ld2)
}

/// $C \leftarrow \alpha A B + [\text{accumulate}]\,C$ on views (faer's product, then
/// [`clear_upper_simd_state`]).
fn gemm_view(dst: MatMut<'_, f64>, acc: Accum, a: MatRef<'_, f64>, b: MatRef<'_, f64>, alpha: f64) {
    faer::linalg::matmul::matmul(dst, acc, a, b, alpha, Par::Seq);
    clear_upper_simd_state();
}

/// $C \leftarrow \alpha\,AA^\top + [\text{accumulate}]\,C$ on the lower triangle of `c`
/// (faer's triangular product, then [`clear_upper_simd_state`]).
fn syrk_lower_view(c: MatMut<'_, f64>, acc: Accum, a: MatRef<'_, f64>, alpha: f64) {
    use faer::linalg::matmul::triangular::{BlockStructure as B, matmul as tri};
    tri(
        c,
        B::TriangularLower,
        acc,
        a,
        B::Rectangular,
        a.transpose(),
        B::Rectangular,
        alpha,
        Par::Seq,
    );
    clear_upper_simd_state();
}

/// Lower triangle of $M^\top M$ for the lower-triangular `m` (zero strict upper triangle), in
/// place (LAPACK `dlauum`, recursively): with $M = \begin{pmatrix}M_{11}&0\\M_{21}&M_{22}
/// \end{pmatrix}$, $(M^\top M)_{11} = M_{11}^\top M_{11} + M_{21}^\top M_{21}$,
/// $(M^\top M)_{21} = M_{22}^\top M_{21}$, $(M^\top M)_{22} = M_{22}^\top M_{22}$.
/// The strict upper triangle stays zero.
fn lauum_rec(mut m: MatMut<'_, f64>, scratch: &mut [f64]) {
    let n = m.nrows();
    if n <= SPD_LEAF {
        lauum_leaf(m);
        return;
    }
    let (n1, n2) = SpdInverseWorkspace::split(n);
    let (p_buf, rest) = scratch.split_at_mut(n1 * n2);
    let (mut m11, _, mut m21, m22) = m.rb_mut().split_at_mut(n1, n1);
    lauum_rec(m11.rb_mut(), rest);
    // M11ᵀM11 += M21ᵀM21 (lower triangle).
    syrk_lower_view(m11.rb_mut(), Accum::Add, m21.rb().transpose(), 1.0);
    let mut p = MatMut::from_column_major_slice_mut(p_buf, n2, n1);
    gemm_view(
        p.rb_mut(),
        Accum::Replace,
        m22.rb().transpose(),
        m21.rb(),
        1.0,
    );
    m21.copy_from(p.rb());
    lauum_rec(m22, rest);
}

/// Leaf of [`chol_inverse_rec`] (at most [`SPD_LEAF`] rows), on a compact copy: Cholesky
/// $A = LL^\top$ (right-looking), then $L^{-1}$ in place (LAPACK `dtrti2`).
fn chol_inverse_leaf(mut w: MatMut<'_, f64>, offset: usize) -> Result<f64, usize> {
    let n = w.nrows();
    let mut buf = [0.0f64; SPD_LEAF * SPD_LEAF];
    let a = &mut buf[..n * n];
    leaf_copy_in(w.rb(), a);
    let log_det = leaf_kernels::chol_trtri(a, n).map_err(|j| offset + j)?;
    leaf_copy_out(a, w.rb_mut());
    Ok(log_det)
}

/// Leaf of [`lauum_rec`], on a compact copy (LAPACK `dlauu2`).
fn lauum_leaf(mut m: MatMut<'_, f64>) {
    let n = m.nrows();
    let mut buf = [0.0f64; SPD_LEAF * SPD_LEAF];
    let a = &mut buf[..n * n];
    leaf_copy_in(m.rb(), a);
    leaf_kernels::lauum(a, n);
    leaf_copy_out(a, m.rb_mut());
}

/// Lower triangle of the column-major view `w` into the compact array `a` (`n × n`).
fn leaf_copy_in(w: MatRef<'_, f64>, a: &mut [f64]) {
    let n = w.nrows();
    if n == 0 {
        return;
    }
    for (j, dst) in a.chunks_exact_mut(n).enumerate() {
        let col = w
            .col(j)
            .try_as_col_major()
            .expect("column-major view")
            .as_slice();
        dst[j..].copy_from_slice(&col[j..]);
    }
}

/// Lower triangle of the compact array `a` back into the view `w`.
fn leaf_copy_out(a: &[f64], mut w: MatMut<'_, f64>) {
    let n = w.nrows();
    if n == 0 {
        return;
    }
    for (j, src) in a.chunks_exact(n).enumerate() {
        let col = w
            .rb_mut()
            .col_mut(j)
            .try_as_col_major_mut()
            .expect("column-major view")
            .as_slice_mut();
        col[j..].copy_from_slice(&src[j..]);
    }
}

/// Unblocked kernels on compact column-major `n × n` arrays (lower triangles), compiled
/// for the baseline target, with AVX2 and with AVX-512F, chosen at run time
/// ([`multiversion!`](crate::simd::multiversion); the same results on every path).
mod leaf_kernels {
    crate::simd::multiversion! {
        /// Cholesky in place then $L^{-1}$ in place; $\log|A|$ or the first failing pivot.
        pub(super) fn chol_trtri(a: &mut [f64], n: usize) -> Result<f64, usize> => chol_trtri_generic
    }

    crate::simd::multiversion! {
        /// Lower triangle of $L^\top L$ in place.
        pub(super) fn lauum(a: &mut [f64], n: usize) => lauum_generic
    }

    #[inline(always)]
    fn chol_trtri_generic(a: &mut [f64], n: usize) -> Result<f64, usize> {
        // log|A| = 2 Σ log L_jj, from running products (one logarithm per leaf unless the
        // product leaves the comfortable range of f64).
        let mut log_det = 0.0;
        let mut prod = 1.0f64;
        for j in 0..n {
            let (left, right) = a.split_at_mut((j + 1) * n);
            let col_j = &mut left[j * n..];
            let d = col_j[j];
            if d.is_nan() || d <= 0.0 {
                return Err(j);
            }
            let ljj = d.sqrt();
            prod *= ljj;
            if !(1e-100..=1e100).contains(&prod) {
                log_det += 2.0 * prod.ln();
                prod = 1.0;
            }
            col_j[j] = ljj;
            let r = 1.0 / ljj;
            for v in &mut col_j[j + 1..] {
                *v *= r;
            }
            let col_j = &col_j[..];
            for (k, col_k) in (j + 1..n).zip(right.chunks_exact_mut(n)) {
                let lkj = col_j[k];
                for (x, l) in col_k[k..].iter_mut().zip(&col_j[k..]) {
                    *x -= l * lkj;
                }
            }
        }
        log_det += 2.0 * prod.ln();
        // L⁻¹ in place, last column first: x = L[j+1.., j] ← −(1/L_jj) L⁻¹[j+1.., j+1..] x.
        for j in (0..n).rev() {
            let (left, right) = a.split_at_mut((j + 1) * n);
            let col_j = &mut left[j * n..];
            let inv_jj = 1.0 / col_j[j];
            col_j[j] = inv_jj;
            for (k, col_k) in (j + 1..n).zip(right.chunks_exact(n)).rev() {
                let t = col_j[k];
                for (x, l) in col_j[k + 1..].iter_mut().zip(&col_k[k + 1..]) {
                    *x += t * l;
                }
                col_j[k] = t * col_k[k];
            }
            for v in &mut col_j[j + 1..] {
                *v *= -inv_jj;
            }
        }
        Ok(log_det)
    }

    #[inline(always)]
    fn lauum_generic(a: &mut [f64], n: usize) {
        // (LᵀL)[i, j] = Σ_{k ≥ i} L[k, i] L[k, j] for i ≥ j, overwriting column j top-down.
        for j in 0..n {
            let (left, right) = a.split_at_mut((j + 1) * n);
            let col_j = &mut left[j * n..];
            // i = j first: it reads only column j.
            col_j[j] = col_j[j..].iter().map(|v| v * v).sum();
            for (i, col_i) in (j + 1..n).zip(right.chunks_exact(n)) {
                col_j[i] = col_i[i..].iter().zip(&col_j[i..]).map(|(x, y)| x * y).sum();
            }
        }
    }
}

/// Copy the strictly lower triangle of a square matrix onto its upper triangle.
pub fn mirror_lower(a: &mut DMatrix<f64>) {
    // In 16 × 16 tiles, so that the strided writes of a tile share their cache lines.
    const B: usize = 16;
    let n = a.nrows();
    let s = a.as_mut_slice();
    for jb in (0..n).step_by(B) {
        let je = (jb + B).min(n);
        for ib in (jb..n).step_by(B) {
            let ie = (ib + B).min(n);
            for j in jb..je {
                for i in ib.max(j + 1)..ie {
                    s[i * n + j] = s[j * n + i];
                }
            }
        }
    }
}

/// $C \leftarrow \alpha A A^\top + [\text{accumulate}]\, C$ on the lower triangle of $C$
/// (the strict upper triangle is left untouched); a symmetric rank-$k$ update.
pub fn syrk_lower_into(c: &mut DMatrix<f64>, accumulate: bool, alpha: f64, a: &DMatrix<f64>) {
    let acc = if accumulate {
        Accum::Add
    } else {
        Accum::Replace
    };
    syrk_lower_view(as_faer_mut(c), acc, as_faer(a), alpha);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_spd(n: usize, seed: u64) -> DMatrix<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let b = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        &b * b.transpose() + DMatrix::identity(n, n) * 0.1
    }

    #[test]
    fn cholesky_residual_and_inverse() {
        for (n, seed) in [(1, 1), (5, 2), (40, 3), (99, 4)] {
            let a = random_spd(n, seed);
            let c = Cholesky::new(&a).unwrap();
            assert_eq!(c.jitter(), 0.0);
            let l = c.l();
            let res = (&l * l.transpose() - &a).abs().max();
            assert!(res < 1e-12 * n as f64 * a.abs().max(), "LLᵀ residual {res}");
            let inv = c.inverse();
            let id = (&a * &inv - DMatrix::identity(n, n)).abs().max();
            assert!(id < 1e-8, "A·A⁻¹ − I = {id}");
            let b = DMatrix::from_fn(n, 3, |i, j| (i + 2 * j) as f64);
            let x = c.solve(&b);
            assert!((&a * &x - &b).abs().max() < 1e-8);
            // log-det against the eigenvalues.
            let (vals, _) = sym_eigen(&a).unwrap();
            let ld: f64 = vals.iter().map(|v| v.ln()).sum();
            assert!((ld - c.log_det()).abs() < 1e-9 * n as f64);
        }
    }

    #[test]
    fn jitter_escalation_matches_gpmat() {
        // Rank-one PSD matrix: plain Cholesky fails, jitter 1e-5·mean(diag) or more succeeds.
        let v = DVector::from_vec(vec![1.0, 2.0, 3.0]);
        let a = &v * v.transpose();
        let c = Cholesky::new(&a).unwrap();
        let mean_diag = 14.0 / 3.0;
        let k = (c.jitter() / (mean_diag * 1e-6)).log10().round();
        assert!((1.0..=9.0).contains(&k));
        assert!((c.jitter() - mean_diag * 1e-6 * 10f64.powf(k)).abs() < 1e-15 * mean_diag * 1e9);
        // Indefinite: fails after the allowed tries with a typed error.
        let bad = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        match Cholesky::new(&bad) {
            Err(LinalgError::NotPositiveDefinite { tries, .. }) => assert_eq!(tries, 10),
            other => panic!("expected NotPositiveDefinite, got {other:?}"),
        }
        let nan = DMatrix::from_row_slice(2, 2, &[1.0, f64::NAN, f64::NAN, 1.0]);
        assert!(matches!(
            Cholesky::new(&nan),
            Err(LinalgError::NonFinite { .. })
        ));
    }

    #[test]
    fn spd_block_inverse_matches_cholesky() {
        for (name, make) in SPD_PATHS {
            for (n, seed) in [
                (1, 21),
                (2, 22),
                (7, 31),
                (8, 32),
                (9, 33),
                (16, 23),
                (17, 24),
                (33, 25),
                (99, 26),
                (104, 34),
                (150, 27),
                (256, 35),
                (257, 36),
                (300, 30),
                (512, 37),
                (513, 38),
            ] {
                let a = random_spd(n, seed);
                let mut ws = make(n);
                assert_eq!(ws.invert(&a, 10).unwrap(), 0.0);
                let c = Cholesky::new(&a).unwrap();
                let inv = ws.inverse();
                let res = (&a * inv - DMatrix::identity(n, n)).abs().max();
                assert!(res < 1e-9, "{name}, n = {n}: A·A⁻¹ − I = {res}");
                assert!(
                    (inv - inv.transpose()).abs().max() == 0.0,
                    "{name}: symmetric output"
                );
                let d = (inv - c.inverse()).abs().max() / c.inverse().abs().max();
                assert!(
                    d < 1e-10,
                    "{name}, n = {n}: differs from the Cholesky inverse by {d}"
                );
                assert!((ws.log_det() - c.log_det()).abs() < 1e-10 * n as f64);
            }
        }
    }

    type MakeWorkspace = fn(usize) -> SpdInverseWorkspace;

    /// The two ways of [`SpdInverseWorkspace`]: the default (the tile kernel where the CPU
    /// has it) and the one of CPUs without it.
    const SPD_PATHS: [(&str, MakeWorkspace); 2] = [
        ("default", SpdInverseWorkspace::new),
        ("recursive", SpdInverseWorkspace::new_recursive),
    ];

    /// The tile kernel and the recursion agree on random SPD matrices of random sizes, from
    /// well-conditioned to κ ≈ 1e10 (eigenvalues spread by a random orthogonal basis), in the
    /// inverse, the log-determinant and the jitter the escalation settles on.
    #[test]
    fn spd_paths_agree_on_random_matrices() {
        let mut rng = ChaCha8Rng::seed_from_u64(41);
        for case in 0..40 {
            let n = rng.random_range(1..=72usize);
            let decades = if case % 2 == 0 { 2.0 } else { 10.0 };
            let (_, q) = sym_eigen(&random_spd(n, 100 + case)).unwrap();
            let lam = DVector::from_fn(n, |i, _| {
                10f64.powf(-decades * i as f64 / (n.max(2) - 1) as f64)
            });
            let a = {
                let m = &q * DMatrix::from_diagonal(&lam) * q.transpose();
                (&m + m.transpose()) * 0.5
            };
            let (mut t, mut r) = (
                SpdInverseWorkspace::new(n),
                SpdInverseWorkspace::new_recursive(n),
            );
            let (jt, jr) = (t.invert(&a, 10).unwrap(), r.invert(&a, 10).unwrap());
            assert_eq!(jt, jr, "n = {n}: jitter");
            let scale = r.inverse().abs().max();
            let d = (t.inverse() - r.inverse()).abs().max() / scale;
            // Both are backward stable: their difference is bounded by κ·ε.
            let bound = 64.0 * f64::EPSILON * 10f64.powf(decades) * n as f64;
            assert!(
                d <= bound,
                "n = {n}, κ = 1e{decades}: inverses differ by {d:e} > {bound:e}"
            );
            // Each pivot's relative error is bounded by κ·ε too, so log|A| differs by at most
            // about n·κ·ε.
            assert!(
                (t.log_det() - r.log_det()).abs() <= bound,
                "n = {n}: log-determinants {} and {}",
                t.log_det(),
                r.log_det()
            );
        }
    }

    #[test]
    fn spd_block_inverse_jitter_and_errors() {
        for (name, make) in SPD_PATHS {
            // Rank one: the plain attempt fails, and the jitter is the one Cholesky needs.
            for n in [3, 40] {
                let v = DVector::from_fn(n, |i, _| 1.0 + i as f64);
                let a = &v * v.transpose();
                let mut ws = make(n);
                let jit = ws.invert(&a, 10).unwrap();
                assert!(jit > 0.0);
                assert_eq!(jit, Cholesky::new(&a).unwrap().jitter());
                let mut aj = a.clone();
                for i in 0..n {
                    aj[(i, i)] += jit;
                }
                // Ill-conditioned (κ ≈ ‖v‖²/jitter): as accurate as the Cholesky inverse.
                let res = (&aj * ws.inverse() - DMatrix::identity(n, n)).abs().max();
                let chol_res = (&aj * Cholesky::new(&aj).unwrap().inverse()
                    - DMatrix::identity(n, n))
                .abs()
                .max();
                assert!(
                    res <= 10.0 * chol_res + 1e-12,
                    "{name}: residual {res} vs Cholesky {chol_res}"
                );
            }
            // Indefinite in the trailing block: a typed error naming a pivot in that block.
            let mut bad = random_spd(30, 28);
            bad[(29, 29)] = -50.0;
            let mut ws = make(30);
            match ws.invert(&bad, 1) {
                Err(LinalgError::NotPositiveDefinite { tries, pivot, .. }) => {
                    assert_eq!(tries, 1);
                    assert!(pivot >= 16, "{name}: pivot {pivot}");
                }
                other => panic!("{name}: expected NotPositiveDefinite, got {other:?}"),
            }
            let mut nan = random_spd(20, 29);
            nan[(7, 3)] = f64::NAN;
            assert_eq!(
                make(20).invert(&nan, 10).err(),
                Some(LinalgError::NonFinite { row: 7, col: 3 })
            );
            for (v, row, col) in [(f64::INFINITY, 12, 5), (f64::NEG_INFINITY, 19, 19)] {
                let mut inf = random_spd(20, 29);
                inf[(row, col)] = v;
                assert_eq!(
                    make(20).invert(&inf, 10).err(),
                    Some(LinalgError::NonFinite { row, col })
                );
            }
            let mut ws0 = make(0);
            assert_eq!(ws0.invert(&DMatrix::zeros(0, 0), 10).unwrap(), 0.0);
            assert_eq!(ws0.log_det(), 0.0);
        }
    }

    #[test]
    fn eigen_residual() {
        let a = random_spd(30, 7);
        let (vals, u) = sym_eigen(&a).unwrap();
        let recon = &u * DMatrix::from_diagonal(&vals) * u.transpose();
        assert!((recon - &a).abs().max() < 1e-10);
        assert!((u.transpose() * &u - DMatrix::identity(30, 30)).abs().max() < 1e-10);
        for i in 1..30 {
            assert!(vals[i] >= vals[i - 1]);
        }
    }

    #[test]
    fn svd_and_products() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let a = DMatrix::from_fn(12, 5, |_, _| rng.random_range(-1.0..1.0));
        let (u, s, v) = thin_svd(&a).unwrap();
        let recon = &u * DMatrix::from_diagonal(&s) * v.transpose();
        assert!((recon - &a).abs().max() < 1e-12);
        let b = DMatrix::from_fn(12, 4, |_, _| rng.random_range(-1.0..1.0));
        let atb = matmul(&a, Op::T, &b, Op::N);
        assert!((atb - a.transpose() * &b).abs().max() < 1e-13);
        let aat = matmul(&a, Op::N, &a, Op::T);
        assert!((aat - &a * a.transpose()).abs().max() < 1e-13);
        let sq = DMatrix::from_fn(5, 5, |i, j| if i == j { 3.0 } else { 0.5 * (i + j) as f64 });
        let rhs = DMatrix::from_fn(5, 2, |i, j| (i * j) as f64 + 1.0);
        let x = solve_general(&sq, &rhs).unwrap();
        assert!((&sq * x - rhs).abs().max() < 1e-12);
    }

    #[test]
    fn workspace_cholesky_matches_plain() {
        for (n, seed) in [(1, 11), (7, 12), (99, 13)] {
            let a = random_spd(n, seed);
            let mut ws = CholeskyWorkspace::new(n);
            assert_eq!(ws.factor(&a, 10).unwrap(), 0.0);
            let c = Cholesky::new(&a).unwrap();
            assert!((ws.log_det() - c.log_det()).abs() < 1e-10 * n as f64);
            let mut inv = DMatrix::zeros(n, n);
            ws.inverse_into(&mut inv);
            assert!((&a * &inv - DMatrix::identity(n, n)).abs().max() < 1e-8);
            let b = DMatrix::from_fn(n, 4, |i, j| (i as f64 - j as f64).sin());
            let mut x = b.clone();
            ws.solve_in_place(&mut x);
            assert!((&a * &x - &b).abs().max() < 1e-8);
            let mut w = b.clone();
            ws.solve_lower_in_place(&mut w);
            let l = c.l();
            assert!((&l * &w - &b).abs().max() < 1e-9);
            let mut c2 = DMatrix::from_element(n, n, 7.0);
            syrk_lower_into(&mut c2, false, 0.5, &b);
            mirror_lower(&mut c2);
            assert!((c2 - (&b * b.transpose()) * 0.5).abs().max() < 1e-12);
        }
        let v = DVector::from_vec(vec![1.0, 2.0, 3.0]);
        let rank1 = &v * v.transpose();
        let mut ws = CholeskyWorkspace::new(3);
        let jit = ws.factor(&rank1, 10).unwrap();
        assert!(jit > 0.0);
        assert_eq!(jit, Cholesky::new(&rank1).unwrap().jitter());
    }
}
