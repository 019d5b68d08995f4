//! Demonstrations as stacked sequences: the common input of every latent model.
//!
//! $S$ sequences of poses (one row a pose, one column a degree of freedom) are stacked
//! row-wise into one $N \times D$ matrix $Y$, $N = \sum_s T_s$, with the lengths $T_s$ kept
//! beside it. Sequence $s$ occupies rows `offset(s) .. offset(s) + T_s`.
//!
//! # Example
//! ```
//! use latent_dmp::Sequences;
//! use nalgebra::DMatrix;
//! let a = DMatrix::from_fn(4, 3, |i, j| (i + j) as f64);
//! let b = DMatrix::from_fn(5, 3, |i, j| (i * j) as f64);
//! let seqs = Sequences::new(&[a, b]).unwrap();
//! assert_eq!(seqs.n_points(), 9);
//! assert_eq!(seqs.range(1), 4..9);
//! assert_eq!(seqs.equal_length(), None);
//! ```

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// Errors building a [`Sequences`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SequenceError {
    /// No sequence was given.
    #[error("no demonstration given")]
    Empty,
    /// A sequence has another number of columns than the first.
    #[error("demonstration {index} has {found} columns, expected {expected} like the first")]
    DimensionMismatch {
        /// Index of the offending sequence.
        index: usize,
        /// Columns of the first sequence.
        expected: usize,
        /// Columns found.
        found: usize,
    },
    /// A sequence is too short to define a movement.
    #[error("demonstration {index} has {len} samples; at least 2 are needed")]
    TooShort {
        /// Index of the offending sequence.
        index: usize,
        /// Its length.
        len: usize,
    },
    /// NaN or infinity in the data.
    #[error("demonstration {index} has a non-finite value at sample {row}, column {col}")]
    NonFinite {
        /// Sequence index.
        index: usize,
        /// Sample (row) within the sequence.
        row: usize,
        /// Column.
        col: usize,
    },
    /// Stacked matrix and lengths disagree.
    #[error("sequence lengths sum to {sum} but the data has {rows} rows")]
    LengthMismatch {
        /// Sum of the lengths.
        sum: usize,
        /// Rows of the data.
        rows: usize,
    },
}

/// $S$ demonstrated sequences stacked into one $N \times D$ matrix.
///
/// Decoding (serde) checks the same as [`Sequences::from_stacked`]: a file cannot declare
/// lengths its data do not have.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "StoredSequences")]
pub struct Sequences {
    y: DMatrix<f64>,
    lengths: Vec<usize>,
}

/// The serialised fields of [`Sequences`], checked by [`Sequences::from_stacked`].
#[derive(Deserialize)]
struct StoredSequences {
    y: DMatrix<f64>,
    lengths: Vec<usize>,
}

impl TryFrom<StoredSequences> for Sequences {
    type Error = SequenceError;
    fn try_from(s: StoredSequences) -> Result<Self, SequenceError> {
        Sequences::from_stacked(s.y, s.lengths)
    }
}

impl Sequences {
    /// Stack sequences (each `T_s × D`). All must share `D`, have ≥ 2 samples and be finite.
    pub fn new(seqs: &[DMatrix<f64>]) -> Result<Self, SequenceError> {
        let first = seqs.first().ok_or(SequenceError::Empty)?;
        let d = first.ncols();
        for (index, s) in seqs.iter().enumerate() {
            if s.ncols() != d {
                return Err(SequenceError::DimensionMismatch {
                    index,
                    expected: d,
                    found: s.ncols(),
                });
            }
        }
        let n: usize = seqs.iter().map(|s| s.nrows()).sum();
        let mut y = DMatrix::zeros(n, d);
        let mut row = 0;
        for s in seqs {
            y.rows_mut(row, s.nrows()).copy_from(s);
            row += s.nrows();
        }
        Self::from_stacked(y, seqs.iter().map(|s| s.nrows()).collect())
    }

    /// Wrap an already stacked matrix with the lengths of its sequences.
    pub fn from_stacked(y: DMatrix<f64>, lengths: Vec<usize>) -> Result<Self, SequenceError> {
        if lengths.is_empty() {
            return Err(SequenceError::Empty);
        }
        let sum = lengths
            .iter()
            .try_fold(0usize, |a, &l| a.checked_add(l))
            .unwrap_or(usize::MAX);
        if sum != y.nrows() {
            return Err(SequenceError::LengthMismatch {
                sum,
                rows: y.nrows(),
            });
        }
        let out = Self { y, lengths };
        for s in 0..out.n_seq() {
            let len = out.lengths[s];
            if len < 2 {
                return Err(SequenceError::TooShort { index: s, len });
            }
            let r = out.range(s);
            for (i, row) in r.clone().enumerate() {
                for col in 0..out.y.ncols() {
                    if !out.y[(row, col)].is_finite() {
                        return Err(SequenceError::NonFinite {
                            index: s,
                            row: i,
                            col,
                        });
                    }
                }
            }
        }
        Ok(out)
    }

    /// The stacked data, `N × D`.
    pub fn y(&self) -> &DMatrix<f64> {
        &self.y
    }

    /// Lengths $T_s$.
    pub fn lengths(&self) -> &[usize] {
        &self.lengths
    }

    /// Number of sequences $S$.
    pub fn n_seq(&self) -> usize {
        self.lengths.len()
    }

    /// Total number of samples $N$.
    pub fn n_points(&self) -> usize {
        self.y.nrows()
    }

    /// Data dimension $D$.
    pub fn dim(&self) -> usize {
        self.y.ncols()
    }

    /// First row of sequence `s`.
    pub fn offset(&self, s: usize) -> usize {
        self.lengths[..s].iter().sum()
    }

    /// Rows of sequence `s`.
    pub fn range(&self, s: usize) -> Range<usize> {
        let o = self.offset(s);
        o..o + self.lengths[s]
    }

    /// Copy of sequence `s` (`T_s × D`).
    pub fn sequence(&self, s: usize) -> DMatrix<f64> {
        let r = self.range(s);
        self.y.rows(r.start, r.len()).into_owned()
    }

    /// Rows of `m` (stacked like this data set) that belong to sequence `s`.
    pub fn split_rows(&self, m: &DMatrix<f64>, s: usize) -> DMatrix<f64> {
        let r = self.range(s);
        m.rows(r.start, r.len()).into_owned()
    }

    /// The common length if all sequences have the same number of samples.
    pub fn equal_length(&self) -> Option<usize> {
        let t = self.lengths[0];
        self.lengths.iter().all(|&l| l == t).then_some(t)
    }

    /// GPmat's `seq` convention: 1-based cumulative end indices of the sequences.
    pub fn cumulative_ends(&self) -> Vec<usize> {
        self.lengths
            .iter()
            .scan(0, |acc, &l| {
                *acc += l;
                Some(*acc)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stacking_and_errors() {
        let a = DMatrix::from_element(3, 2, 1.0);
        let b = DMatrix::from_element(3, 2, 2.0);
        let s = Sequences::new(&[a.clone(), b.clone()]).unwrap();
        assert_eq!(s.cumulative_ends(), vec![3, 6]);
        assert_eq!(s.equal_length(), Some(3));
        assert_eq!(s.sequence(1), b);
        let c = DMatrix::from_element(3, 1, 0.0);
        assert!(matches!(
            Sequences::new(&[a.clone(), c]),
            Err(SequenceError::DimensionMismatch { index: 1, .. })
        ));
        let mut bad = a.clone();
        bad[(2, 1)] = f64::NAN;
        assert_eq!(
            Sequences::new(&[a, bad]),
            Err(SequenceError::NonFinite {
                index: 1,
                row: 2,
                col: 1
            })
        );
        assert_eq!(Sequences::new(&[]), Err(SequenceError::Empty));
    }
}
