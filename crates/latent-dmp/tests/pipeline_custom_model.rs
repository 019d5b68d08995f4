//! A latent model defined outside the library runs through the whole pipeline — fit,
//! generate, evaluate — by implementing `LatentModel` alone: the pipeline uses nothing but
//! the trait.

use latent_dmp::Sequences;
use latent_dmp::latent::{
    LatentError, LatentModel, MapWorkspace, ProjectionOptions, check_latent_points, check_poses,
};
use latent_dmp::pipeline::{
    Body, DemoMeta, Demonstrations, EvaluateOptions, LatentDmpModel, ModelMeta, Request, evaluate,
};
use nalgebra::{DMatrix, DVector};

/// A one-dimensional linear latent space: $y = \bar y + z\,u$ with $u$ the unit direction of
/// largest spread of the training poses (by power iteration), $z = (y - \bar y)\cdot u$.
#[derive(Debug)]
struct Line {
    mean: DVector<f64>,
    direction: DVector<f64>,
    latent: DMatrix<f64>,
}

impl Line {
    fn fit(seqs: &Sequences) -> Self {
        let y = seqs.y();
        let mean = DVector::from_fn(y.ncols(), |j, _| y.column(j).mean());
        let mut centred = y.clone();
        for j in 0..y.ncols() {
            centred.column_mut(j).add_scalar_mut(-mean[j]);
        }
        let cov = centred.transpose() * &centred;
        let mut u = DVector::from_element(y.ncols(), 1.0).normalize();
        for _ in 0..200 {
            u = (&cov * &u).normalize();
        }
        let latent = &centred * &u;
        Self {
            mean,
            direction: u,
            latent: DMatrix::from_column_slice(y.nrows(), 1, latent.as_slice()),
        }
    }
}

impl LatentModel for Line {
    fn name(&self) -> &'static str {
        "line"
    }
    fn latent_dim(&self) -> usize {
        1
    }
    fn data_dim(&self) -> usize {
        self.mean.len()
    }
    fn latent_points(&self) -> &DMatrix<f64> {
        &self.latent
    }
    fn map_into(
        &self,
        z: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
        _work: &mut MapWorkspace,
    ) -> Result<(), LatentError> {
        check_latent_points(self, z)?;
        if out.shape() != (z.nrows(), self.data_dim()) {
            *out = DMatrix::zeros(z.nrows(), self.data_dim());
        }
        for i in 0..z.nrows() {
            for j in 0..self.data_dim() {
                out[(i, j)] = self.mean[j] + z[(i, 0)] * self.direction[j];
            }
        }
        Ok(())
    }
    fn project(
        &self,
        y: &DMatrix<f64>,
        _opts: &ProjectionOptions,
    ) -> Result<DMatrix<f64>, LatentError> {
        check_poses(self, y)?;
        Ok(DMatrix::from_fn(y.nrows(), 1, |i, _| {
            (0..self.data_dim())
                .map(|j| (y[(i, j)] - self.mean[j]) * self.direction[j])
                .sum()
        }))
    }
    fn projection_kind(&self) -> &'static str {
        "line-projection"
    }
}

/// `n` demonstrations of a 3-D movement along one line in pose space, of growing amplitude.
fn demos(n: usize, amplitudes: &[f64]) -> Sequences {
    let t = 15;
    let ds: Vec<DMatrix<f64>> = amplitudes
        .iter()
        .take(n)
        .map(|a| {
            DMatrix::from_fn(t, 3, |i, j| {
                let u = i as f64 / (t - 1) as f64;
                let s = a * (3.0 * u * u - 2.0 * u * u * u);
                [0.2, -0.1, 0.4][j] + s * [1.0, 2.0, -0.5][j]
            })
        })
        .collect();
    Sequences::new(&ds).unwrap()
}

#[test]
fn a_custom_latent_model_runs_through_fit_generate_and_evaluate() {
    let seqs = demos(3, &[1.0, 1.5, 2.0]);
    let model = LatentDmpModel::from_latent(
        Line::fit(&seqs),
        &seqs,
        ModelMeta::for_trajectories(&seqs, 30.0),
    )
    .unwrap();
    assert!(model.provenance.spec.is_none());
    assert_eq!(model.latent_dim(), 1);
    assert_eq!(
        model.provenance.fit,
        latent_dmp::latent::FitReport::default()
    );

    // generate: halfway between the first and last demonstration lies the middle one
    let mid = model
        .generate(&Request::interpolate(0, 2, 0.5), 15)
        .unwrap();
    let target = seqs.sequence(1);
    let err = (&mid.joints - &target).abs().max();
    assert!(err < 0.05, "interpolated movement off by {err}");

    // evaluate on its own and on a new demonstration of an amplitude between the others
    let new_seqs = demos(1, &[1.25]);
    let new = Demonstrations {
        channel_names: model.channel_names.clone(),
        body: Body::None,
        demos: vec![DemoMeta {
            label: "new".into(),
            source: String::new(),
            segment: None,
            recorded_frames: 15,
            duration: 0.5,
        }],
        seqs: new_seqs,
        task_values: None,
        task_function: None,
        registration: Default::default(),
    };
    let ev = evaluate(&model, Some(&new), &EvaluateOptions::default()).unwrap();
    assert!(
        ev.e_r.mean < 1e-20,
        "the line reproduces its data: {:?}",
        ev.e_r
    );
    assert!(ev.e_m_js.mean < 1e-2, "{:?}", ev.e_m_js);
    let n = &ev.new[0];
    assert_eq!(n.projection, "line-projection");
    assert!(n.e_m_js < 1e-2 && n.e_fit_js <= n.e_m_js + 1e-12, "{n:?}");
    assert!(n.e_fit_translation_js.is_none());
}

#[test]
fn a_custom_latent_model_that_does_not_fit_the_demonstrations_is_refused() {
    let seqs = demos(3, &[1.0, 1.5, 2.0]);
    let other = demos(2, &[1.0, 2.0]);
    let err = LatentDmpModel::from_latent(
        Line::fit(&other),
        &seqs,
        ModelMeta::for_trajectories(&seqs, 30.0),
    )
    .unwrap_err();
    assert!(err.to_string().contains("latent points"), "{err}");
}
