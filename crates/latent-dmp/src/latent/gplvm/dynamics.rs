//! GPDM dynamics on latent differences, as GPmat's `fgplvmAddDynamics(model, 'gp', ...)` with
//! `diff = 1`, `learn = 0` and the sequence end indices.
//!
//! For every sequence with frames $a..b$ the pairs are $x_t \mapsto x_{t+1} - x_t$,
//! $t = a..b-1$ ($N_{\text{dyn}} = N - S$). The dynamics GP has the fixed kernel
//! $k_d(x, x') = \sigma_d^2 e^{-\gamma_d\lVert x - x'\rVert^2/2} + \sigma_{dw}^2\delta$ (the
//! paper: $\gamma_d = 1$, $\sigma_d^2 = 0.01$, $\sigma_{dw}^2 = 10^{-6}$) and a bias $b$ equal
//! to the mean of the initial differences, computed once and frozen (`gpCreate` inside
//! `gpDynamicsCreate`). With $M_d = (X_{\text{out}} - X_{\text{in}}) - \mathbf 1 b^\top$:
//!
//! $$L_{\text{dyn}} = -\tfrac q2\log|K_d| - \tfrac12\operatorname{tr}(K_d^{-1}M_dM_d^\top) -
//!   \tfrac{N_{\text{dyn}} q}{2}\log 2\pi,$$
//!
//! gradient: $\partial L/\partial X_{\text{out}} = -\alpha_d$,
//! $\partial L/\partial X_{\text{in}} = \alpha_d + $ (rbf input gradient through $K_d$ with
//! $\partial L/\partial K_d = \tfrac12(\alpha_d\alpha_d^\top - qK_d^{-1})$),
//! $\alpha_d = K_d^{-1}M_d$. The dynamics term replaces the Gaussian latent prior; no prior is
//! put on the first frame of a sequence.
//!
//! # References
//! * J. M. Wang, D. J. Fleet, A. Hertzmann, "Gaussian process dynamical models for human
//!   motion", *IEEE TPAMI* 30(2), 2008.
//! * GPmat `fgplvm/gpDynamicsCreate.m`, `gpDynamicsLogLikelihood.m`,
//!   `gpDynamicsLatentGradients.m`.

use super::LatentError;
use super::MODEL;
use crate::Sequences;
use crate::gp::{GaussianLikelihood, KernelParams, gradients_lower_acc, train_lower_into};
use crate::latent::error::invalid;
use crate::linalg::LinalgError;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Fixed kernel of the GPDM dynamics (defaults: the paper's inverse width 1, variance 0.01,
/// white noise $10^{-6}$).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GpdmDynamics {
    /// rbf inverse width $\gamma_d$.
    pub inverse_width: f64,
    /// rbf variance $\sigma_d^2$.
    pub variance: f64,
    /// white-noise variance $\sigma_{dw}^2$.
    pub white_variance: f64,
}

impl Default for GpdmDynamics {
    fn default() -> Self {
        Self {
            inverse_width: 1.0,
            variance: 0.01,
            white_variance: 1e-6,
        }
    }
}

impl GpdmDynamics {
    /// Check that the kernel parameters are finite and positive.
    pub fn validate(&self) -> Result<(), LatentError> {
        for (name, v) in [
            ("dynamics inverse_width", self.inverse_width),
            ("dynamics variance", self.variance),
            ("dynamics white_variance", self.white_variance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(MODEL, name, v, "finite and > 0"));
            }
        }
        Ok(())
    }

    /// Input and output row indices of the difference pairs of `seqs`.
    pub fn pairs(seqs: &Sequences) -> (Vec<usize>, Vec<usize>) {
        let mut ind_in = Vec::new();
        let mut ind_out = Vec::new();
        for s in 0..seqs.n_seq() {
            let r = seqs.range(s);
            for t in r.start..r.end - 1 {
                ind_in.push(t);
                ind_out.push(t + 1);
            }
        }
        (ind_in, ind_out)
    }

    /// The frozen bias: mean of the differences $x_{t+1} - x_t$ of `x0`.
    pub fn bias_from(x0: &DMatrix<f64>, seqs: &Sequences) -> Vec<f64> {
        let (ind_in, ind_out) = Self::pairs(seqs);
        let q = x0.ncols();
        let nd = ind_in.len().max(1) as f64;
        (0..q)
            .map(|j| {
                ind_in
                    .iter()
                    .zip(&ind_out)
                    .map(|(&i, &o)| x0[(o, j)] - x0[(i, j)])
                    .sum::<f64>()
                    / nd
            })
            .collect()
    }
}

/// Workspace evaluating $L_{\text{dyn}}$ and its latent gradient.
#[derive(Debug, Clone)]
pub(crate) struct DynamicsTerm {
    pub(crate) kernel: GpdmDynamics,
    pub(crate) bias: Vec<f64>,
    ind_in: Vec<usize>,
    ind_out: Vec<usize>,
    xin: DMatrix<f64>,
    md: DMatrix<f64>,
    r2: DMatrix<f64>,
    e: DMatrix<f64>,
    hbuf: Vec<f64>,
    gxin: DMatrix<f64>,
    gl: GaussianLikelihood,
}

impl DynamicsTerm {
    pub(crate) fn new(
        kernel: GpdmDynamics,
        bias: Vec<f64>,
        seqs: &Sequences,
        q: usize,
        max_tries: usize,
    ) -> Self {
        let (ind_in, ind_out) = GpdmDynamics::pairs(seqs);
        let nd = ind_in.len();
        Self {
            kernel,
            bias,
            ind_in,
            ind_out,
            xin: DMatrix::zeros(nd, q),
            md: DMatrix::zeros(nd, q),
            r2: DMatrix::zeros(nd, nd),
            e: DMatrix::zeros(nd, nd),
            hbuf: vec![0.0; nd],
            gxin: DMatrix::zeros(nd, q),
            gl: GaussianLikelihood::new(nd, q).with_max_tries(max_tries),
        }
    }

    /// $L_{\text{dyn}}(X)$, adding $\partial L_{\text{dyn}}/\partial X$ into `grad` if given.
    pub(crate) fn log_lik_acc(
        &mut self,
        x: &DMatrix<f64>,
        grad: Option<&mut DMatrix<f64>>,
    ) -> Result<f64, LinalgError> {
        let q = x.ncols();
        for j in 0..q {
            for (r, (&i, &o)) in self.ind_in.iter().zip(&self.ind_out).enumerate() {
                self.xin[(r, j)] = x[(i, j)];
                self.md[(r, j)] = x[(o, j)] - x[(i, j)] - self.bias[j];
            }
        }
        let kp = KernelParams {
            inverse_width: self.kernel.inverse_width,
            rbf_variance: self.kernel.variance,
            bias_variance: 0.0,
            white_variance: self.kernel.white_variance,
        };
        train_lower_into(&kp, &self.xin, &mut self.r2, &mut self.e, self.gl.k_mut());
        let want = grad.is_some();
        let ll = self.gl.evaluate(&self.md, want)?;
        if let Some(gx) = grad {
            self.gxin.fill(0.0);
            gradients_lower_acc(
                &kp,
                self.gl.dk(),
                &self.r2,
                &self.e,
                &self.xin,
                &mut self.gxin,
                &mut self.hbuf,
            );
            let alpha = self.gl.alpha();
            for j in 0..q {
                for (r, (&i, &o)) in self.ind_in.iter().zip(&self.ind_out).enumerate() {
                    gx[(o, j)] -= alpha[(r, j)];
                    gx[(i, j)] += alpha[(r, j)] + self.gxin[(r, j)];
                }
            }
        }
        Ok(ll)
    }

    pub(crate) fn jitter(&self) -> f64 {
        self.gl.jitter()
    }
}
