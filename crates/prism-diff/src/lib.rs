//! Comparing a student's image with prism's reference render.

pub mod suspects;
