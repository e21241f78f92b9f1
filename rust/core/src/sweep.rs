//! Parallel sweeps: every (parameter set, experiment) pair of a grid in one call, across the
//! rayon pool, one `Result` per item in parameter-major order. Items are independent
//! deterministic runs, so the parallel result equals the serial one bit for bit, and a failing
//! item fails alone (no panic crosses the pool: docs/numerics.md).

use crate::error::SolveError;
use rayon::prelude::*;

/// Run `run(p, e)` for every parameter set `p` and experiment `e`; item `i * experiments.len()
/// + j` is set `i` on experiment `j`.
pub fn grid<P: Sync, E: Sync, R: Send>(
    params: &[P],
    experiments: &[E],
    parallel: bool,
    run: impl Fn(&P, &E) -> Result<R, SolveError> + Sync,
) -> Vec<Result<R, SolveError>> {
    let n_e = experiments.len();
    let item = |k: usize| run(&params[k / n_e], &experiments[k % n_e]);
    let n = params.len() * n_e;
    if parallel {
        (0..n).into_par_iter().map(item).collect()
    } else {
        (0..n).map(item).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_is_parameter_major_and_parallel_equals_serial() {
        let p = [1.0, 2.0, 3.0];
        let e = [10.0, 20.0];
        let f = |a: &f64, b: &f64| if *a == 2.0 && *b == 20.0 { Err(SolveError::InvalidInput("x".into())) } else { Ok(a * b) };
        let s = grid(&p, &e, false, f);
        let q = grid(&p, &e, true, f);
        assert_eq!(s, q);
        assert_eq!(s[0], Ok(10.0));
        assert_eq!(s[1], Ok(20.0));
        assert!(s[3].is_err());
        assert_eq!(s[5], Ok(60.0));
    }
}
