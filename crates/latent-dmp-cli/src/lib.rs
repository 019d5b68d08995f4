//! Library part of the `latent-dmp` command-line tool: reusable pieces behind its commands.

#![warn(missing_docs)]

pub mod viewer;
