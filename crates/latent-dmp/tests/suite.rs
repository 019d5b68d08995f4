//! The integration tests, one module a topic, linked into one test binary (a binary per
//! file would link the library once each). Tests that install a counting global
//! allocator stay binaries of their own (see `Cargo.toml`).

mod arm_dataset;
mod arm_lwr;
mod arm_score;
mod common;
mod data_bad_inputs;
mod data_punches;
mod determinism;
mod dmp_api;
mod dmp_properties;
mod gplvm_golden;
mod gplvm_gradients;
mod gplvm_models;
mod ground_truth;
mod init_properties;
mod init_sklearn;
mod latent_contract;
mod model_file;
mod models_gtm;
mod models_pca;
mod models_ukr;
mod moving_targets;
mod online_stepper;
mod pipeline_custom_model;
mod pipeline_punches;
mod policy_improvement;
mod registration;
mod robustness_inputs;
mod robustness_numerics;
mod robustness_readers;
mod sparse_gradients;
mod sparse_models;
mod speed_envelope;
mod task_calibration;
mod task_prior;
mod task_values;
