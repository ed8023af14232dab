pub use spm_core as core;
