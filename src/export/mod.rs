//! Exporting the configured arm to the formats other robotics tools read.

mod urdf;

pub use urdf::urdf;
