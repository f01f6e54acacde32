//! Sources: components with no inputs that bring signals into a graph (test signals, recorded files).

pub mod signal;
