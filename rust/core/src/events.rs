//! Sign-change detection on a step's interpolant and the Illinois root finder.
