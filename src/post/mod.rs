//! Post-processing: membrane stress states, wrinkle metrics, the in-plane state at the centre
//! and the tension field's wrinkle estimates.

pub mod tension_lines;
pub mod wrinkles;
