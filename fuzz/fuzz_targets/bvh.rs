//! BVH reader: any input is parsed or rejected; a parsed file writes back to text that reads
//! to the same file, and forward kinematics of its first frame succeeds.
#![no_main]

use latent_dmp::data::{parse_bvh, write_bvh};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(bvh) = parse_bvh(data, "fuzz.bvh") {
        if bvh.n_frames() > 0 {
            bvh.forward(bvh.frame(0))
                .expect("a frame of the file has its channel count");
        }
        let mut text = Vec::new();
        write_bvh(&mut text, &bvh, "out.bvh").expect("a parsed BVH writes");
        let back = parse_bvh(&text[..], "out.bvh").expect("written BVH reads back");
        assert_eq!(back, bvh);
    }
});
