//! Shared set-ups of Petrel's criterion benchmarks (see `benches/`).
