//! Analytic reference solutions (work in progress).
