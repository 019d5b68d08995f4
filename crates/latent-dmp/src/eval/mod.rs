//! Error measures of the paper and the statistics behind its tables.
//!
//! **Normalised mean squared error.** For a generated trajectory $\hat Y$ ($T \times D$)
//! and its target $Y$, the per-dimension nMSE is
//! $$ e_d = \frac{1}{T} \sum_{t=1}^{T} \frac{(\hat y_{td} - y_{td})^2}{\operatorname{Var}_d}, $$
//! where $\operatorname{Var}_d$ is the (population) variance of dimension $d$ over **all**
//! training samples of the data set (not over the single target sequence, which would blow up
//! for near-constant joints). Dimensions whose variance is below a tolerance (constant
//! channels such as fingers and clavicles in the CMU punches) are excluded. The paper reports
//! "nMSE ± standard deviation"; we report mean, standard deviation and median over the
//! per-dimension values (pooled over all ordered pairs for modulation errors), since on real
//! punches the distribution is heavy-tailed.
//!
//! * reconstruction error $e_r$: $Y$ against the generative mapping of the training latent
//!   points;
//! * modulation error $e_m^{LS}$: a DMP learned on one latent sequence, modulated to another's
//!   start and goal, against that sequence's latent points (variances of the latent points);
//! * modulation error $e_m^{JS}$: the same generated latent trajectory mapped to joint space,
//!   against the target sequence's data.
//!
//! **One-sided paired t-test** (Fig. 6, last column): for success ratios $a_w$ of a method and
//! $b_w$ of joint space over widths $w$, $d_w = a_w - b_w$,
//! $t = \bar d / (s_d/\sqrt{n})$ and $p = 1 - F_{t,n-1}(t)$ for $H_0: \mathbb{E}(d) \le 0$.
//!
//! # Example
//! ```
//! use latent_dmp::eval::{nmse_per_dim, Summary};
//! use nalgebra::{DMatrix, DVector};
//! let target = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 2.0, 3.0]);
//! let pred = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 2.0, 5.0]);
//! let var = DVector::from_vec(vec![1.0, 2.0]);
//! let e = nmse_per_dim(&pred, &target, &var, None).unwrap();
//! assert_eq!(e, vec![0.0, 1.0]);
//! assert_eq!(Summary::of(&e).unwrap().mean, 0.5);
//! ```
//!
//! # References
//! S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids 2009,
//! §IV-B (error measures) and Fig. 6 (p-values).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Errors of the evaluation layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// Shapes of prediction and target differ.
    #[error("prediction is {pred_rows}x{pred_cols} but target is {target_rows}x{target_cols}")]
    Shape {
        /// Rows of the prediction.
        pred_rows: usize,
        /// Columns of the prediction.
        pred_cols: usize,
        /// Rows of the target.
        target_rows: usize,
        /// Columns of the target.
        target_cols: usize,
    },
    /// Variance vector has the wrong length.
    #[error("variance vector has {found} entries, expected {expected}")]
    VarianceLength {
        /// Expected length.
        expected: usize,
        /// Found length.
        found: usize,
    },
    /// A prediction is NaN or infinite.
    #[error("prediction has a non-finite value at sample {row}, dimension {col}")]
    NonFinite {
        /// Sample.
        row: usize,
        /// Dimension.
        col: usize,
    },
    /// Nothing to summarise.
    #[error("no values to summarise")]
    Empty,
    /// Too few samples for a test.
    #[error("need at least {needed} paired values, got {found}")]
    TooFew {
        /// Needed.
        needed: usize,
        /// Found.
        found: usize,
    },
}

/// Relative tolerance below which a dimension counts as constant: its variance is below
/// `CONSTANT_TOL · max(1, max_d Var_d)`.
pub const CONSTANT_TOL: f64 = 1e-12;

/// Population variance of every column of `y` (one row a sample).
pub fn column_variance(y: &DMatrix<f64>) -> DVector<f64> {
    let n = y.nrows().max(1) as f64;
    DVector::from_fn(y.ncols(), |d, _| {
        let col = y.column(d);
        let mean = col.sum() / n;
        col.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n
    })
}

/// Mask of the non-constant dimensions (`true` = included in normalised errors).
pub fn varying_dims(var: &DVector<f64>) -> Vec<bool> {
    let scale = var.iter().cloned().fold(1.0f64, f64::max);
    var.iter().map(|&v| v > CONSTANT_TOL * scale).collect()
}

/// Normalised mean squared error of `estimate` against `reference` (both `N × d`): the mean
/// over dimensions of MSE / population variance of the reference dimension. Numerically
/// constant dimensions (standard deviation $\le 64\,\epsilon \max_i \lvert y_{ij}\rvert$,
/// i.e. rounding noise) are skipped; if all are, the plain mean squared error is returned.
/// Shapes must agree ([`EvalError::Shape`]), with at least one row ([`EvalError::Empty`])
/// and a finite estimate ([`EvalError::NonFinite`]).
///
/// # Example
/// ```
/// use latent_dmp::eval::{nmse, EvalError};
/// use nalgebra::DMatrix;
/// let y = DMatrix::from_row_slice(4, 1, &[0.0, 1.0, 2.0, 3.0]);
/// let e = y.add_scalar(0.1);
/// assert!((nmse(&y, &e).unwrap() - 0.01 / 1.25).abs() < 1e-12);
/// assert!(matches!(nmse(&y, &DMatrix::zeros(3, 1)), Err(EvalError::Shape { .. })));
/// ```
pub fn nmse(reference: &DMatrix<f64>, estimate: &DMatrix<f64>) -> Result<f64, EvalError> {
    if reference.shape() != estimate.shape() {
        return Err(EvalError::Shape {
            pred_rows: estimate.nrows(),
            pred_cols: estimate.ncols(),
            target_rows: reference.nrows(),
            target_cols: reference.ncols(),
        });
    }
    if reference.nrows() == 0 {
        return Err(EvalError::Empty);
    }
    if let Some((row, col)) = crate::linalg::find_non_finite(estimate) {
        return Err(EvalError::NonFinite { row, col });
    }
    let n = reference.nrows() as f64;
    let (mut acc, mut count, mut plain) = (0.0, 0usize, 0.0);
    for j in 0..reference.ncols() {
        let r = reference.column(j);
        let mean = r.mean();
        let var = r.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
        let mse = r
            .iter()
            .zip(estimate.column(j).iter())
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            / n;
        plain += mse;
        let floor = 64.0 * f64::EPSILON * r.amax();
        if var > floor * floor {
            acc += mse / var;
            count += 1;
        }
    }
    Ok(if count > 0 {
        acc / count as f64
    } else {
        plain / reference.ncols() as f64
    })
}

/// Per-dimension nMSE of `pred` against `target`, normalised by `var`; dimensions with
/// `mask[d] == false` (default: constant dimensions of `var`) are skipped.
pub fn nmse_per_dim(
    pred: &DMatrix<f64>,
    target: &DMatrix<f64>,
    var: &DVector<f64>,
    mask: Option<&[bool]>,
) -> Result<Vec<f64>, EvalError> {
    if pred.shape() != target.shape() {
        return Err(EvalError::Shape {
            pred_rows: pred.nrows(),
            pred_cols: pred.ncols(),
            target_rows: target.nrows(),
            target_cols: target.ncols(),
        });
    }
    if var.len() != target.ncols() {
        return Err(EvalError::VarianceLength {
            expected: target.ncols(),
            found: var.len(),
        });
    }
    if let Some((row, col)) = crate::linalg::find_non_finite(pred) {
        return Err(EvalError::NonFinite { row, col });
    }
    let default_mask;
    let mask = match mask {
        Some(m) => m,
        None => {
            default_mask = varying_dims(var);
            &default_mask
        }
    };
    let t = target.nrows().max(1) as f64;
    Ok((0..target.ncols())
        .filter(|&d| mask.get(d).copied().unwrap_or(true))
        .map(|d| {
            let se: f64 = (0..target.nrows())
                .map(|i| (pred[(i, d)] - target[(i, d)]).powi(2))
                .sum();
            se / t / var[d]
        })
        .collect())
}

/// Mean, standard deviation (ddof 0), median, min, max and count of a set of errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Mean.
    pub mean: f64,
    /// Standard deviation (population).
    pub std: f64,
    /// Median.
    pub median: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Number of values.
    pub n: usize,
}

impl Summary {
    /// Summarise `values` (all must be finite).
    pub fn of(values: &[f64]) -> Result<Self, EvalError> {
        if values.is_empty() {
            return Err(EvalError::Empty);
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let std = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        let mut s = values.to_vec();
        s.sort_by(|a, b| a.total_cmp(b));
        let m = s.len();
        let median = if m % 2 == 1 {
            s[m / 2]
        } else {
            0.5 * (s[m / 2 - 1] + s[m / 2])
        };
        Ok(Self {
            mean,
            std,
            median,
            min: s[0],
            max: s[m - 1],
            n: m,
        })
    }
}

/// p-value of the one-sided paired t-test of $H_0: \mathbb{E}[a - b] \le 0$.
///
/// With zero spread of the differences the statistic is degenerate: the p-value is then 0
/// when the mean difference is positive, and 1 otherwise.
pub fn paired_t_test_greater(a: &[f64], b: &[f64]) -> Result<f64, EvalError> {
    let n = a.len().min(b.len());
    if n < 2 {
        return Err(EvalError::TooFew {
            needed: 2,
            found: n,
        });
    }
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let nf = n as f64;
    let mean = d.iter().sum::<f64>() / nf;
    let var = d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (nf - 1.0);
    let sd = var.sqrt();
    if sd <= 1e-15 * mean.abs().max(1.0) {
        return Ok(if mean > 0.0 { 0.0 } else { 1.0 });
    }
    let t = mean / (sd / nf.sqrt());
    let dist = StudentsT::new(0.0, 1.0, nf - 1.0).expect("n ≥ 2 gives a valid t distribution");
    Ok(1.0 - dist.cdf(t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nmse_matches_direct_formula() {
        let target = DMatrix::from_fn(10, 3, |i, j| (i as f64) * (j as f64 + 1.0));
        let pred = target.map(|v| v + 0.5);
        let var = column_variance(&target);
        let e = nmse_per_dim(&pred, &target, &var, None).unwrap();
        // The first column is i·1: variance of 0..9 is 8.25.
        assert!((var[0] - 8.25).abs() < 1e-12);
        for (d, ed) in e.iter().enumerate() {
            assert!((ed - 0.25 / var[d]).abs() < 1e-12);
        }
    }

    #[test]
    fn constant_dimensions_are_excluded() {
        let mut target = DMatrix::from_fn(5, 2, |i, _| i as f64);
        target.column_mut(1).fill(3.0);
        let var = column_variance(&target);
        assert_eq!(varying_dims(&var), vec![true, false]);
        let e = nmse_per_dim(&target, &target, &var, None).unwrap();
        assert_eq!(e, vec![0.0]);
        let mut bad = target.clone();
        bad[(1, 0)] = f64::NAN;
        assert_eq!(
            nmse_per_dim(&bad, &target, &var, None),
            Err(EvalError::NonFinite { row: 1, col: 0 })
        );
    }

    #[test]
    fn summary_oracle() {
        let s = Summary::of(&[3.0, 1.0, 2.0, 10.0]).unwrap();
        assert_eq!(s.median, 2.5);
        assert_eq!(s.mean, 4.0);
        assert!((s.std - (((1.0f64 + 9.0 + 4.0 + 36.0) / 4.0).sqrt())).abs() < 1e-12);
        assert_eq!((s.min, s.max, s.n), (1.0, 10.0, 4));
        assert_eq!(Summary::of(&[]), Err(EvalError::Empty));
    }

    #[test]
    fn t_test_against_table_values() {
        // d = (1, 2, 3): mean 2, sd 1, t = 2·√3 = 3.4641, df 2 → one-sided p = 0.03709.
        let p = paired_t_test_greater(&[1.0, 2.0, 3.0], &[0.0, 0.0, 0.0]).unwrap();
        assert!((p - 0.037_089).abs() < 1e-5, "p = {p}");
        // Symmetric: the reverse hypothesis has p = 1 − 0.0371.
        let q = paired_t_test_greater(&[0.0, 0.0, 0.0], &[1.0, 2.0, 3.0]).unwrap();
        assert!((p + q - 1.0).abs() < 1e-12);
        assert_eq!(
            paired_t_test_greater(&[0.5, 0.5], &[0.5, 0.5]).unwrap(),
            1.0
        );
        assert_eq!(
            paired_t_test_greater(&[1.0, 1.0], &[0.0, 0.0]).unwrap(),
            0.0
        );
    }
}
