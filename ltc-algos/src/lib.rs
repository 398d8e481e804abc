//! ltc-algos
