//! CSV trajectory reader: any input is parsed or rejected; a parsed trajectory holds only
//! finite values and writes back to CSV that reads to the same values.
#![no_main]

use latent_dmp::data::trajectory::{parse_trajectory_csv, write_trajectory_csv_to};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(t) = parse_trajectory_csv(data, "fuzz.csv") {
        assert!(t.data.iter().all(|v| v.is_finite()));
        assert!(t.data.nrows() > 0 && t.data.ncols() > 0);
        // Names are written back only when the writer accepts them (no commas or quotes).
        let mut text = Vec::new();
        if write_trajectory_csv_to(&mut text, &t.data, None, "out.csv").is_ok() {
            let back = parse_trajectory_csv(&text[..], "out.csv").expect("written CSV reads");
            assert_eq!(back.data, t.data);
        }
    }
});
