//! Fast correctness tests of the whole pipeline (run by `.ci/run`).
mod unit_tests;
