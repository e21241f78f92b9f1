//! Gas injector (paper 001, spec/gas-injector.md).
pub mod params;
