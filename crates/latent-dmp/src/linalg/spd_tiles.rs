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
//! is used only where the CPU has hardware FMA ([`available`]): AVX-512F (one tile
//! accumulator is 8 of the 32 vector registers), AVX2 (16 of 16) or aarch64. Fused
//! multiply–adds are exactly rounded and every entry sees the same ones in the same order
//! whatever the vector width, so the result is bitwise the same on all of them; the fits,
//! whose 500-iteration paths amplify rounding, then give the same numbers on any FMA
//! machine. Without FMA the SPD inverse keeps its recursion of faer products (the two
//! agree to rounding only). The accumulators are passed by value so that they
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

/// Whether this CPU runs the tile kernel: it needs hardware fused multiply–add (x86-64 with
/// FMA and AVX-512F or AVX2; every aarch64 CPU).
pub(super) fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("fma")
            && (std::arch::is_x86_feature_detected!("avx512f")
                || std::arch::is_x86_feature_detected!("avx2"))
    }
    #[cfg(target_arch = "aarch64")]
    {
        true
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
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
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the CPU supports AVX-512F and FMA (checked just above).
                return unsafe { invert_avx512(self, a, jitter, out) };
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the CPU supports AVX2 and FMA (checked just above).
                return unsafe { invert_avx2(self, a, jitter, out) };
            }
        }
        if cfg!(target_arch = "aarch64") {
            // FMA in the base instruction set; 32 two-lane registers, so 4-column
            // accumulators (16 of them) as on AVX2.
            invert_impl::<4>(self, a, jitter, out)
        } else {
            // The same arithmetic everywhere (each `mul_add` is exactly rounded), but slow
            // without hardware FMA; not selected there.
            invert_impl::<B>(self, a, jitter, out)
        }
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
    invert_impl::<B>(s, a, jitter, out)
}

/// The same kernel with two 4-lane vectors per tile column and accumulators of 4 tile
/// columns (8 of the 16 vector registers): every entry goes through the same fused
/// multiply–adds in the same order as on AVX-512, so the results are bitwise those of the
/// AVX-512 path.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn invert_avx2(
    s: &mut SpdTiles,
    a: &DMatrix<f64>,
    jitter: f64,
    out: &mut DMatrix<f64>,
) -> Result<f64, usize> {
    invert_impl::<4>(s, a, jitter, out)
}

/// `col += a·s`, one fused multiply–add per entry (one vector instruction).
#[inline(always)]
fn fma_col(col: &mut [f64; B], a: &[f64; B], s: f64) {
    for r in 0..B {
        col[r] = a[r].mul_add(s, col[r]);
    }
}

/// Columns `c0 .. c0 + H` of $C + \sigma A B^\top$ ($\sigma = \pm 1$), with `c` those
/// columns of $C$; by value so that the accumulator stays in registers across a loop of
/// products. Every entry gets the same fused multiply–adds in the same order whatever `H`.
#[inline(always)]
fn acc_abt_part<const H: usize>(
    mut c: [[f64; B]; H],
    c0: usize,
    a: &Tile,
    b: &Tile,
    negate: bool,
) -> [[f64; B]; H] {
    for m in 0..B {
        let am = a[m];
        for (cc, col) in c.iter_mut().enumerate() {
            let bv = b[m][c0 + cc];
            fma_col(col, &am, if negate { -bv } else { bv });
        }
    }
    c
}

/// Columns `c0 .. c0 + H` of $C + \sigma A B$ (see [`acc_abt_part`]).
#[inline(always)]
fn acc_ab_part<const H: usize>(
    mut c: [[f64; B]; H],
    c0: usize,
    a: &Tile,
    b: &Tile,
    negate: bool,
) -> [[f64; B]; H] {
    for m in 0..B {
        let am = a[m];
        for (cc, col) in c.iter_mut().enumerate() {
            let bv = b[c0 + cc][m];
            fma_col(col, &am, if negate { -bv } else { bv });
        }
    }
    c
}

/// $C + \sigma A B^\top$ on a whole tile.
#[inline(always)]
fn acc_abt(c: Tile, a: &Tile, b: &Tile, negate: bool) -> Tile {
    acc_abt_part::<B>(c, 0, a, b, negate)
}

/// $C + \sigma A B$ on a whole tile.
#[inline(always)]
fn acc_ab(c: Tile, a: &Tile, b: &Tile, negate: bool) -> Tile {
    acc_ab_part::<B>(c, 0, a, b, negate)
}

/// `f` over the tile `c` in chunks of `H` columns: `f(columns h .. h + H, h)` returns them
/// updated. A loop of products inside `f` then keeps an `8 × H` accumulator in registers
/// (`H = 8` with 32 vector registers, `H = 4` with 16); since each column of a product
/// depends only on its own column of the accumulator, the result is the same for every `H`.
#[inline(always)]
fn by_chunks<const H: usize>(
    c: &mut Tile,
    mut f: impl FnMut([[f64; B]; H], usize) -> [[f64; B]; H],
) {
    for h in (0..B).step_by(H) {
        let mut part = [[0.0; B]; H];
        part.copy_from_slice(&c[h..h + H]);
        let part = f(part, h);
        c[h..h + H].copy_from_slice(&part);
    }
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

/// The kernel, with accumulators of `H` tile columns (`H` divides 8; see [`by_chunks`]).
#[inline(always)]
fn invert_impl<const H: usize>(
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
        by_chunks::<H>(&mut c, |mut p, h| {
            for k in 0..j {
                let l = &s.tiles[at(j, k)];
                p = acc_abt_part(p, h, l, l, true);
            }
            p
        });
        let d = &mut s.tiles[at(j, j)];
        *d = c;
        chol_tile(d, &mut prod, &mut log_det).map_err(|p| j * B + p)?;
        s.diag_inv[j] = trtri_tile(&s.tiles[at(j, j)]);
        for i in j + 1..t {
            let mut c = s.tiles[at(i, j)];
            by_chunks::<H>(&mut c, |mut p, h| {
                for k in 0..j {
                    p = acc_abt_part(p, h, &s.tiles[at(i, k)], &s.tiles[at(j, k)], true);
                }
                p
            });
            s.tiles[at(i, j)] = acc_abt(ZERO, &c, &s.diag_inv[j], false);
        }
    }
    log_det += 2.0 * prod.ln();
    // 2. X = L⁻¹ in place (X_ij needs L_ik for j ≤ k < i, not yet overwritten, and X_kj).
    for j in 0..t {
        s.tiles[at(j, j)] = s.diag_inv[j];
        for i in j + 1..t {
            let mut acc = ZERO;
            by_chunks::<H>(&mut acc, |mut p, h| {
                for k in j..i {
                    p = acc_ab_part(p, h, &s.tiles[at(i, k)], &s.tiles[at(k, j)], false);
                }
                p
            });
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
            by_chunks::<H>(&mut acc, |mut p, h| {
                for k in i..t {
                    p = acc_ab_part(p, h, &s.xt[at(k, i)], &s.tiles[at(k, j)], false);
                }
                p
            });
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The kernel this CPU dispatches to (AVX-512 or AVX2 with FMA) and the portable build
    /// of the same source (each `mul_add` a call to the exactly rounded libm `fma`), with
    /// whole-tile and 4-column accumulators, give bitwise the same inverse and
    /// log-determinant, also when a pivot fails: the property that makes the fits' results
    /// the same on every FMA machine.
    #[test]
    fn dispatched_and_portable_kernels_agree_bitwise() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let mut sizes: Vec<usize> = (0..24).map(|_| rng.random_range(1..=130)).collect();
        sizes.extend([8, 99, 512]);
        for (case, &n) in sizes.iter().enumerate() {
            let m = DMatrix::from_fn(n, n + 3, |_, _| rng.random_range(-1.0..1.0));
            let mut a = &m * m.transpose() / n as f64;
            if case % 5 == 4 {
                // indefinite: both must fail at the same pivot
                a[(n / 2, n / 2)] = -1.0;
            }
            let jitter = if case % 3 == 0 { 1e-6 } else { 0.0 };
            let (mut fast, mut portable) = (SpdTiles::new(n), SpdTiles::new(n));
            let (mut out_f, mut out_p) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
            let rf = fast.invert(&a, jitter, &mut out_f);
            let rp = invert_impl::<B>(&mut portable, &a, jitter, &mut out_p);
            // the 4-column accumulators of the AVX2 path, in the portable build
            let mut half = SpdTiles::new(n);
            let mut out_h = DMatrix::zeros(n, n);
            let rh = invert_impl::<4>(&mut half, &a, jitter, &mut out_h);
            assert_eq!(
                rh.map(f64::to_bits),
                rp.map(f64::to_bits),
                "n = {n}: 4-column chunks"
            );
            if rh.is_ok() {
                assert!(
                    out_h
                        .iter()
                        .zip(out_p.iter())
                        .all(|(x, y)| x.to_bits() == y.to_bits()),
                    "n = {n}: 4-column chunks change the inverse"
                );
            }
            match (rf, rp) {
                (Ok(lf), Ok(lp)) => {
                    assert_eq!(lf.to_bits(), lp.to_bits(), "n = {n}: log-determinant");
                    let same = out_f
                        .iter()
                        .zip(out_p.iter())
                        .all(|(x, y)| x.to_bits() == y.to_bits());
                    assert!(same, "n = {n}: inverses differ");
                }
                (Err(pf), Err(pp)) => assert_eq!(pf, pp, "n = {n}: failing pivot"),
                (f, p) => panic!("n = {n}: {f:?} vs {p:?}"),
            }
        }
    }
}
