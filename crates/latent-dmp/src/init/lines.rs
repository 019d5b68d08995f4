//! Parallel lines: the paper's ad-hoc initialisation for discrete movements (footnote 3).
//!
//! Sequence $s = 0, \dots, S-1$ with $T_s$ samples becomes a straight line along latent
//! dimension 1, all sequences with the same time parametrisation, offset along dimension 2
//! in demonstration order. Before standardisation, sample $i = 0, \dots, T_s - 1$ of sequence
//! $s$ is placed at
//!
//! $$ \tilde x_{1} = t_i, \qquad \tilde x_{2} = s, \qquad \tilde x_{j} = 0 \ (j \ge 3), $$
//!
//! with $t_i = i / (T_s - 1) \in [0, 1]$ ([`LineTime::Normalised`], the default: every
//! sequence, whatever its length, runs from 0 to 1) or $t_i = i$ ([`LineTime::Index`]:
//! longer sequences give longer lines). Every column is then standardised (zero mean, unit
//! sample variance, [`super::standardise`]); since the columns are standardised
//! independently, the spacing of the lines is immaterial and the result is a function of the
//! lengths $T_s$ alone. Dimensions $j \ge 3$ (and dimension 2 when $S = 1$) are constant and
//! stay exactly 0 — the lines span a plane; a model that needs them must move off it.
//! For $q = 1$ only the time coordinate is kept (all sequences overlap).
//!
//! # Example
//! ```
//! use latent_dmp::init::{lines, LinesParams};
//! use latent_dmp::Sequences;
//! use nalgebra::DMatrix;
//! let seqs = Sequences::from_stacked(DMatrix::zeros(7, 2), vec![3, 4]).unwrap();
//! let x = lines(&seqs, 2, &LinesParams::default()).unwrap();
//! // Both sequences start at the same time coordinate and end at the same one.
//! assert!((x[(0, 0)] - x[(3, 0)]).abs() < 1e-15);
//! assert!((x[(2, 0)] - x[(6, 0)]).abs() < 1e-15);
//! // Sequence 0 lies below sequence 1 on dimension 2.
//! assert!(x[(0, 1)] < 0.0 && x[(3, 1)] > 0.0);
//! ```
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, Humanoids 2009, §IV and footnote 3 ("an ad-hoc
//!   initialisation motivated by the fact that we are handling discrete movements"); the
//!   SS-GPLVM templates $\bar Z$ are "the mean of the lines initialisation".

use super::{Init, InitError, standardise};
use crate::Sequences;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Time coordinate of sample $i$ of a sequence of length $T_s$.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum LineTime {
    /// $t_i = i / (T_s - 1)$: every line spans the same interval (default).
    #[default]
    Normalised,
    /// $t_i = i$: lines as long as their sequences.
    Index,
}

/// Parameters of the parallel-lines initialisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct LinesParams {
    /// Time parametrisation along dimension 1. Default [`LineTime::Normalised`].
    pub time: LineTime,
}

/// Parallel-lines latent points, $N \times q$, for the sequences of `seqs`.
///
/// Errors: $q = 0$.
pub fn lines(seqs: &Sequences, q: usize, params: &LinesParams) -> Result<DMatrix<f64>, InitError> {
    let n = seqs.n_points();
    if q == 0 {
        return Err(InitError::LatentDimension {
            method: Init::Lines,
            q,
            n,
            d: seqs.dim(),
            max: usize::MAX,
        });
    }
    let mut x = DMatrix::zeros(n, q);
    for s in 0..seqs.n_seq() {
        let r = seqs.range(s);
        let t_len = r.len();
        for (i, row) in r.enumerate() {
            x[(row, 0)] = match params.time {
                LineTime::Normalised => i as f64 / (t_len - 1) as f64,
                LineTime::Index => i as f64,
            };
            if q >= 2 {
                x[(row, 1)] = s as f64;
            }
        }
    }
    standardise(&mut x);
    Ok(x)
}
