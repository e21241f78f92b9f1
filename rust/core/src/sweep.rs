//! Parallel sweeps.
