//! Reproduction results (`ReproduceResults` through serde_json): any input is decoded or
//! rejected, and decoded results serialise to JSON that decodes to the same results.
#![no_main]

use latent_dmp::experiments::results::ReproduceResults;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(r) = serde_json::from_slice::<ReproduceResults>(data) {
        let json = serde_json::to_string(&r).expect("decoded results serialise");
        let back: ReproduceResults = serde_json::from_str(&json).expect("written results decode");
        assert_eq!(back, r);
    }
});
