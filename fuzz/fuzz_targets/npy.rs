//! NPY trajectory reader: any input is parsed or rejected; a parsed array holds only finite
//! values and writes back to NPY that reads to the same matrix.
#![no_main]

use latent_dmp::data::trajectory::{parse_trajectory_npy, write_trajectory_npy_to};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = parse_trajectory_npy(data, "fuzz.npy") {
        assert!(m.iter().all(|v| v.is_finite()));
        let mut bytes = Vec::new();
        write_trajectory_npy_to(&mut bytes, &m, "out.npy").expect("a parsed array writes");
        let back = parse_trajectory_npy(&bytes, "out.npy").expect("written NPY reads back");
        assert_eq!(back, m);
    }
});
