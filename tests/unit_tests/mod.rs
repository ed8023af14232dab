mod common;
mod errors;
mod export;
mod operators;
mod patch_tests;
mod weights;
mod run;
