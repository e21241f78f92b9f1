//! Explicit Euler and classical RK4 with fixed steps.
