//! Benchmarks of one Algorithm 1 step (filled in below).
fn main() {}
