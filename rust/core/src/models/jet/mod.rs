//! Needle-free jet injector (paper 000, spec/jet-injector.md).
pub mod params;
