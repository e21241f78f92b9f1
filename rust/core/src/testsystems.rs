//! Systems with exact solutions, for tests and the demo.
