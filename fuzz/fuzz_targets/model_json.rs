//! Latent model files (`AnyModel` through serde_json, behind `AnyModel::from_json`'s matrix
//! shape and consistency checks): any input is decoded or rejected, a decoded model maps its
//! own latent points to data space, and it serialises to JSON that decodes to the same model.
#![no_main]

use latent_dmp::latent::LatentModel;
use latent_dmp::latent::fit::AnyModel;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(model) = AnyModel::from_json(text) {
        let _ = (model.method(), model.latent_points().shape());
        let z = model.latent_points().clone();
        if let Ok(y) = model.map_to_data(&z) {
            assert_eq!(y.ncols(), model.data_dim());
        }
        let _ = model.predictive_variance(&z);
        let json = model.to_json().expect("a decoded model serialises");
        let back = AnyModel::from_json(&json).expect("a written model decodes");
        assert_eq!(back, model);
    }
});
