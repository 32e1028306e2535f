//! Watertight ray/triangle intersection (Woop, Benthin and Wald, "Watertight Ray/Triangle
//! Intersection", JCGT 2013).
//!
//! The ray is sheared so that it runs along +z from the origin; the triangle's corners are
//! transformed the same way, and the hit is decided by the signs of three 2-D edge functions.
//! Two triangles that share an edge compute that edge's function from the same two corners in
//! the same way, so a ray through the edge is never missed by both: closed meshes have no
//! cracks. Everything is in `f64`.

use wide::f64x4;

use crate::math::{Interval, Ray, Vec3, Vectors4};

/// A ray prepared for triangle tests: the axis permutation and shear of Woop et al.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    origin: Vec3,
    axes: Axes,
    shear: Vec3,
}

/// The permutation `(kx, ky, kz)` of a sheared ray. There are six, each with its own
/// monomorphised copy of the test, so that picking a corner's coordinates is a register
/// move: indexing a vector by an axis known only at run time compiles to a chain of
/// compares and branches per coordinate (half of the test's instructions).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Axes {
    Yzx,
    Zyx,
    Zxy,
    Xzy,
    Xyz,
    Yxz,
}

impl Axes {
    /// `kz` is the axis along which the direction is largest; `kx`, `ky` the next two in
    /// cyclic order, swapped when `d[kz] < 0` to keep the winding.
    fn of(kz: usize, swapped: bool) -> Self {
        match (kz, swapped) {
            (0, false) => Self::Yzx,
            (0, true) => Self::Zyx,
            (1, false) => Self::Zxy,
            (1, true) => Self::Xzy,
            (2, false) => Self::Xyz,
            _ => Self::Yxz,
        }
    }

    fn indices(self) -> [usize; 3] {
        match self {
            Self::Yzx => [1, 2, 0],
            Self::Zyx => [2, 1, 0],
            Self::Zxy => [2, 0, 1],
            Self::Xzy => [0, 2, 1],
            Self::Xyz => [0, 1, 2],
            Self::Yxz => [1, 0, 2],
        }
    }
}

impl ShearedRay {
    /// Prepares `ray`: `kz` is the axis along which the direction is largest, `kx`, `ky` the
    /// other two (swapped when `d[kz] < 0`, to keep the winding).
    pub fn new(ray: &Ray) -> Self {
        let d = ray.direction;
        let kz = d.abs().max_position();
        let axes = Axes::of(kz, d[kz] < 0.0);
        let [kx, ky, _] = axes.indices();
        Self {
            origin: ray.origin,
            axes,
            shear: Vec3::new(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]),
        }
    }
}

/// Where a ray meets a triangle: `t` and the barycentric weights of its three corners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// The ray parameter.
    pub t: f64,
    /// Weights `(b0, b1, b2)` of corners `p0, p1, p2`; they sum to 1.
    pub barycentric: [f64; 3],
}

/// The hit of the prepared ray with the triangle `(p0, p1, p2)`, if `t` is inside `interval`.
/// Either side of the triangle counts: meshes are two-sided.
#[inline(always)]
pub fn intersect_triangle(
    ray: &ShearedRay,
    p0: Vec3,
    p1: Vec3,
    p2: Vec3,
    interval: Interval,
) -> Option<TriangleHit> {
    struct One {
        corners: [Vec3; 3],
        interval: Interval,
    }
    impl WithTriangleTest for One {
        type Output = Option<TriangleHit>;
        fn run(self, test: impl TriangleTest) -> Self::Output {
            let [p0, p1, p2] = self.corners;
            test.intersect(p0, p1, p2, self.interval)
        }
    }
    ray.with_test(One {
        corners: [p0, p1, p2],
        interval,
    })
}

/// What [`ShearedRay::meet_four`] finds: in each lane, the edge functions and the distance
/// that [`intersect_triangle`] computes for that lane's triangle.
#[derive(Clone, Copy, Debug)]
pub struct FourTriangleHits {
    /// The lanes (bit `i`: lane `i`) whose triangle the ray's line meets: its three edge
    /// functions do not differ in sign, and their sum is not zero. Each still needs its `t`
    /// inside the interval.
    pub met: u32,
    /// Each lane's `t`.
    pub t: [f64; 4],
    /// Each lane's edge functions `(u, v, w)` and their sum, the determinant: the lane's
    /// barycentric weights are `u / determinant`, `v / determinant`, `w / determinant`.
    pub edges: [[f64; 4]; 4],
}

impl FourTriangleHits {
    /// Lane `i`'s hit at `t`, with its barycentric weights divided out as
    /// [`intersect_triangle`] divides them.
    pub fn hit(&self, i: usize) -> TriangleHit {
        let [u, v, w, determinant] = self.edges.map(|lanes| lanes[i]);
        TriangleHit {
            t: self.t[i],
            barycentric: [u / determinant, v / determinant, w / determinant],
        }
    }
}

impl ShearedRay {
    /// [`intersect_triangle`] against four triangles at once (lane `i` of each corner:
    /// triangle `i`), for the lanes of `lanes`: the same operations in the same order, lane
    /// by lane, so each lane's answer is the one-triangle test's, bit for bit, before the
    /// interval is applied (which the caller does, triangle by triangle, as the closest hit
    /// moves).
    #[inline(always)]
    pub fn meet_four(&self, corners: &[Vectors4; 3], lanes: u32) -> FourTriangleHits {
        match self.axes {
            Axes::Yzx => self.meet_four_in_frame::<1, 2, 0>(corners, lanes),
            Axes::Zyx => self.meet_four_in_frame::<2, 1, 0>(corners, lanes),
            Axes::Zxy => self.meet_four_in_frame::<2, 0, 1>(corners, lanes),
            Axes::Xzy => self.meet_four_in_frame::<0, 2, 1>(corners, lanes),
            Axes::Xyz => self.meet_four_in_frame::<0, 1, 2>(corners, lanes),
            Axes::Yxz => self.meet_four_in_frame::<1, 0, 2>(corners, lanes),
        }
    }

    /// [`ShearedRay::meet_four`] for the ray's permutation `(KX, KY, KZ)`.
    #[inline(always)]
    fn meet_four_in_frame<const KX: usize, const KY: usize, const KZ: usize>(
        &self,
        corners: &[Vectors4; 3],
        lanes: u32,
    ) -> FourTriangleHits {
        let origin = [self.origin.x, self.origin.y, self.origin.z].map(f64x4::splat);
        let relative = |p: &Vectors4| {
            let p = [p.0, p.1, p.2];
            [p[KX] - origin[KX], p[KY] - origin[KY], p[KZ] - origin[KZ]]
        };
        let shear = [self.shear.x, self.shear.y, self.shear.z].map(f64x4::splat);
        let edges = EdgesInLanes::of(corners.each_ref().map(relative), shear);
        let mut hits = FourTriangleHits {
            met: 0,
            t: [0.0; 4],
            edges: [[0.0; 4]; 4],
        };
        // Most leaves' triangles all miss: then no distance, and no division, is needed.
        if edges.straddle & lanes == lanes {
            return hits;
        }
        let (determinant, t) = edges.distance(shear[2]);
        hits.met = !edges.straddle & determinant.simd_ne(f64x4::ZERO).to_bitmask() & lanes;
        hits.t = t.to_array();
        let EdgesInLanes { u, v, w, .. } = edges;
        hits.edges = [u, v, w, determinant].map(f64x4::to_array);
        hits
    }
}

/// [`intersect_in_frame`]'s edge functions in four lanes, from the corners relative to the
/// ray's origin and permuted into its frame (`[a, b, c]`, each `[x, y, z]`), with the same
/// operations in the same order: what a quad of rays and a ray against four triangles share.
struct EdgesInLanes {
    u: f64x4,
    v: f64x4,
    w: f64x4,
    /// The lanes whose edge functions differ in sign (bit `i`: lane `i`): the ray misses.
    straddle: u32,
    /// The corners' permuted `z`, for the distance.
    z: [f64x4; 3],
}

impl EdgesInLanes {
    #[inline(always)]
    fn of(corners: [[f64x4; 3]; 3], [shear_x, shear_y, _]: [f64x4; 3]) -> Self {
        let [[a_x, a_y, a_z], [b_x, b_y, b_z], [c_x, c_y, c_z]] = corners;
        let (ax, ay) = (a_x - shear_x * a_z, a_y - shear_y * a_z);
        let (bx, by) = (b_x - shear_x * b_z, b_y - shear_y * b_z);
        let (cx, cy) = (c_x - shear_x * c_z, c_y - shear_y * c_z);
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        let zero = f64x4::ZERO;
        let some_negative = u.simd_lt(zero) | v.simd_lt(zero) | w.simd_lt(zero);
        let some_positive = u.simd_gt(zero) | v.simd_gt(zero) | w.simd_gt(zero);
        Self {
            u,
            v,
            w,
            straddle: (some_negative & some_positive).to_bitmask(),
            z: [a_z, b_z, c_z],
        }
    }

    /// The determinant `u + v + w` and the distance `t` in each lane.
    #[inline(always)]
    fn distance(&self, shear_z: f64x4) -> (f64x4, f64x4) {
        let Self { u, v, w, .. } = *self;
        let determinant = u + v + w;
        let [az, bz, cz] = self.z.map(|z| shear_z * z);
        (determinant, (u * az + v * bz + w * cz) / determinant)
    }
}

/// The watertight test of one prepared ray, against any triangle.
pub trait TriangleTest: Copy {
    /// [`intersect_triangle`] with this test's ray.
    fn intersect(&self, p0: Vec3, p1: Vec3, p2: Vec3, interval: Interval) -> Option<TriangleHit>;
}

/// Work that tests one ray against many triangles (a BVH traversal), written once for any
/// [`TriangleTest`] and run by [`ShearedRay::with_test`] with the test of the ray's axis
/// permutation, so that the whole traversal is compiled for each permutation with the test
/// inlined into it.
pub trait WithTriangleTest {
    /// What the work gives.
    type Output;
    /// Does the work with `test`.
    fn run(self, test: impl TriangleTest) -> Self::Output;
}

/// A [`ShearedRay`] whose permutation `(KX, KY, KZ)` is known when compiling.
#[derive(Clone, Copy, Debug)]
struct InFrame<const KX: usize, const KY: usize, const KZ: usize>(ShearedRay);

impl<const KX: usize, const KY: usize, const KZ: usize> TriangleTest for InFrame<KX, KY, KZ> {
    #[inline(always)]
    fn intersect(&self, p0: Vec3, p1: Vec3, p2: Vec3, interval: Interval) -> Option<TriangleHit> {
        intersect_in_frame::<KX, KY, KZ>(&self.0, [p0, p1, p2], interval)
    }
}

impl ShearedRay {
    /// Runs `work` with the triangle test of this ray's permutation (one branch per ray,
    /// none per triangle).
    #[inline(always)]
    pub fn with_test<W: WithTriangleTest>(&self, work: W) -> W::Output {
        match self.axes {
            Axes::Yzx => work.run(InFrame::<1, 2, 0>(*self)),
            Axes::Zyx => work.run(InFrame::<2, 1, 0>(*self)),
            Axes::Zxy => work.run(InFrame::<2, 0, 1>(*self)),
            Axes::Xzy => work.run(InFrame::<0, 2, 1>(*self)),
            Axes::Xyz => work.run(InFrame::<0, 1, 2>(*self)),
            Axes::Yxz => work.run(InFrame::<1, 0, 2>(*self)),
        }
    }
}

/// [`intersect_triangle`] for the ray's permutation `(KX, KY, KZ)`.
#[inline(always)]
fn intersect_in_frame<const KX: usize, const KY: usize, const KZ: usize>(
    ray: &ShearedRay,
    [p0, p1, p2]: [Vec3; 3],
    interval: Interval,
) -> Option<TriangleHit> {
    let a = p0 - ray.origin;
    let b = p1 - ray.origin;
    let c = p2 - ray.origin;
    // Shear and scale the corners into the ray's frame.
    let (ax, ay) = (a[KX] - ray.shear.x * a[KZ], a[KY] - ray.shear.y * a[KZ]);
    let (bx, by) = (b[KX] - ray.shear.x * b[KZ], b[KY] - ray.shear.y * b[KZ]);
    let (cx, cy) = (c[KX] - ray.shear.x * c[KZ], c[KY] - ray.shear.y * c[KZ]);
    // Scaled barycentric coordinates: edge functions of the three edges. The ray misses
    // when they do not all have one sign (zeros count as either). The signs are combined
    // without short circuits into one branch: an early exit on `u` and `v` alone was a
    // second branch that the processor could not predict (the dragon: 3 % slower).
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    let some_negative = (u < 0.0) | (v < 0.0) | (w < 0.0);
    let some_positive = (u > 0.0) | (v > 0.0) | (w > 0.0);
    if some_negative & some_positive {
        return None;
    }
    let determinant = u + v + w;
    if determinant == 0.0 {
        return None;
    }
    let (az, bz, cz) = (
        ray.shear.z * a[KZ],
        ray.shear.z * b[KZ],
        ray.shear.z * c[KZ],
    );
    let t = (u * az + v * bz + w * cz) / determinant;
    if !interval.surrounds(t) {
        return None;
    }
    Some(TriangleHit {
        t,
        barycentric: [u / determinant, v / determinant, w / determinant],
    })
}

/// Four rays prepared for triangle tests together ([`ShearedQuad::meets`]): each lane
/// does the arithmetic of [`intersect_triangle`] for its ray, operation for operation, so
/// each ray gets the answer it gets alone, bit for bit.
#[derive(Clone, Copy, Debug)]
pub struct ShearedQuad {
    /// Each lane's permutation.
    axes: [Axes; 4],
    /// Whether the four share their permutation (the usual case for a bundle, which goes
    /// one way), so that a triangle is tested in all four lanes at once.
    shared_axes: bool,
    /// The lanes' origins and shears, coordinate by coordinate.
    origin: [f64x4; 3],
    shear: [f64x4; 3],
}

impl ShearedQuad {
    /// The quad of `rays` (one to four; a missing lane repeats the first ray, and its answers
    /// are never given).
    pub fn new(rays: &[Ray]) -> Self {
        let mut axes = [Axes::Xyz; 4];
        let mut origin = [[0.0; 4]; 3];
        let mut shear = [[0.0; 4]; 3];
        for k in 0..4 {
            let ray = ShearedRay::new(rays.get(k).unwrap_or(&rays[0]));
            axes[k] = ray.axes;
            for axis in 0..3 {
                origin[axis][k] = ray.origin[axis];
                shear[axis][k] = ray.shear[axis];
            }
        }
        Self {
            axes,
            shared_axes: axes.iter().all(|&lane| lane == axes[0]),
            origin: origin.map(f64x4::from_array),
            shear: shear.map(f64x4::from_array),
        }
    }

    /// [`ShearedQuad::new`] for the rays that start at `origin` and go along `direction`, lane
    /// by lane (each `[x, y, z]`): the same quad, bit for bit. Where the four share their
    /// permutation (the usual case for a bundle, which goes one way) it is found and the
    /// shears divided in lanes, three divisions of four instead of twelve of one.
    #[inline(always)]
    pub fn from_lanes(origin: [f64x4; 3], direction: [f64x4; 3]) -> Self {
        let [dx, dy, dz] = direction;
        // `kz` as `DVec3::max_position` of `|d|` picks it: the first largest.
        let (ax, ay, az) = (dx.abs(), dy.abs(), dz.abs());
        let y_wins = ay.simd_gt(ax);
        let z_wins = az.simd_gt(y_wins.select(ay, ax));
        let along_z = z_wins.select(dz, y_wins.select(dy, dx));
        let (z_bits, y_bits) = (z_wins.to_bitmask(), (y_wins & !z_wins).to_bitmask());
        let negative = along_z.simd_lt(f64x4::ZERO).to_bitmask();
        let same = |bits: u32| bits == 0 || bits == 0xF;
        if !(same(z_bits) && same(y_bits) && same(negative)) {
            let rays: [Ray; 4] =
                std::array::from_fn(|k| Ray::new(lane(&origin, k), lane(&direction, k)));
            return Self::new(&rays);
        }
        let kz = if z_bits != 0 {
            2
        } else {
            usize::from(y_bits != 0)
        };
        let axes = Axes::of(kz, negative != 0);
        let [kx, ky, _] = axes.indices();
        Self {
            axes: [axes; 4],
            shared_axes: true,
            origin,
            shear: [
                direction[kx] / along_z,
                direction[ky] / along_z,
                f64x4::ONE / along_z,
            ],
        }
    }

    /// Lane `k` as a ray of its own.
    fn ray(&self, k: usize) -> ShearedRay {
        ShearedRay {
            origin: lane(&self.origin, k),
            axes: self.axes[k],
            shear: lane(&self.shear, k),
        }
    }

    /// The lanes among `lanes` (bit `k`: lane `k`) whose ray meets the triangle within
    /// `intervals[k]`, as bits: whether [`intersect_triangle`] finds a hit for each.
    ///
    /// The four lanes are tested at once whenever they share their permutation, even for a
    /// single ray: the test costs about what one ray's costs alone, and choosing between the
    /// two by the number of rays was a branch the processor could not predict (a shadow
    /// walk's quads thin out as their rays are blocked). Testing every quad in lanes made the
    /// shadow bundles 5 % faster on the bunny and 8 % on the dragon (BENCHMARKS.md).
    #[inline(always)]
    pub fn meets(&self, lanes: u32, corners: [Vec3; 3], intervals: &[Interval; 4]) -> u32 {
        match self.shared_axes {
            true => self.test(corners, intervals) & lanes,
            false => {
                let [p0, p1, p2] = corners;
                (0..4)
                    .filter(|&k| {
                        lanes & (1 << k) != 0
                            && intersect_triangle(&self.ray(k), p0, p1, p2, intervals[k]).is_some()
                    })
                    .fold(0, |bits, k| bits | 1 << k)
            }
        }
    }
}

/// Lane `k` of vectors kept coordinate by coordinate (`[x, y, z]`).
fn lane(v: &[f64x4; 3], k: usize) -> Vec3 {
    Vec3::new(v[0].as_array()[k], v[1].as_array()[k], v[2].as_array()[k])
}

impl ShearedQuad {
    /// The lanes that meet the triangle, as bits (all four lanes tested).
    #[inline(always)]
    fn test(&self, corners: [Vec3; 3], intervals: &[Interval; 4]) -> u32 {
        match self.axes[0] {
            Axes::Yzx => self.test_in_frame::<1, 2, 0>(corners, intervals),
            Axes::Zyx => self.test_in_frame::<2, 1, 0>(corners, intervals),
            Axes::Zxy => self.test_in_frame::<2, 0, 1>(corners, intervals),
            Axes::Xzy => self.test_in_frame::<0, 2, 1>(corners, intervals),
            Axes::Xyz => self.test_in_frame::<0, 1, 2>(corners, intervals),
            Axes::Yxz => self.test_in_frame::<1, 0, 2>(corners, intervals),
        }
    }

    /// [`intersect_in_frame`] in four lanes: the same operations in the same order.
    ///
    /// Without a branch: the distance (and its division) is computed even where every lane
    /// misses on an edge, as most tests do. Skipping it then was a branch the processor
    /// could not predict well: computing it always made the shadow bundles 3 % faster on the
    /// bunny and 10 % on the dragon (BENCHMARKS.md).
    #[inline(always)]
    fn test_in_frame<const KX: usize, const KY: usize, const KZ: usize>(
        &self,
        [p0, p1, p2]: [Vec3; 3],
        intervals: &[Interval; 4],
    ) -> u32 {
        let relative = |p: Vec3, axis: usize| f64x4::splat(p[axis]) - self.origin[axis];
        let in_frame = |p: Vec3| [relative(p, KX), relative(p, KY), relative(p, KZ)];
        let edges = EdgesInLanes::of([in_frame(p0), in_frame(p1), in_frame(p2)], self.shear);
        let (determinant, t) = edges.distance(self.shear[2]);
        let min = f64x4::from(intervals.map(|interval| interval.min));
        let max = f64x4::from(intervals.map(|interval| interval.max));
        let inside = min.simd_lt(t) & t.simd_lt(max) & determinant.simd_ne(f64x4::ZERO);
        inside.to_bitmask() & !edges.straddle & 0xF
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn down(x: f64, z: f64) -> Ray {
        Ray::new(Vec3::new(x, 5.0, z), Vec3::new(0.0, -1.0, 0.0))
    }

    const P0: Vec3 = Vec3::new(0.0, 0.0, 0.0);
    const P1: Vec3 = Vec3::new(1.0, 0.0, 0.0);
    const P2: Vec3 = Vec3::new(0.0, 0.0, 1.0);

    #[test]
    fn a_ray_through_the_inside_hits_with_the_right_weights() {
        // Point (0.25, 0, 0.5) = 0.25·p0 + 0.25·p1 + 0.5·p2; from y = 5 straight down t = 5.
        let ray = ShearedRay::new(&down(0.25, 0.5));
        let hit = intersect_triangle(&ray, P0, P1, P2, Interval::POSITIVE).unwrap();
        assert_eq!(hit.t, 5.0);
        for (got, want) in hit.barycentric.iter().zip([0.25, 0.25, 0.5]) {
            assert!((got - want).abs() < 1e-15);
        }
    }

    #[test]
    fn both_windings_are_hit() {
        let ray = ShearedRay::new(&down(0.2, 0.2));
        assert!(intersect_triangle(&ray, P0, P1, P2, Interval::POSITIVE).is_some());
        assert!(intersect_triangle(&ray, P0, P2, P1, Interval::POSITIVE).is_some());
    }

    #[test]
    fn a_ray_outside_misses() {
        let ray = ShearedRay::new(&down(0.8, 0.8));
        assert_eq!(
            intersect_triangle(&ray, P0, P1, P2, Interval::POSITIVE),
            None
        );
    }

    #[test]
    fn a_ray_through_a_shared_edge_hits_one_of_the_two_triangles() {
        // The square [0,1]² split along its diagonal; rays through points of the diagonal.
        let q = Vec3::new(1.0, 0.0, 1.0);
        for i in 1..100 {
            let s = f64::from(i) / 100.0;
            let ray = ShearedRay::new(&down(s, 1.0 - s));
            let first = intersect_triangle(&ray, P0, P1, P2, Interval::POSITIVE);
            let second = intersect_triangle(&ray, P1, q, P2, Interval::POSITIVE);
            assert!(
                first.is_some() || second.is_some(),
                "slipped through at s = {s}"
            );
        }
    }

    #[test]
    fn each_permutation_keeps_the_largest_axis_last_and_the_winding() {
        // kz is last; (kx, ky) follow kz cyclically, swapped when d[kz] < 0.
        for (kz, swapped, want) in [
            (0, false, [1, 2, 0]),
            (0, true, [2, 1, 0]),
            (1, false, [2, 0, 1]),
            (1, true, [0, 2, 1]),
            (2, false, [0, 1, 2]),
            (2, true, [1, 0, 2]),
        ] {
            assert_eq!(Axes::of(kz, swapped).indices(), want);
        }
    }

    #[test]
    fn rays_along_every_axis_and_sign_hit_a_triangle_across_them() {
        // A triangle in the plane x + y + z = 1 around (1/3, 1/3, 1/3): rays from far out on
        // each axis, each sign, aimed at its centroid, hit it at the same point.
        let (p0, p1, p2) = (Vec3::X, Vec3::Y, Vec3::Z);
        let centroid = Vec3::splat(1.0 / 3.0);
        for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
            for sign in [1.0, -1.0] {
                let origin = centroid + sign * 10.0 * axis + 0.01 * Vec3::new(1.0, 2.0, 3.0);
                let ray = Ray::new(origin, (centroid - origin).normalize());
                let hit =
                    intersect_triangle(&ShearedRay::new(&ray), p0, p1, p2, Interval::POSITIVE)
                        .expect("hits");
                let point = ray.at(hit.t);
                assert!((point - centroid).length() < 1e-12, "{point} for {origin}");
            }
        }
    }

    #[test]
    fn a_degenerate_triangle_is_never_hit() {
        let ray = ShearedRay::new(&down(0.5, 0.0));
        assert_eq!(
            intersect_triangle(&ray, P0, P1, P1, Interval::POSITIVE),
            None
        );
    }

    #[test]
    fn hits_outside_the_interval_are_ignored() {
        let ray = ShearedRay::new(&down(0.2, 0.2));
        assert_eq!(
            intersect_triangle(&ray, P0, P1, P2, Interval::new(0.0, 4.0)),
            None
        );
    }

    /// Each lane of a quad's test against what its ray finds alone, for the lanes asked
    /// about (no bit for the others).
    fn assert_quad_matches_alone(rays: &[Ray], corners: [Vec3; 3], intervals: [Interval; 4]) {
        let quad = ShearedQuad::new(rays);
        let [p0, p1, p2] = corners;
        for lanes in 1..16u32 {
            let met = quad.meets(lanes, corners, &intervals);
            for (k, ray) in rays.iter().enumerate() {
                let alone = intersect_triangle(&ShearedRay::new(ray), p0, p1, p2, intervals[k]);
                let asked = lanes & (1 << k) != 0;
                assert_eq!(
                    met & (1 << k) != 0,
                    asked && alone.is_some(),
                    "lane {k} of {lanes:b}"
                );
            }
        }
    }

    #[test]
    fn four_rays_down_at_once_find_what_each_finds_alone() {
        // Inside, outside, through the edge p1–p2 and through the corner p0: one frame.
        let rays = [
            down(0.25, 0.5),
            down(0.8, 0.8),
            down(0.5, 0.5),
            down(0.0, 0.0),
        ];
        assert_quad_matches_alone(&rays, [P0, P1, P2], [Interval::POSITIVE; 4]);
        // The interval of lane 0 ends before the hit at t = 5.
        let intervals = [
            Interval::new(0.0, 4.0),
            Interval::POSITIVE,
            Interval::POSITIVE,
            Interval::POSITIVE,
        ];
        assert_quad_matches_alone(&rays, [P0, P1, P2], intervals);
    }

    #[test]
    fn four_rays_in_different_frames_still_find_what_each_finds_alone() {
        let towards = |d: Vec3| Ray::new(Vec3::new(0.2, 0.5, 0.2) - 5.0 * d, d);
        let rays = [
            towards(Vec3::new(0.0, -1.0, 0.0)),
            towards(Vec3::new(0.6, -0.8, 0.0)),
            towards(Vec3::new(0.8, -0.6, 0.0).normalize()),
            towards(Vec3::new(0.0, -0.6, -0.8)),
        ];
        let quad = ShearedQuad::new(&rays);
        assert!(!quad.shared_axes);
        assert_quad_matches_alone(&rays, [P0, P1, P2], [Interval::POSITIVE; 4]);
    }

    /// Every field of two quads, as bits.
    fn assert_same_quad(a: &ShearedQuad, b: &ShearedQuad) {
        let bits = |v: &[f64x4; 3]| v.map(|lanes| lanes.to_array().map(f64::to_bits));
        assert_eq!(a.axes, b.axes);
        assert_eq!(a.shared_axes, b.shared_axes);
        assert_eq!(bits(&a.origin), bits(&b.origin));
        assert_eq!(bits(&a.shear), bits(&b.shear));
    }

    /// [`ShearedQuad::from_lanes`] of four rays against [`ShearedQuad::new`] of them.
    fn assert_lanes_make_the_same_quad(rays: &[Ray; 4]) {
        let lanes = |of: fn(&Ray) -> Vec3| -> [f64x4; 3] {
            std::array::from_fn(|axis| f64x4::from(rays.map(|ray| of(&ray)[axis])))
        };
        let from_lanes = ShearedQuad::from_lanes(lanes(|r| r.origin), lanes(|r| r.direction));
        assert_same_quad(&from_lanes, &ShearedQuad::new(rays));
    }

    #[test]
    fn a_quad_from_lanes_is_the_quad_of_its_rays_in_every_frame_and_on_ties() {
        let from = |d: [f64; 3]| Ray::new(Vec3::new(0.1, -0.2, 0.3), Vec3::from_array(d));
        // Each axis largest, either way, all four alike: one frame (ties go to the first
        // axis, as `DVec3::max_position` takes it).
        for d in [
            [1.0, 0.2, 0.1],
            [-1.0, 0.2, 0.1],
            [0.2, 1.0, -0.1],
            [0.2, -1.0, 0.1],
            [0.1, 0.2, 1.0],
            [0.1, 0.2, -1.0],
            [0.6, 0.6, 0.1],
            [0.5, -0.5, 0.5],
        ] {
            let quad =
                ShearedQuad::from_lanes([0.1, -0.2, 0.3].map(f64x4::splat), d.map(f64x4::splat));
            assert!(quad.shared_axes);
            assert_lanes_make_the_same_quad(&[from(d); 4]);
        }
        // Lanes in different frames, or differing only in the sign along the largest axis.
        assert_lanes_make_the_same_quad(&[
            from([1.0, 0.0, 0.0]),
            from([0.0, 1.0, 0.0]),
            from([0.0, 0.0, 1.0]),
            from([0.6, 0.6, 0.1]),
        ]);
        assert_lanes_make_the_same_quad(&[
            from([0.1, 0.1, 1.0]),
            from([0.1, 0.1, 1.0]),
            from([0.1, 0.1, -1.0]),
            from([0.1, 0.1, 1.0]),
        ]);
    }

    proptest::proptest! {
        /// Bit for bit the quad `ShearedQuad::new` makes, for bundles that go one way (the
        /// shared frame) and for rays that do not.
        #[test]
        fn a_quad_from_lanes_is_the_quad_of_its_rays(
            origins in proptest::array::uniform4(proptest::array::uniform3(-2.0f64..2.0)),
            aims in proptest::array::uniform4(proptest::array::uniform3(-1.0f64..1.0)),
            spread in 0.0f64..0.2,
        ) {
            let rays = std::array::from_fn(|k| {
                let direction = Vec3::from_array(aims[k]) + Vec3::new(0.0, 0.3, 0.0);
                Ray::new(Vec3::from_array(origins[k]), direction.normalize_or(Vec3::Y))
            });
            assert_lanes_make_the_same_quad(&rays);
            // Four nearly parallel rays, as a bundle's, usually in one frame.
            let base = Vec3::from_array(aims[0]).normalize_or(Vec3::Y);
            let close = std::array::from_fn(|k| {
                let nudge = spread * Vec3::from_array(aims[k]);
                Ray::new(Vec3::from_array(origins[k]), (base + nudge).normalize_or(base))
            });
            assert_lanes_make_the_same_quad(&close);
        }

        #[test]
        fn a_quad_of_random_rays_finds_what_each_finds_alone(
            origin in proptest::array::uniform3(-2.0f64..2.0),
            aims in proptest::array::uniform4(proptest::array::uniform3(-0.6f64..0.6)),
            corners in proptest::array::uniform3(proptest::array::uniform3(-1.0f64..1.0)),
            ends in proptest::array::uniform4(0.5f64..6.0),
        ) {
            let origin = Vec3::from_array(origin) + Vec3::new(0.0, 0.0, 4.0);
            let rays = aims.map(|aim| Ray::new(origin, (Vec3::from_array(aim) - origin).normalize()));
            let corners = corners.map(Vec3::from_array);
            assert_quad_matches_alone(&rays, corners, ends.map(|end| Interval::new(0.0, end)));
            assert_quad_matches_alone(&rays[..2], corners, [Interval::POSITIVE; 4]);
        }

        /// Lane by lane, `meet_four` and an interval give what `intersect_triangle` gives,
        /// bit for bit, for triangles the ray meets, misses, or that are degenerate (a
        /// corner repeated: a zero determinant), in any of the six frames.
        #[test]
        fn one_ray_against_four_triangles_finds_what_each_finds_alone(
            origin in proptest::array::uniform3(-3.0f64..3.0),
            aim in proptest::array::uniform3(-0.6f64..0.6),
            triangles in proptest::array::uniform4(
                proptest::array::uniform3(proptest::array::uniform3(-1.0f64..1.0))
            ),
            degenerate in 0usize..5,
            lanes in 1u32..16,
            end in 0.5f64..6.0,
        ) {
            let mut triangles = triangles.map(|corners| corners.map(Vec3::from_array));
            if let Some(triangle) = triangles.get_mut(degenerate) {
                triangle[2] = triangle[0];
            }
            let origin = Vec3::from_array(origin);
            let direction = (Vec3::from_array(aim) - origin).normalize();
            let ray = ShearedRay::new(&Ray::new(origin, direction));
            let corners: [Vectors4; 3] = std::array::from_fn(|c| {
                crate::math::four_vectors(|i| triangles[i][c])
            });
            let four = ray.meet_four(&corners, lanes);
            for interval in [Interval::POSITIVE, Interval::new(0.0, end)] {
                for (i, [p0, p1, p2]) in triangles.into_iter().enumerate() {
                    if lanes & (1 << i) == 0 {
                        proptest::prop_assert_eq!(four.met & (1 << i), 0);
                        continue;
                    }
                    let in_lanes = (four.met & (1 << i) != 0 && interval.surrounds(four.t[i]))
                        .then(|| four.hit(i));
                    proptest::prop_assert_eq!(in_lanes, intersect_triangle(&ray, p0, p1, p2, interval));
                }
            }
        }
    }
}
