//! Normalised radial basis functions in phase.
//!
//! $\Psi_i(\xi) = \exp(-h_i (\xi - c_i)^2)$ and the regressors of the forcing term
//! $f(\xi) = \sum_i \varphi_i(\xi) w_i$ with
//! $\varphi_i(\xi) = \xi\, \Psi_i(\xi) / \sum_k \Psi_k(\xi)$.
//!
//! Centres are equally spaced in normalised time: $c_i = \exp(-\alpha_\xi u_i)$,
//! $u_i = i/(n-1)$, $i = 0, \dots, n-1$ ($c_0 = 1$ for $n = 1$). Widths follow from the
//! neighbouring centre: $h_i = -4 \ln\rho / (c_{i+1} - c_i)^2$, so that $\Psi_i$ has fallen
//! to $\rho$ half-way to the next centre; the last basis function uses the previous gap
//! (for $n = 1$ the gap is the whole phase range $1 - e^{-\alpha_\xi}$).
//!
//! The normalisation is evaluated with the smallest exponent factored out
//! ($\Psi_i \propto \exp(-h_i(\xi-c_i)^2 + m)$, $m = \min_k h_k (\xi - c_k)^2$), so the
//! denominator never underflows, whatever $\xi$. Terms with $h_i(\xi-c_i)^2 - m > 36$ (relative
//! size below $\epsilon/2$, so they cannot change the normalising sum) are set to zero
//! without evaluating the exponential.
//!
//! # References
//! * A. J. Ijspeert, J. Nakanishi, H. Hoffmann, P. Pastor, S. Schaal, "Dynamical movement
//!   primitives: learning attractor models for motor behaviors", Neural Computation 25, 2013.

use serde::{Deserialize, Serialize};

use super::DmpParams;

/// Exponent beyond which $\Psi_i / \max_k \Psi_k = e^{-36} < \epsilon/2$ is set to 0.
const NEGLIGIBLE: f64 = 36.0;

/// Centres and widths of the basis functions.
///
/// # Example
/// ```
/// use latent_dmp::dmp::{Basis, DmpParams};
/// let b = Basis::new(&DmpParams::default());
/// let mut phi = vec![0.0; b.len()];
/// b.regressors(0.5, &mut phi);
/// // The regressors sum to the phase (the Ψ are normalised).
/// assert!((phi.iter().sum::<f64>() - 0.5).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Basis {
    centres: Vec<f64>,
    widths: Vec<f64>,
}

impl Basis {
    /// Basis of `params` (assumed validated).
    pub fn new(params: &DmpParams) -> Self {
        let n = params.n_basis.max(1);
        let a = params.alpha_xi;
        let centres: Vec<f64> = (0..n)
            .map(|i| {
                if n == 1 {
                    1.0
                } else {
                    (-a * i as f64 / (n - 1) as f64).exp()
                }
            })
            .collect();
        let k = -4.0 * params.width_overlap.ln();
        let widths = (0..n)
            .map(|i| {
                let gap = if n == 1 {
                    1.0 - (-a).exp()
                } else if i + 1 < n {
                    centres[i] - centres[i + 1]
                } else {
                    centres[i - 1] - centres[i]
                };
                k / (gap * gap)
            })
            .collect();
        Self { centres, widths }
    }

    /// Number of basis functions.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Whether there are no basis functions (never for a validated basis).
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Centres $c_i$.
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }

    /// Widths $h_i$.
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }

    /// Write $\varphi_i(\xi) = \xi \Psi_i(\xi)/\sum_k \Psi_k(\xi)$ into `out` (length `len()`).
    #[inline]
    pub fn regressors(&self, xi: f64, out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.len());
        let mut m = f64::INFINITY;
        for ((o, &c), &h) in out.iter_mut().zip(&self.centres).zip(&self.widths) {
            let e = h * (xi - c) * (xi - c);
            *o = e;
            m = m.min(e);
        }
        let mut sum = 0.0;
        for o in out.iter_mut() {
            let e = *o - m;
            // exp(-36) < ε/2: such a term cannot change the sum (whose largest term is 1).
            *o = if e > NEGLIGIBLE { 0.0 } else { (-e).exp() };
            sum += *o;
        }
        // sum >= 1 (the minimum term is exp(0)).
        let scale = xi / sum;
        for o in out.iter_mut() {
            *o *= scale;
        }
    }

    /// Forcing term $f(\xi) = \sum_i \varphi_i(\xi) w_i$ for one weight vector.
    pub fn forcing(&self, xi: f64, weights: &[f64]) -> f64 {
        let mut phi = vec![0.0; self.len()];
        self.regressors(xi, &mut phi);
        phi.iter().zip(weights).map(|(p, w)| p * w).sum()
    }
}
