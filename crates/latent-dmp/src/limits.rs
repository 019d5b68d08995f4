//! Limits on every size a caller, a command line or a file controls, checked before the
//! memory is allocated, so that no request can exhaust the machine.
//!
//! | size | limit | checked by |
//! |---|---|---|
//! | latent dimension $q$ | $1 \le q \le D$ (the pose dimension; GTM is 2-D) | [`FitSpec::check`](crate::latent::fit::FitSpec::check) |
//! | inducing points $M$ | $1 \le M \le N$ (the training poses) | [`FitSpec::check`](crate::latent::fit::FitSpec::check) |
//! | optimiser iterations | at most [`MAX_ITERATIONS`] | [`FitSpec::check`](crate::latent::fit::FitSpec::check) |
//! | poses $N$ and channels $D$ of a fit | memory estimate of the method ($\approx 10 N^2$ numbers for a full GP, $10 N M$ for a sparse one) within [`MEMORY_BUDGET`] | [`FitSpec::check`](crate::latent::fit::FitSpec::check) |
//! | frames per generated movement | memory estimate ($n$ × (training poses + channels + DMP state)) within [`MEMORY_BUDGET`] | [`Generator::new`](crate::pipeline::Generator::new) |
//! | frames after resampling demonstrations | memory estimate within [`MEMORY_BUDGET`] | [`load_demonstrations`](crate::pipeline::load_demonstrations) |
//! | matrices and sequence lengths in model files | shapes whose entry count overflows are rejected before decoding, lengths must add up to the stored poses, every entry is present in the file | [`LatentDmpModel::from_json`](crate::pipeline::LatentDmpModel::from_json) |
//! | demonstrations, frames and channels read from data files | bounded by the file's own size (every value is stored) | the readers of [`data`](crate::data) |
//!
//! A memory estimate counts the `f64` buffers the operation allocates, up to a small factor;
//! the budget is the same for every operation.

/// The memory one operation (a fit, a generator, loading demonstrations) may plan to use:
/// 4 GB.
pub const MEMORY_BUDGET: u64 = 4_000_000_000;

/// Most optimiser iterations a fit may ask for (SCG, L-BFGS, GTM's EM).
pub const MAX_ITERATIONS: usize = 1_000_000;

/// A request whose estimated memory exceeds [`MEMORY_BUDGET`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{what} needs about {} of memory, more than the limit of {}{hint}",
    human_bytes(*bytes),
    human_bytes(*limit as f64)
)]
pub struct LimitError {
    /// What was asked for, in words (e.g. `"a movement of 100000000 frames"`).
    pub what: String,
    /// Estimated bytes.
    pub bytes: f64,
    /// The budget, bytes.
    pub limit: u64,
    /// What to do instead, starting with `"; "` (or empty).
    pub hint: String,
}

/// `Err` if `numbers` `f64` values exceed [`MEMORY_BUDGET`]; `what` and `hint` (e.g.
/// `"; fit with inducing points"`) go into the message.
///
/// # Example
/// ```
/// use latent_dmp::limits::check_memory;
/// assert!(check_memory(1e6, || "a small buffer".into(), "").is_ok());
/// let e = check_memory(1e12, || "a movement of 10^12 samples".into(), "; ask for fewer").unwrap_err();
/// assert!(e.to_string().contains("8.0 TB"), "{e}");
/// ```
pub fn check_memory(
    numbers: f64,
    what: impl FnOnce() -> String,
    hint: &str,
) -> Result<(), LimitError> {
    let bytes = numbers * std::mem::size_of::<f64>() as f64;
    if bytes.is_finite() && bytes <= MEMORY_BUDGET as f64 {
        Ok(())
    } else {
        Err(LimitError {
            what: what(),
            bytes,
            limit: MEMORY_BUDGET,
            hint: hint.to_string(),
        })
    }
}

/// Bytes in decimal units (`"6.4 GB"`).
fn human_bytes(b: f64) -> String {
    const UNITS: [&str; 6] = ["B", "kB", "MB", "GB", "TB", "PB"];
    let mut v = b;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < UNITS.len() {
        v /= 1000.0;
        u += 1;
    }
    if u == 0 {
        format!("{v:.0} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}
