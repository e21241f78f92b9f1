//! The two injector models.
pub mod gas;
pub mod jet;
pub mod spec;
