//! The Whitted renderer of SPEC sections 1, 3, 4 and 5.
