//! Acceleration: the bounding volume hierarchy that makes "which surface does this ray hit
//! first?" cost a logarithm of the number of primitives instead of all of them.
//!
//! [`Bvh`] is generic: it is built over boxes and answers queries through a closure that
//! intersects one primitive, so the same code serves the scene's objects and each mesh's
//! triangles. A brute-force twin of each query ([`closest_hit_brute_force`]) is kept for the
//! property tests.

mod bvh;

pub use bvh::{
    BUNDLE, BundleRays, Bvh, ClosestSoFar, Entry, QUAD, RayArrays, RayLanes,
    closest_hit_brute_force, quads_of,
};
pub(crate) use bvh::{Bounds32, first_bits};
