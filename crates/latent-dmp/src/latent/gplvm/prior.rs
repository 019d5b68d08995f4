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
//! * [`TaskAlignment`] (beyond the paper; an option of the simple sequence prior): the
//!   translations of the sequences are tied to their task values $h_s$ (one per sequence,
//!   standardised to $\tilde h_s = (h_s - \bar h)/\operatorname{sd}(h)$, population sd; all
//!   equal gives $\tilde h = 0$). For latent dimension $j$, sequence $s$ is
//!   $z_{sj} = \bar z_j + c_{sj}\mathbf 1 + \varepsilon_{sj}$ with
//!   $\varepsilon_{sj} \sim \mathcal N(0, \sigma^2 I_T)$ and a translation on a line in the
//!   task value, $c_{sj} = a_j + B_j\tilde h_s + \delta_{sj}$, $a_j \sim \mathcal N(0, 1)$,
//!   $B_j \sim \mathcal N(0, \beta^2)$, $\delta_{sj} \sim \mathcal N(0, \sigma_b^2)$. Offset
//!   $a$ and slope $B$ are **integrated out** like the paper's translation: the translations
//!   $c_j = (c_{1j}, \dots, c_{Sj})$ are jointly $\mathcal N(0, C)$ with
//!   $C = \mathbf 1\mathbf 1^\top + \beta^2\tilde h\tilde h^\top + \sigma_b^2 I_S$ and the
//!   stacked column $e_j = z_{\cdot j} - \bar z_j$ (length $ST$) is
//!   $\mathcal N(0, C \otimes \mathbf 1\mathbf 1^\top + \sigma^2 I_{ST})$. Split into the
//!   normalised sequence sums $u_s = \mathbf 1^\top e_{sj}/\sqrt T$ (covariance
//!   $M = TC + \sigma^2 I_S$, $S \times S$) and the rest (covariance $\sigma^2 I$):
//!   $$\log p_j = -\tfrac12\Big[\frac{\|e_j\|^2 - \|u\|^2}{\sigma^2} + u^\top M^{-1}u\Big] -
//!   \tfrac12\big[S(T-1)\log\sigma^2 + \log|M| + ST\log 2\pi\big],$$
//!   $$\frac{\partial\log p_j}{\partial e_{sj,i}} = -\frac{e_{sj,i}}{\sigma^2} +
//!   \frac{u_s}{\sigma^2\sqrt T} - \frac{(M^{-1}u)_s}{\sqrt T},$$
//!   one $S \times S$ Cholesky factor per evaluation. With $C = I_S$ this is exactly the
//!   paper's prior above. Why integrate $a, B$ out rather than set them by least squares at
//!   each evaluation (the profile likelihood): the result is a proper density with a smooth,
//!   exact gradient, and with the 6–8 training sequences of the benchmark two free
//!   parameters per latent dimension fitted to as many translations would absorb most of
//!   their spread; a small $\sigma_b^2$ (default $10^{-2}$, against the unit variance of
//!   the paper's translation) puts the sequences on a line in latent space, ordered by task
//!   value, while the GP likelihood decides its direction and length. On the ground-truth
//!   benchmark it did not beat the paper's prior on both sets (numbers in
//!   [`crate::experiments::ground_truth`]), so the paper's prior stays the default.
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

use super::LatentError;
use super::MODEL;
use crate::Sequences;
use crate::gp::LN_2PI;
use crate::latent::error::invalid;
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
    /// Translations tied to the sequences' task values ([`TaskAlignment`]); `None` (the
    /// paper's prior, what model files without the field hold) leaves each translation free
    /// with unit variance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<TaskAlignment>,
}

/// The task-aligned translation of the simple sequence prior (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskAlignment {
    /// One task value per sequence, in the order of the sequences.
    pub values: Vec<f64>,
    /// Variance $\sigma_b^2$ of a translation about the line.
    pub translation_variance: f64,
    /// Prior variance $\beta^2$ of the line's slope per unit standardised task value.
    pub slope_variance: f64,
}

impl TaskAlignment {
    /// Default $\sigma_b^2$.
    pub const DEFAULT_TRANSLATION_VARIANCE: f64 = 1e-2;
    /// Default $\beta^2$.
    pub const DEFAULT_SLOPE_VARIANCE: f64 = 1.0;

    /// Task values `values` with the default variances.
    pub fn new(values: Vec<f64>) -> Self {
        Self {
            values,
            translation_variance: Self::DEFAULT_TRANSLATION_VARIANCE,
            slope_variance: Self::DEFAULT_SLOPE_VARIANCE,
        }
    }

    /// The standardised task values $\tilde h$ (zero when all values are equal).
    pub fn standardised(&self) -> Vec<f64> {
        let n = self.values.len().max(1) as f64;
        let mean = self.values.iter().sum::<f64>() / n;
        let var = self.values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        let sd = var.sqrt();
        self.values
            .iter()
            .map(|v| if sd > 0.0 { (v - mean) / sd } else { 0.0 })
            .collect()
    }

    /// The translations' covariance $C$ ($S \times S$).
    pub fn translation_covariance(&self) -> DMatrix<f64> {
        let h = self.standardised();
        let s = h.len();
        DMatrix::from_fn(s, s, |a, b| {
            1.0 + self.slope_variance * h[a] * h[b]
                + if a == b {
                    self.translation_variance
                } else {
                    0.0
                }
        })
    }

    fn validate(&self, n_seq: usize) -> Result<(), LatentError> {
        if self.values.len() != n_seq {
            return Err(LatentError::Shape {
                model: MODEL,
                what: "task values of the sequence prior (one per sequence)",
                found_rows: self.values.len(),
                found_cols: 1,
                expected: format!("{n_seq}x1"),
            });
        }
        if let Some(&v) = self.values.iter().find(|v| !v.is_finite()) {
            return Err(invalid(MODEL, "task value", v, "finite"));
        }
        for (name, v) in [
            ("translation_variance", self.translation_variance),
            ("slope_variance", self.slope_variance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(MODEL, name, v, "finite and >= 0"));
            }
        }
        if self.translation_variance == 0.0 {
            return Err(invalid(MODEL, "translation_variance", 0.0, "> 0"));
        }
        Ok(())
    }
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
            task: None,
        }
    }

    /// The prior with its translations tied to the task values `values` (one per
    /// sequence, default variances; see [`TaskAlignment`]).
    pub fn task_aligned(mut self, values: Vec<f64>) -> Self {
        self.task = Some(TaskAlignment::new(values));
        self
    }

    /// Check $\sigma^2 > 0$, the template's width and every sequence's length.
    pub fn validate(&self, seqs: &Sequences, q: usize) -> Result<(), LatentError> {
        if !(self.sigma2.is_finite() && self.sigma2 > 0.0) {
            return Err(invalid(MODEL, "sigma2", self.sigma2, "finite and > 0"));
        }
        let z = self.template.matrix();
        if z.ncols() != q {
            return Err(LatentError::Shape {
                model: MODEL,
                what: "template",
                found_rows: z.nrows(),
                found_cols: z.ncols(),
                expected: format!("any x {q} (the latent dimension)"),
            });
        }
        for (s, &len) in seqs.lengths().iter().enumerate() {
            if len != z.nrows() {
                return Err(LatentError::TemplateLength {
                    sequence: s,
                    length: len,
                    template: z.nrows(),
                });
            }
        }
        if let Some(a) = &self.task {
            a.validate(seqs.n_seq())?;
        }
        Ok(())
    }

    /// $\log p(X)$ of stacked latent points `x` (sequences of the template's length, in
    /// order), adding $\nabla \log p$ into `grad`.
    pub fn log_prob_acc(&self, x: &DMatrix<f64>, grad: &mut DMatrix<f64>) -> f64 {
        if let Some(a) = &self.task {
            return self.task_log_prob_acc(a, x, grad);
        }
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

impl SimpleSequencePrior {
    /// The task-aligned density (see the [module docs](self)); sequences beyond the task
    /// values' count are not expected (validated before a fit).
    fn task_log_prob_acc(
        &self,
        a: &TaskAlignment,
        x: &DMatrix<f64>,
        grad: &mut DMatrix<f64>,
    ) -> f64 {
        let z = self.template.matrix();
        let t = z.nrows();
        let q = x.ncols();
        let s2 = self.sigma2;
        let tf = t as f64;
        let rt = tf.sqrt();
        let n_seq = (x.nrows() / t.max(1)).min(a.values.len());
        let c = a.translation_covariance();
        let c = c.view((0, 0), (n_seq, n_seq));
        let m = c * tf + DMatrix::identity(n_seq, n_seq) * s2;
        let Some(chol) = m.cholesky() else {
            return f64::NEG_INFINITY;
        };
        let logdet_m = 2.0
            * chol
                .l_dirty()
                .diagonal()
                .iter()
                .map(|d| d.ln())
                .sum::<f64>();
        let sf = n_seq as f64;
        let mut ll = 0.0;
        for j in 0..q {
            let mut u = nalgebra::DVector::zeros(n_seq);
            let mut ee = 0.0;
            for s in 0..n_seq {
                let off = s * t;
                let mut sum = 0.0;
                for i in 0..t {
                    let e = x[(off + i, j)] - z[(i, j)];
                    sum += e;
                    ee += e * e;
                }
                u[s] = sum / rt;
            }
            let w = chol.solve(&u);
            let uu = u.dot(&u);
            ll += -0.5 * ((ee - uu) / s2 + u.dot(&w))
                - 0.5 * (sf * (tf - 1.0) * s2.ln() + logdet_m + sf * tf * LN_2PI);
            for s in 0..n_seq {
                let off = s * t;
                let shift = u[s] / (s2 * rt) - w[s] / rt;
                for i in 0..t {
                    let e = x[(off + i, j)] - z[(i, j)];
                    grad[(off + i, j)] += -e / s2 + shift;
                }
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
    fn check(t: usize, q: usize) -> Result<(), LatentError> {
        if t < 2 {
            return Err(invalid(MODEL, "template length", t, ">= 2"));
        }
        if q == 0 {
            return Err(invalid(MODEL, "latent dimension", 0, ">= 1"));
        }
        Ok(())
    }

    /// A template given as data (`T × q`, finite, $T \ge 2$).
    pub fn from_matrix(z: DMatrix<f64>) -> Result<Self, LatentError> {
        Self::check(z.nrows(), z.ncols())?;
        if let Some((row, col)) = crate::linalg::find_non_finite(&z) {
            return Err(LatentError::NonFinite {
                model: MODEL,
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
    pub fn line(t: usize, q: usize) -> Result<Self, LatentError> {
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
    pub fn arc(t: usize, q: usize, curvature: f64) -> Result<Self, LatentError> {
        Self::check(t, q)?;
        if !curvature.is_finite() {
            return Err(invalid(MODEL, "curvature", curvature, "finite"));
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
    pub fn s_curve(t: usize, q: usize, amplitude: f64) -> Result<Self, LatentError> {
        Self::check(t, q)?;
        if !amplitude.is_finite() {
            return Err(invalid(MODEL, "amplitude", amplitude, "finite"));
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
    pub fn mean_of(x0: &DMatrix<f64>, seqs: &Sequences) -> Result<Self, LatentError> {
        if x0.nrows() != seqs.n_points() {
            return Err(LatentError::Shape {
                model: MODEL,
                what: "initial latent points",
                found_rows: x0.nrows(),
                found_cols: x0.ncols(),
                expected: format!("{} x any", seqs.n_points()),
            });
        }
        let t = seqs.lengths()[0];
        for (s, &len) in seqs.lengths().iter().enumerate() {
            if len != t {
                return Err(LatentError::TemplateLength {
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
