//! PNG figures (work in progress).
