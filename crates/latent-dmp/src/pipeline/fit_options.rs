//! Fit settings by name: the one place where a front end (the command line, the Python
//! package, a configuration file) turns option values given as text into the typed
//! [`FitSpec`], the DMP's [`DmpParams`] and the demonstrations' [`Registration`].
//!
//! Every name is parsed by the type's own [`FromStr`](std::str::FromStr), so the accepted
//! spellings and the messages are the same everywhere; the numeric settings are copied as
//! they are and checked by the fit itself ([`FitSpec::check`]), once.

use super::PipelineError;
use super::registration::Registration;
use crate::dmp::{DmpParams, Formulation};
use crate::init::Init;
use crate::latent::Method;
use crate::latent::fit::{FitSpec, SequencePrior, TemplateKind};

/// The fit settings a front end offers, names as text, every field with the front ends'
/// default ([`FitOptions::default`]: `ss-gplvm` from `lines`, $q = 2$, 500 iterations,
/// $\sigma^2 = 10^{-3}$, the `line` template, the paper's `translation` prior, no sparse
/// approximation, the DMP's default derivatives and basis, Table I, no registration,
/// seed 0).
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions<'a> {
    /// Latent model ([`Method`]'s names: `joint`, `pca`, `gtm`, `ukr`, `gplvm`,
    /// `gplvm-back`, `gpdm`, `ss-gplvm`).
    pub method: &'a str,
    /// Initialisation ([`Init`]'s names: `lines`, `random`, `pca`, `isomap`, `lle`, `le`).
    pub init: &'a str,
    /// Latent dimension $q$.
    pub latent_dim: usize,
    /// Optimiser iteration limit of the fit ([`FitSpec::max_iterations`]).
    pub max_iterations: usize,
    /// $\sigma^2$ of the simple sequence prior.
    pub sigma2: f64,
    /// Template of the simple sequence prior ([`TemplateKind`]'s names).
    pub template: &'a str,
    /// Sequence prior of the SS-GPLVM ([`SequencePrior`]'s names).
    pub sequence_prior: &'a str,
    /// Inducing points of the sparse approximation (`None`: the full GP).
    pub inducing: Option<usize>,
    /// Derivative estimator of the DMP's learning (`None`: the default).
    pub derivatives: Option<&'a str>,
    /// Basis functions of the DMP's forcing term (`None`: the default).
    pub basis: Option<usize>,
    /// Transformation system of the DMP ([`Formulation`]'s names).
    pub formulation: &'a str,
    /// Registration in time before the fit ([`Registration`]'s names).
    pub register: &'a str,
    /// Seed of every random choice.
    pub seed: u64,
}

impl Default for FitOptions<'_> {
    fn default() -> Self {
        let spec = FitSpec::default();
        Self {
            method: "ss-gplvm",
            init: "lines",
            latent_dim: spec.latent_dim,
            max_iterations: spec.max_iterations,
            sigma2: spec.sigma2,
            template: "line",
            sequence_prior: "translation",
            inducing: None,
            derivatives: None,
            basis: None,
            formulation: "table-i",
            register: "none",
            seed: 0,
        }
    }
}

/// The typed settings of a fit: what [`FitOptions::resolve`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct FitPlan {
    /// The latent model's spec.
    pub spec: FitSpec,
    /// The DMP's parameters.
    pub dmp: DmpParams,
    /// The registration of the demonstrations before the fit.
    pub registration: Registration,
}

/// A name `value` of option `option` that its type does not know.
fn unknown(option: &'static str) -> impl Fn(String) -> PipelineError {
    move |message| PipelineError::UnknownName { option, message }
}

impl FitOptions<'_> {
    /// Parse every name; [`PipelineError::UnknownName`] names the option and lists the
    /// accepted values.
    ///
    /// # Errors
    /// A name its type does not know.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::pipeline::fit_options::FitOptions;
    /// use latent_dmp::pipeline::PipelineError;
    /// use latent_dmp::latent::Method;
    /// let plan = FitOptions { method: "gpdm", max_iterations: 50, ..FitOptions::default() }
    ///     .resolve()
    ///     .unwrap();
    /// assert_eq!((plan.spec.method, plan.spec.max_iterations), (Method::Gpdm, 50));
    /// let bad = FitOptions { init: "spiral", ..FitOptions::default() }.resolve();
    /// assert!(matches!(bad, Err(PipelineError::UnknownName { option: "init", .. })));
    /// ```
    pub fn resolve(&self) -> Result<FitPlan, PipelineError> {
        let method: Method = self.method.parse().map_err(unknown("method"))?;
        let init: Init = self.init.parse().map_err(unknown("init"))?;
        let template: TemplateKind = self.template.parse().map_err(unknown("template"))?;
        let sequence_prior: SequencePrior = self
            .sequence_prior
            .parse()
            .map_err(unknown("sequence_prior"))?;
        let mut dmp = DmpParams::default();
        if let Some(d) = self.derivatives {
            dmp.derivatives = d.parse().map_err(unknown("derivatives"))?;
        }
        if let Some(n) = self.basis {
            dmp.n_basis = n;
        }
        dmp.formulation = self
            .formulation
            .parse::<Formulation>()
            .map_err(unknown("formulation"))?;
        let registration: Registration = self.register.parse().map_err(unknown("register"))?;
        let spec = FitSpec {
            method,
            init,
            latent_dim: self.latent_dim,
            max_iterations: self.max_iterations,
            sigma2: self.sigma2,
            template,
            seed: self.seed,
            inducing_points: self.inducing,
            sequence_prior,
            ..FitSpec::default()
        };
        Ok(FitPlan {
            spec,
            dmp,
            registration,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_library_defaults() {
        let plan = FitOptions::default().resolve().unwrap();
        assert_eq!(plan.spec, FitSpec::default());
        assert_eq!(plan.dmp, DmpParams::default());
        assert_eq!(plan.registration, Registration::default());
    }

    #[test]
    fn every_name_is_checked_and_named() {
        let cases: [(&'static str, FitOptions<'_>); 7] = [
            (
                "method",
                FitOptions {
                    method: "x",
                    ..FitOptions::default()
                },
            ),
            (
                "init",
                FitOptions {
                    init: "x",
                    ..FitOptions::default()
                },
            ),
            (
                "template",
                FitOptions {
                    template: "x",
                    ..FitOptions::default()
                },
            ),
            (
                "sequence_prior",
                FitOptions {
                    sequence_prior: "x",
                    ..FitOptions::default()
                },
            ),
            (
                "derivatives",
                FitOptions {
                    derivatives: Some("x"),
                    ..FitOptions::default()
                },
            ),
            (
                "formulation",
                FitOptions {
                    formulation: "x",
                    ..FitOptions::default()
                },
            ),
            (
                "register",
                FitOptions {
                    register: "x",
                    ..FitOptions::default()
                },
            ),
        ];
        for (name, o) in cases {
            match o.resolve() {
                Err(PipelineError::UnknownName { option, message }) => {
                    assert_eq!(option, name);
                    assert!(message.contains('x'), "{name}: {message}");
                }
                other => panic!("{name}: {other:?}"),
            }
        }
    }
}
