//! Initialisations of latent points: parallel lines, random, PCA, Isomap, LLE, Laplacian
//! eigenmaps.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The six initialisations of the paper, in its order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Init {
    /// Parallel straight lines, one per sequence.
    Lines,
    /// Independent N(0, 1) draws.
    Random,
    /// GPmat's whitened PPCA embedding.
    Pca,
    /// Isomap.
    Isomap,
    /// Locally linear embedding.
    Lle,
    /// Laplacian eigenmaps.
    Le,
}

impl Init {
    /// All initialisations, in the paper's order.
    pub const ALL: [Init; 6] = [
        Init::Lines,
        Init::Random,
        Init::Pca,
        Init::Isomap,
        Init::Lle,
        Init::Le,
    ];

    /// Name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Init::Lines => "lines",
            Init::Random => "random",
            Init::Pca => "pca",
            Init::Isomap => "isomap",
            Init::Lle => "lle",
            Init::Le => "le",
        }
    }
}

impl fmt::Display for Init {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Init {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Init::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| {
            format!(
                "unknown initialisation '{s}'; expected one of: {}",
                Init::ALL.map(Init::name).join(", ")
            )
        })
    }
}
