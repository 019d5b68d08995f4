//! dmp
