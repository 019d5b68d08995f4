//! AMC reader against the vendored CMU skeleton: any input is parsed or rejected; a parsed
//! motion writes back to text that reads to the same motion.
#![no_main]

use latent_dmp::data::{AmcWriteOptions, Skeleton, parse_amc, parse_asf, write_amc};
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

static ASF: &str = include_str!("../../data/cmu/13.asf");

fn skeleton() -> &'static Skeleton {
    static SKEL: OnceLock<Skeleton> = OnceLock::new();
    SKEL.get_or_init(|| parse_asf(ASF.as_bytes(), "13.asf").expect("vendored skeleton parses"))
}

fuzz_target!(|data: &[u8]| {
    let skel = skeleton();
    if let Ok(m) = parse_amc(data, skel, "fuzz.amc") {
        let mut text = Vec::new();
        write_amc(&mut text, skel, &m, AmcWriteOptions::default(), "out.amc")
            .expect("a parsed motion writes");
        let back = parse_amc(&text[..], skel, "out.amc").expect("written motion reads back");
        assert_eq!(back, m);
    }
});
