//! DMP model files: any input is loaded or rejected; a loaded DMP serialises to JSON that
//! loads to the same DMP and generates a short finite trajectory.
#![no_main]

use latent_dmp::dmp::{Dmp, Modulation};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(dmp) = Dmp::from_json(text) {
        let json = dmp.to_json().expect("a loaded DMP serialises");
        let back = Dmp::from_json(&json).expect("a written DMP loads");
        assert_eq!(back.weights(), dmp.weights());
        assert_eq!(back.start(), dmp.start());
        assert_eq!(back.goal(), dmp.goal());
        // Integration cost grows with the basis size and the RK4 substeps, which a file
        // sets; keep each input cheap.
        let p = dmp.params();
        if p.n_basis
            .saturating_mul(p.substeps)
            .saturating_mul(dmp.dim())
            <= 4096
        {
            let _ = dmp.generate(&Modulation::default(), 8);
        }
    }
});
