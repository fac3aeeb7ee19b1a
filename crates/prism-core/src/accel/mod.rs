//! Acceleration structures: the bounding volume hierarchy.
