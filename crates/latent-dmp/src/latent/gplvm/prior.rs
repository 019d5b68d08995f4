//! Latent priors: none, GPmat's N(0, I), and the paper's simple sequence prior.
//!
//! * [`LatentPrior::Gaussian`] (GPmat `gaussianPrior`, precision 1):
//!   $\log p(X) = -\tfrac12\sum_{ij}(x_{ij}^2 + \log 2\pi)$, gradient $-X$.
//! * [`LatentPrior::SimpleSequence`] (Bitzer & Vijayakumar 2009, eq. (3)): for every sequence
//!   $s$ (length $T$) and latent dimension $j$, $z_{sj} \sim \mathcal N(\bar z_j, K_T)$ with
//!   $K_T = \mathbf 1\mathbf 1^\top + \sigma^2 I_T$ and a fixed template $\bar Z$
//!   ($T \times q$). With $e = z_{sj} - \bar z_j$, in $O(T)$ (Sherman–Morrison, $K_T$ never
//!   formed):
//!   $$K_T^{-1}e = \frac{1}{\sigma^2}\Big(e - \mathbf 1\frac{\mathbf 1^\top e}{\sigma^2 + T}\Big),
//!   \quad \log|K_T| = T\log\sigma^2 + \log(1 + T/\sigma^2),$$
//!   $$\log p = \sum_{s,j}\Big[-\tfrac T2\log 2\pi - \tfrac12\log|K_T| - \tfrac12 e^\top K_T^{-1}e\Big],
//!   \qquad \nabla_{z_{sj}} \log p = -K_T^{-1}e .$$
//!   Each sequence is a translated copy of the template plus $\mathcal N(0, \sigma^2)$ noise;
//!   the translation has unit prior variance. Every sequence must have the template's length.
//!
//! Templates ([`Template`]): the paper fixes $\bar Z$ "to the mean of the lines
//! initialisation" ([`Template::mean_of`] applied to the lines initialisation reproduces that
//! exactly); [`Template::line`], [`Template::arc`] and [`Template::s_curve`] give the shapes of
//! the paper's Fig. 9(a) in closed form, and any `T × q` matrix can be given as data.
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids
//!   2009, §III-B.1 and §IV-B.2.
//! * GPmat `prior/gaussianPriorLogProb.m`, `prior/gaussianPriorGradient.m`.

use super::GplvmError;
use crate::Sequences;
use crate::gp::LN_2PI;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Prior over the latent points of a GPLVM.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum LatentPrior {
    /// No prior (maximum likelihood).
    None,
    /// Independent $\mathcal N(0, 1)$ on every latent coordinate (GPmat's default).
    #[default]
    Gaussian,
    /// The simple sequence prior (SS-GPLVM).
    SimpleSequence(SimpleSequencePrior),
}

/// Parameters of the simple sequence prior.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimpleSequencePrior {
    /// The fixed template $\bar Z$ ($T \times q$).
    pub template: Template,
    /// Noise variance $\sigma^2$ (the paper: $10^{-3}$).
    pub sigma2: f64,
}

impl SimpleSequencePrior {
    /// The paper's noise variance $\sigma^2 = 10^{-3}$.
    pub const DEFAULT_SIGMA2: f64 = 1e-3;

    /// A prior with the given template and $\sigma^2 = 10^{-3}$.
    ///
    /// ```
    /// use latent_dmp::latent::gplvm::{SimpleSequencePrior, Template};
    /// let p = SimpleSequencePrior::new(Template::line(33, 2).unwrap());
    /// assert_eq!(p.sigma2, 1e-3);
    /// ```
    pub fn new(template: Template) -> Self {
        Self {
            template,
            sigma2: Self::DEFAULT_SIGMA2,
        }
    }

    /// Check $\sigma^2 > 0$, the template's width and every sequence's length.
    pub fn validate(&self, seqs: &Sequences, q: usize) -> Result<(), GplvmError> {
        if !(self.sigma2.is_finite() && self.sigma2 > 0.0) {
            return Err(GplvmError::InvalidParameter {
                name: "sigma2",
                value: self.sigma2,
                expected: "finite and > 0",
            });
        }
        let z = self.template.matrix();
        if z.ncols() != q {
            return Err(GplvmError::Shape {
                what: "template columns (latent dimension)",
                expected: q,
                found: z.ncols(),
            });
        }
        for (s, &len) in seqs.lengths().iter().enumerate() {
            if len != z.nrows() {
                return Err(GplvmError::TemplateLength {
                    sequence: s,
                    length: len,
                    template: z.nrows(),
                });
            }
        }
        Ok(())
    }

    /// $\log p(X)$ of stacked latent points `x` (sequences of the template's length, in
    /// order), adding $\nabla \log p$ into `grad`.
    pub fn log_prob_acc(&self, x: &DMatrix<f64>, grad: &mut DMatrix<f64>) -> f64 {
        let z = self.template.matrix();
        let t = z.nrows();
        let q = x.ncols();
        let s2 = self.sigma2;
        let tf = t as f64;
        let logdet = tf * s2.ln() + (tf / s2).ln_1p();
        let n_seq = x.nrows() / t.max(1);
        let mut ll = 0.0;
        for s in 0..n_seq {
            let off = s * t;
            for j in 0..q {
                let mut sum_e = 0.0;
                for i in 0..t {
                    sum_e += x[(off + i, j)] - z[(i, j)];
                }
                let shift = sum_e / (s2 + tf);
                let mut quad = 0.0;
                for i in 0..t {
                    let e = x[(off + i, j)] - z[(i, j)];
                    let kie = (e - shift) / s2;
                    quad += e * kie;
                    grad[(off + i, j)] -= kie;
                }
                ll += -0.5 * quad - 0.5 * (tf * LN_2PI + logdet);
            }
        }
        ll
    }
}

impl LatentPrior {
    /// $\log p(X)$, adding $\nabla\log p$ into `grad`.
    pub fn log_prob_acc(&self, x: &DMatrix<f64>, grad: &mut DMatrix<f64>) -> f64 {
        match self {
            LatentPrior::None => 0.0,
            LatentPrior::Gaussian => gaussian_log_prob_acc(x, grad),
            LatentPrior::SimpleSequence(p) => p.log_prob_acc(x, grad),
        }
    }
}

/// $\log \mathcal N(X; 0, I) = -\tfrac12\sum(x^2 + \log 2\pi)$, adding $-X$ into `grad`.
pub fn gaussian_log_prob_acc(x: &DMatrix<f64>, grad: &mut DMatrix<f64>) -> f64 {
    let mut s = 0.0;
    for (g, v) in grad.iter_mut().zip(x.iter()) {
        s += v * v;
        *g -= v;
    }
    -0.5 * s - 0.5 * x.len() as f64 * LN_2PI
}

/// A fixed template sequence $\bar Z$ ($T \times q$) for the simple sequence prior.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Template(DMatrix<f64>);

/// Centred ramp over `t` frames scaled to unit sample variance ($T - 1$ normalisation).
fn unit_ramp(t: usize) -> Vec<f64> {
    let tf = t as f64;
    let u: Vec<f64> = (0..t).map(|i| i as f64 / (tf - 1.0) - 0.5).collect();
    let var = u.iter().map(|v| v * v).sum::<f64>() / (tf - 1.0);
    let sd = var.sqrt();
    u.into_iter().map(|v| v / sd).collect()
}

impl Template {
    fn check(t: usize, q: usize) -> Result<(), GplvmError> {
        if t < 2 {
            return Err(GplvmError::InvalidParameter {
                name: "template length",
                value: t as f64,
                expected: ">= 2",
            });
        }
        if q == 0 {
            return Err(GplvmError::InvalidParameter {
                name: "latent dimension",
                value: 0.0,
                expected: ">= 1",
            });
        }
        Ok(())
    }

    /// A template given as data (`T × q`, finite, $T \ge 2$).
    pub fn from_matrix(z: DMatrix<f64>) -> Result<Self, GplvmError> {
        Self::check(z.nrows(), z.ncols())?;
        if let Some((row, col)) = crate::linalg::find_non_finite(&z) {
            return Err(GplvmError::NonFinite {
                what: "template",
                row,
                col,
            });
        }
        Ok(Self(z))
    }

    /// A straight line along latent dimension 1 with uniform time parametrisation: frame $i$
    /// at $z_{i1} = (i/(T-1) - \tfrac12)/s$ with $s$ the sample standard deviation of
    /// $i/(T-1)$ (unit variance, zero mean), all other coordinates 0. This is the mean over
    /// sequences of a parallel-lines initialisation that puts every sequence on such a line
    /// and offsets the sequences symmetrically along dimension 2.
    ///
    /// ```
    /// use latent_dmp::latent::gplvm::Template;
    /// let z = Template::line(5, 2).unwrap();
    /// assert_eq!(z.matrix().shape(), (5, 2));
    /// assert!(z.matrix().column(0).sum().abs() < 1e-12);
    /// assert!(z.matrix().column(1).iter().all(|v| *v == 0.0));
    /// ```
    pub fn line(t: usize, q: usize) -> Result<Self, GplvmError> {
        Self::check(t, q)?;
        let r = unit_ramp(t);
        Ok(Self(DMatrix::from_fn(t, q, |i, j| {
            if j == 0 { r[i] } else { 0.0 }
        })))
    }

    /// A circular arc of curvature `curvature` (1/radius, sign = side of the bulge) with the
    /// same arc length and uniform speed as [`Template::line`]; its chord lies on dimension 1,
    /// the bulge along dimension 2 (dropped for $q = 1$). Curvature 0 is the line.
    ///
    /// ```
    /// use latent_dmp::latent::gplvm::Template;
    /// let a = Template::arc(33, 2, 0.5).unwrap();
    /// let m = a.matrix();
    /// // ends on the chord, middle point bulges out
    /// assert!(m[(0, 1)].abs() < 1e-12 && m[(32, 1)].abs() < 1e-12 && m[(16, 1)] > 0.1);
    /// ```
    pub fn arc(t: usize, q: usize, curvature: f64) -> Result<Self, GplvmError> {
        Self::check(t, q)?;
        if !curvature.is_finite() {
            return Err(GplvmError::InvalidParameter {
                name: "curvature",
                value: curvature,
                expected: "finite",
            });
        }
        let r = unit_ramp(t);
        if curvature == 0.0 {
            return Self::line(t, q);
        }
        let half = r[t - 1];
        let radius = 1.0 / curvature;
        let phi_max = half * curvature;
        Ok(Self(DMatrix::from_fn(t, q, |i, j| {
            let phi = r[i] * curvature; // arc length r[i] from the middle
            match j {
                0 => radius * phi.sin(),
                1 => radius * (phi.cos() - phi_max.cos()),
                _ => 0.0,
            }
        })))
    }

    /// An S-curve: dimension 1 as [`Template::line`], dimension 2
    /// $A \sin(\pi z_{i1}/z_{T1})$ (one full sine period over the movement).
    pub fn s_curve(t: usize, q: usize, amplitude: f64) -> Result<Self, GplvmError> {
        Self::check(t, q)?;
        if !amplitude.is_finite() {
            return Err(GplvmError::InvalidParameter {
                name: "amplitude",
                value: amplitude,
                expected: "finite",
            });
        }
        let r = unit_ramp(t);
        let half = r[t - 1];
        Ok(Self(DMatrix::from_fn(t, q, |i, j| match j {
            0 => r[i],
            1 => amplitude * (std::f64::consts::PI * r[i] / half).sin(),
            _ => 0.0,
        })))
    }

    /// The mean over sequences of initial latent points `x0` (stacked like `seqs`, all
    /// sequences of equal length): $\bar z_i = \frac1S\sum_s z_{s,i}$ — the paper's choice
    /// when `x0` is the lines initialisation.
    pub fn mean_of(x0: &DMatrix<f64>, seqs: &Sequences) -> Result<Self, GplvmError> {
        if x0.nrows() != seqs.n_points() {
            return Err(GplvmError::Shape {
                what: "initial latent points (rows)",
                expected: seqs.n_points(),
                found: x0.nrows(),
            });
        }
        let t = seqs.lengths()[0];
        for (s, &len) in seqs.lengths().iter().enumerate() {
            if len != t {
                return Err(GplvmError::TemplateLength {
                    sequence: s,
                    length: len,
                    template: t,
                });
            }
        }
        let n_seq = seqs.n_seq() as f64;
        let mut z = DMatrix::zeros(t, x0.ncols());
        for s in 0..seqs.n_seq() {
            let off = seqs.offset(s);
            for j in 0..x0.ncols() {
                for i in 0..t {
                    z[(i, j)] += x0[(off + i, j)] / n_seq;
                }
            }
        }
        Self::from_matrix(z)
    }

    /// The template matrix ($T \times q$).
    pub fn matrix(&self) -> &DMatrix<f64> {
        &self.0
    }

    /// Template length $T$.
    pub fn len(&self) -> usize {
        self.0.nrows()
    }

    /// Whether the template has no frames (never true for a constructed template).
    pub fn is_empty(&self) -> bool {
        self.0.nrows() == 0
    }
}
