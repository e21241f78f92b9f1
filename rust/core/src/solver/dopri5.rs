//! Dormand-Prince 5(4), after Hairer's dopri5.f.
