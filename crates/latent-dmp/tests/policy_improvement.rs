//! Policy improvement of latent DMPs (`latent_dmp::pipeline::improve`) on the LWR arm data set.

use latent_dmp::kinematics::arm_dataset::{ArmDataset, ArmDatasetParams};
use latent_dmp::latent::LatentModel;
use latent_dmp::latent::{Method, fit::FitSpec};
use latent_dmp::pipeline::improve::{
    Cost, CostFailure, DEFAULT_EXPLORATION, ExplorationScale, FnCost, Improve, ImproveError,
    LatentPolicy, NoObserver, PiBb, Rollout, RolloutBuffers, Selection, ViaPoint, improve,
};
use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, Request};
use nalgebra::Vector3;

fn arm_model(method: Method) -> LatentDmpModel {
    let params = ArmDatasetParams {
        n_samples: 12,
        ..ArmDatasetParams::default()
    };
    let data = ArmDataset::generate(&params).unwrap();
    let seqs = data.joint_sequences(&[0, 12, 23, 35]).unwrap();
    let spec = FitSpec {
        method,
        latent_dim: 2,
        max_iterations: 30,
        ..FitSpec::default()
    };
    LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 11.0), None).unwrap()
}

fn via() -> ViaPoint {
    ViaPoint::new(Vector3::new(0.6, 0.02, 0.47), 0.5).unwrap()
}

fn opts(updates: usize, seed: u64) -> Improve {
    Improve {
        pibb: PiBb {
            updates,
            ..PiBb::default()
        },
        seed,
        ..Improve::default()
    }
}

#[test]
#[cfg(feature = "parallel")]
fn the_via_point_error_falls_and_the_same_seed_gives_the_same_curve_on_1_and_2_threads() {
    let model = arm_model(Method::Gplvm);
    let req = Request::interpolate(1, 2, 0.5);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            improve(
                &model,
                &req,
                &via(),
                "via-point",
                &opts(15, 3),
                &mut NoObserver,
            )
        })
        .unwrap()
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one.curve, two.curve);
    assert_eq!(one.weights, two.weights);
    let first = one.curve[0].task_error.unwrap();
    let last = one.curve.last().unwrap().task_error.unwrap();
    assert!(last < 0.5 * first, "{first} -> {last}");
    assert_eq!((one.updates, one.rollouts, one.curve.len()), (15, 150, 16));
    let other = improve(
        &model,
        &req,
        &via(),
        "via-point",
        &opts(15, 4),
        &mut NoObserver,
    )
    .unwrap();
    assert_ne!(other.curve, one.curve);
}

#[test]
fn the_improved_model_round_trips_and_generates_the_improved_movement() {
    let mut model = arm_model(Method::Pca);
    let req = Request::interpolate(1, 2, 0.5);
    let imp = improve(
        &model,
        &req,
        &via(),
        "via-point",
        &opts(10, 1),
        &mut NoObserver,
    )
    .unwrap();
    let final_error = imp.curve.last().unwrap().task_error.unwrap();
    let before = model.generate(&req, 12).unwrap();
    model.apply_improvement(imp.clone()).unwrap();
    assert_eq!(model.dmp.weights(), &imp.weights);
    let improved = model.improved_request().unwrap();
    let after = model.generate(&improved, 12).unwrap();
    assert_ne!(before.joints, after.joints);
    // the generated movement is the one the search scored
    let v = via();
    let e = (v.flange_at(&after.joints).unwrap() - v.point).norm();
    assert!((e - final_error).abs() < 1e-9, "{e} vs {final_error}");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("improved.json");
    model.save(&path).unwrap();
    let back = LatentDmpModel::load(&path).unwrap();
    assert_eq!(back.improvement, model.improvement);
    assert_eq!(back.dmp.weights(), model.dmp.weights());
    assert_eq!(back.generate(&improved, 12).unwrap().joints, after.joints);
    // files without the field load, and have no improvement
    let mut plain: serde_json::Value = serde_json::from_str(&model.to_json().unwrap()).unwrap();
    plain.as_object_mut().unwrap().remove("improvement");
    let old = LatentDmpModel::from_json(&plain.to_string(), "old.json").unwrap();
    assert!(old.improvement.is_none() && old.improved_request().is_none());
}

#[test]
fn goal_start_and_rate_can_be_searched() {
    let model = arm_model(Method::Pca);
    let req = Request::interpolate(1, 2, 0.5);
    let o = Improve {
        selection: "weights,goal,start,tau".parse().unwrap(),
        ..opts(5, 2)
    };
    let imp = improve(&model, &req, &via(), "via-point", &o, &mut NoObserver).unwrap();
    let (z0, g, d) = model.resolve(&req).unwrap();
    assert_ne!(imp.z0, z0);
    assert_ne!(imp.g, g);
    assert!(imp.duration > 0.0 && imp.duration != d);
    // only the rate: the weights stay the model's
    let o = Improve {
        selection: "tau".parse().unwrap(),
        ..opts(3, 2)
    };
    let imp = improve(&model, &req, &via(), "via-point", &o, &mut NoObserver).unwrap();
    assert_eq!(&imp.weights, model.dmp.weights());
}

struct Failing;

impl Cost for Failing {
    fn cost(&self, r: &Rollout<'_>) -> Result<f64, CostFailure> {
        if r.params[0] > 1e300 {
            Ok(0.0)
        } else {
            Err("the user's cost refused".into())
        }
    }
}

#[test]
fn bad_settings_costs_selections_and_via_points_are_typed_errors() {
    let model = arm_model(Method::Pca);
    let req = Request::interpolate(1, 2, 0.5);
    let setting = |o: Improve| match improve(&model, &req, &via(), "t", &o, &mut NoObserver) {
        Err(ImproveError::InvalidSetting { name, value, .. }) => (name, value),
        other => panic!("{other:?}"),
    };
    let mut o = opts(5, 0);
    o.pibb.rollouts_per_update = 0;
    assert_eq!(setting(o), ("rollouts_per_update", 0.0));
    assert_eq!(setting(opts(0, 0)), ("updates", 0.0));
    for e in [0.0, -0.5, f64::INFINITY] {
        let o = Improve {
            exploration: e,
            ..opts(5, 0)
        };
        assert_eq!(setting(o).0, "exploration");
    }
    let nan = FnCost(|_: &Rollout<'_>| f64::NAN);
    match improve(&model, &req, &nan, "t", &opts(5, 0), &mut NoObserver) {
        Err(ImproveError::NonFiniteCost {
            update: 0,
            rollout: None,
            value,
        }) => {
            assert!(value.is_nan())
        }
        other => panic!("{other:?}"),
    }
    match improve(&model, &req, &Failing, "t", &opts(5, 0), &mut NoObserver) {
        Err(e @ ImproveError::Cost { update: 0, .. }) => {
            assert!(e.to_string().contains("the user's cost refused"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    match "weights,speed".parse::<Selection>() {
        Err(ImproveError::UnknownSelection { name, .. }) => assert_eq!(name, "speed"),
        other => panic!("{other:?}"),
    }
    let o = Improve {
        selection: "weights:5".parse().unwrap(),
        ..opts(5, 0)
    };
    match improve(&model, &req, &via(), "t", &o, &mut NoObserver) {
        Err(ImproveError::UnknownSelection { name, .. }) => assert!(name.starts_with("weights:5")),
        other => panic!("{other:?}"),
    }
    match ViaPoint::new(Vector3::new(1.5, 0.0, 0.3), 0.5) {
        Err(ImproveError::Unreachable {
            distance, reach, ..
        }) => {
            assert!(distance > reach && (reach - 0.868).abs() < 1e-9)
        }
        other => panic!("{other:?}"),
    }
    match ViaPoint::new(Vector3::new(0.5, 0.0, 0.3), 1.5) {
        Err(ImproveError::InvalidSetting { name, .. }) => assert_eq!(name, "via-point time (--at)"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn extent_exploration_moves_each_latent_dimension_by_the_fraction_of_its_extent() {
    let r = 0.14;
    for method in [Method::Pca, Method::Joint] {
        let model = arm_model(method);
        let req = Request::interpolate(1, 1, 0.0);
        let (z0, g, d) = model.resolve(&req).unwrap();
        let n = 12;
        let policy = LatentPolicy::new(&model, z0, g, d, n, Selection::default()).unwrap();
        let std = policy
            .exploration_scaled(r, ExplorationScale::Extent)
            .unwrap();
        // the weight scaling is the one of `exploration`
        assert_eq!(
            policy
                .exploration_scaled(r, ExplorationScale::WeightRms)
                .unwrap(),
            policy.exploration(r).unwrap()
        );
        let base = policy.initial();
        let mut buf = RolloutBuffers::default();
        policy.rollout_into(&base, &mut buf).unwrap();
        let z_base = policy.rollout(&base, &buf).latent.clone();
        let q = z_base.ncols();
        let k = base.len() / q;
        let z = model.latent.latent_points();
        for j in 0..q {
            // E|s G δ|²/N with δ ~ N(0, σ² I) is the sum over unit perturbations of σ·e_i
            let mut sq = 0.0;
            for i in 0..k {
                let mut theta = base.clone();
                theta[j * k + i] += std[j * k + i];
                policy.rollout_into(&theta, &mut buf).unwrap();
                let dz = policy.rollout(&theta, &buf).latent.column(j) - z_base.column(j);
                sq += dz.norm_squared();
            }
            let extent = z.column(j).max() - z.column(j).min();
            let rms = (sq / n as f64).sqrt();
            assert!(
                (rms / (r * extent) - 1.0).abs() < 1e-9,
                "{method:?} dim {j}: {rms} vs {}",
                r * extent
            );
        }
    }
    // settings recorded before the scale existed read as the weight scaling
    let mut v = serde_json::to_value(Improve::default()).unwrap();
    assert_eq!(v["scale"], "extent");
    v.as_object_mut().unwrap().remove("scale");
    let old: Improve = serde_json::from_value(v).unwrap();
    assert_eq!(old.scale, ExplorationScale::WeightRms);
    assert_eq!(Improve::default().exploration, DEFAULT_EXPLORATION);
}
