//! ASF reader: any input is parsed or rejected with an error; a parsed skeleton supports
//! forward kinematics of its rest pose.
#![no_main]

use latent_dmp::data::{FkOptions, parse_asf};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(skel) = parse_asf(data, "fuzz.asf") {
        let rest = vec![0.0; skel.n_channels()];
        let _ = skel.forward(&rest, skel.units.angle, FkOptions::default());
    }
});
