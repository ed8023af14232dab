mod common;
mod errors;
mod export;
mod operators;
mod patch_tests;
mod run;
mod symmetry;
mod weights;
