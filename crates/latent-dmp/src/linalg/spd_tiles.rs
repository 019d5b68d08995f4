//! Inverse and log-determinant of a small symmetric positive definite matrix on 8 × 8 tiles.
//!
//! The matrix is padded to a multiple of 8 rows with the identity ($A \oplus I$, whose
//! Cholesky factor, inverse factor and inverse are those of $A$ direct-summed with $I$: the
//! padding changes no entry of the $A$ block and adds unit pivots) and stored as its lower
//! tiles. Three passes, each a sum of tile products $C \mathrel{+}= AB$ or
//! $C \mathrel{+}= AB^\top$ that keeps the $8 \times 8$ accumulator in registers (one AVX-512
//! vector per tile column):
//!
//! 1. left-looking Cholesky $A = LL^\top$:
//!    $C = A_{ij} - \sum_{k<j} L_{ik}L_{jk}^\top$, then $L_{jj} = \operatorname{chol}(C)$
//!    (unblocked) and $X_{jj} = L_{jj}^{-1}$ (forward substitution) for $i = j$, or
//!    $L_{ij} = C\,X_{jj}^\top$ for $i > j$;
//! 2. the inverse factor $X = L^{-1}$ in place, column of tiles by column of tiles:
//!    $X_{ij} = -X_{ii}\sum_{k=j}^{i-1} L_{ik}X_{kj}$;
//! 3. $A^{-1} = X^\top X$: $(A^{-1})_{ij} = \sum_{k \ge i} X_{ki}^\top X_{kj}$ for $i \ge j$,
//!    written with its mirror image into the full output.
//!
//! $n^3$ flops in all (plus the padding), like LAPACK's `potrf` + `potri`, with
//! $\log|A| = 2\sum_i \log L_{ii}$. The multiply–adds are fused (`mul_add`), so the kernel
//! is used only where the CPU has AVX-512F and FMA ([`available`]): one tile accumulator is
//! 8 of the 32 vector registers. Elsewhere the SPD inverse keeps its recursion of faer
//! products (the two agree to rounding). The accumulators are passed by value so that they
//! stay in registers across a loop of tile products; tiles are copied in and out by whole
//! 8-entry columns.
//!
//! # References
//! * N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., SIAM 2002,
//!   §10.1 (Cholesky) and §14.2–14.3 (inverting triangular and SPD matrices).
//! * LAPACK `dpotrf`, `dtrtri`, `dlauum`.

use nalgebra::DMatrix;

/// Tile width (one AVX-512 vector of `f64`).
const B: usize = 8;

/// An 8 × 8 tile, column-major: `t[c][r]` is row `r` of column `c`.
type Tile = [[f64; B]; B];

const ZERO: Tile = [[0.0; B]; B];

/// Buffers of [`SpdTiles::invert`] for one matrix size.
#[derive(Debug, Clone)]
pub(super) struct SpdTiles {
    n: usize,
    t: usize,
    /// Lower tiles, `(i, j)` with `i ≥ j` at `i (i + 1) / 2 + j`: A, then L, then X = L⁻¹.
    tiles: Vec<Tile>,
    /// `X_jj = L_jj⁻¹` of the diagonal tiles.
    diag_inv: Vec<Tile>,
    /// Transposed tiles of X.
    xt: Vec<Tile>,
}

#[inline(always)]
fn at(i: usize, j: usize) -> usize {
    i * (i + 1) / 2 + j
}

/// Whether this CPU runs the tile kernel (x86-64 with AVX-512F and FMA).
pub(super) fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl SpdTiles {
    pub(super) fn new(n: usize) -> Self {
        let t = n.div_ceil(B);
        let m = t * (t + 1) / 2;
        Self {
            n,
            t,
            tiles: vec![ZERO; m],
            diag_inv: vec![ZERO; t],
            xt: vec![ZERO; m],
        }
    }

    /// Invert `a + jitter·I` (only the lower triangle of `a` is read) into `out` (full
    /// symmetric); returns $\log|a + \text{jitter}\,I|$, or the index of the first
    /// non-positive pivot.
    pub(super) fn invert(
        &mut self,
        a: &DMatrix<f64>,
        jitter: f64,
        out: &mut DMatrix<f64>,
    ) -> Result<f64, usize> {
        #[cfg(target_arch = "x86_64")]
        if available() {
            // SAFETY: the CPU supports AVX-512F and FMA (checked just above).
            return unsafe { invert_avx512(self, a, jitter, out) };
        }
        // Correct everywhere, but slow without hardware FMA; not selected there.
        invert_impl(self, a, jitter, out)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
fn invert_avx512(
    s: &mut SpdTiles,
    a: &DMatrix<f64>,
    jitter: f64,
    out: &mut DMatrix<f64>,
) -> Result<f64, usize> {
    invert_impl(s, a, jitter, out)
}

/// `col += a·s`, one fused multiply–add per entry (one vector instruction).
#[inline(always)]
fn fma_col(col: &mut [f64; B], a: &[f64; B], s: f64) {
    for r in 0..B {
        col[r] = a[r].mul_add(s, col[r]);
    }
}

/// $C + \sigma A B^\top$ ($\sigma = \pm 1$), by value so that the accumulator stays in
/// registers across a loop of products.
#[inline(always)]
fn acc_abt(mut c: Tile, a: &Tile, b: &Tile, negate: bool) -> Tile {
    for m in 0..B {
        let am = a[m];
        for (cc, col) in c.iter_mut().enumerate() {
            let bv = if negate { -b[m][cc] } else { b[m][cc] };
            fma_col(col, &am, bv);
        }
    }
    c
}

/// $C + \sigma A B$ ($\sigma = \pm 1$), by value (see [`acc_abt`]).
#[inline(always)]
fn acc_ab(mut c: Tile, a: &Tile, b: &Tile, negate: bool) -> Tile {
    for m in 0..B {
        let am = a[m];
        for (col, bc) in c.iter_mut().zip(b) {
            let bv = if negate { -bc[m] } else { bc[m] };
            fma_col(col, &am, bv);
        }
    }
    c
}

#[inline(always)]
fn transpose(t: &Tile) -> Tile {
    let mut o = ZERO;
    for c in 0..B {
        for r in 0..B {
            o[r][c] = t[c][r];
        }
    }
    o
}

/// Unblocked right-looking Cholesky of the lower triangle of `c` in place (strict upper
/// triangle zeroed), accumulating $\prod L_{jj}$ into `prod` / `log_det`; the first
/// non-positive pivot otherwise.
#[inline(always)]
fn chol_tile(c: &mut Tile, prod: &mut f64, log_det: &mut f64) -> Result<(), usize> {
    for j in 0..B {
        let mut cj = c[j];
        let d = cj[j];
        if d.is_nan() || d <= 0.0 {
            return Err(j);
        }
        let ljj = d.sqrt();
        *prod *= ljj;
        if !(1e-100..=1e100).contains(prod) {
            *log_det += 2.0 * prod.ln();
            *prod = 1.0;
        }
        let r = 1.0 / ljj;
        // Whole columns: rows above the diagonal collect values that no lower entry reads
        // and are zeroed at the end.
        for v in cj.iter_mut() {
            *v *= r;
        }
        cj[j] = ljj;
        c[j] = cj;
        for (k, ck) in c.iter_mut().enumerate().skip(j + 1) {
            fma_col(ck, &cj, -cj[k]);
        }
    }
    for (j, col) in c.iter_mut().enumerate() {
        for (r, v) in col.iter_mut().enumerate() {
            if r < j {
                *v = 0.0;
            }
        }
    }
    Ok(())
}

/// $L^{-1}$ of a lower-triangular tile (zero strict upper triangle) by forward substitution,
/// all columns of the identity at once.
#[inline(always)]
fn trtri_tile(l: &Tile) -> Tile {
    let mut strict = *l;
    let mut inv_diag = [0.0; B];
    for m in 0..B {
        inv_diag[m] = 1.0 / strict[m][m];
        strict[m][m] = 0.0;
    }
    let mut x = ZERO;
    for (c, xc) in x.iter_mut().enumerate() {
        let mut v = [0.0; B];
        v[c] = 1.0;
        for m in 0..B {
            let xm = v[m] * inv_diag[m];
            v[m] = xm;
            fma_col(&mut v, &strict[m], -xm);
        }
        *xc = v;
    }
    x
}

#[inline(always)]
fn invert_impl(
    s: &mut SpdTiles,
    a: &DMatrix<f64>,
    jitter: f64,
    out: &mut DMatrix<f64>,
) -> Result<f64, usize> {
    let (n, t) = (s.n, s.t);
    let src = a.as_slice();
    // A ⊕ I, lower tiles (strict upper triangles of the diagonal tiles zero).
    for i in 0..t {
        let r1 = (n - i * B).min(B);
        for j in 0..=i {
            let tile = &mut s.tiles[at(i, j)];
            for (c, col) in tile.iter_mut().enumerate() {
                let gc = j * B + c;
                if gc >= n {
                    // Only in the last diagonal tile.
                    *col = [0.0; B];
                    col[c] = 1.0;
                    continue;
                }
                let base = gc * n + i * B;
                if r1 == B {
                    let seg: &[f64; B] = src[base..base + B].try_into().expect("8 entries");
                    *col = *seg;
                } else {
                    *col = [0.0; B];
                    col[..r1].copy_from_slice(&src[base..base + r1]);
                }
                if i == j {
                    for (r, v) in col.iter_mut().enumerate() {
                        if r < c {
                            *v = 0.0;
                        }
                    }
                    col[c] += jitter;
                }
            }
        }
    }
    // 1. Left-looking Cholesky, with the inverses of the diagonal tiles.
    let (mut prod, mut log_det) = (1.0f64, 0.0f64);
    for j in 0..t {
        let mut c = s.tiles[at(j, j)];
        for k in 0..j {
            let l = &s.tiles[at(j, k)];
            c = acc_abt(c, l, l, true);
        }
        let d = &mut s.tiles[at(j, j)];
        *d = c;
        chol_tile(d, &mut prod, &mut log_det).map_err(|p| j * B + p)?;
        s.diag_inv[j] = trtri_tile(&s.tiles[at(j, j)]);
        for i in j + 1..t {
            let mut c = s.tiles[at(i, j)];
            for k in 0..j {
                c = acc_abt(c, &s.tiles[at(i, k)], &s.tiles[at(j, k)], true);
            }
            s.tiles[at(i, j)] = acc_abt(ZERO, &c, &s.diag_inv[j], false);
        }
    }
    log_det += 2.0 * prod.ln();
    // 2. X = L⁻¹ in place (X_ij needs L_ik for j ≤ k < i, not yet overwritten, and X_kj).
    for j in 0..t {
        s.tiles[at(j, j)] = s.diag_inv[j];
        for i in j + 1..t {
            let mut acc = ZERO;
            for k in j..i {
                acc = acc_ab(acc, &s.tiles[at(i, k)], &s.tiles[at(k, j)], false);
            }
            s.tiles[at(i, j)] = acc_ab(ZERO, &s.diag_inv[i], &acc, true);
        }
    }
    // 3. A⁻¹ = XᵀX.
    for (xt, x) in s.xt.iter_mut().zip(&s.tiles) {
        *xt = transpose(x);
    }
    let dst = out.as_mut_slice();
    for j in 0..t {
        let c1 = (n - j * B).min(B);
        for i in j..t {
            let r1 = (n - i * B).min(B);
            let mut acc = ZERO;
            for k in i..t {
                acc = acc_ab(acc, &s.xt[at(k, i)], &s.tiles[at(k, j)], false);
            }
            store(dst, n, i * B, j * B, &acc, r1, c1);
            if i != j {
                store(dst, n, j * B, i * B, &transpose(&acc), c1, r1);
            }
        }
    }
    Ok(log_det)
}

/// The leading `rows × cols` block of `tile` into the column-major `n × n` slice at
/// `(row0, col0)`.
#[inline(always)]
fn store(
    dst: &mut [f64],
    n: usize,
    row0: usize,
    col0: usize,
    tile: &Tile,
    rows: usize,
    cols: usize,
) {
    for (c, col) in tile.iter().enumerate().take(cols) {
        let base = (col0 + c) * n + row0;
        if rows == B {
            let seg: &mut [f64; B] = (&mut dst[base..base + B]).try_into().expect("8 entries");
            *seg = *col;
        } else {
            dst[base..base + rows].copy_from_slice(&col[..rows]);
        }
    }
}
