//! The hybrid-system layer every model builds on: what a system declares to the solver
//! ([`system`]), how state events are found and located ([`events`]), the mode machine of a body
//! between stops with impacts, rest and stick-slip ([`contact`]), and the recording observer
//! ([`record`]). The integrators that drive it are in [`crate::solver`].

pub mod contact;
pub mod events;
pub mod record;
pub mod system;
