//! A four-wide BVH built with the binned surface area heuristic.
//!
//! The builder works on `f32` boxes (a mesh's corners are `f32`, so its triangle boxes are
//! exact; other boxes are rounded outwards), each kept next to its primitive's index so that
//! the passes over a node read memory in order. It splits nodes in two where the binned SAH
//! is cheapest, and the bins also give both children's bounds and centroid bounds, so each
//! split costs one binning pass (parallel for large nodes) and one partition pass. The binary
//! splits are collapsed into nodes of four children as they are made (no binary tree is
//! stored), and large subtrees are built in parallel, each into a piece of its own that is
//! joined to the others at the end. A node's four boxes are stored axis by axis
//! (`slabs[side][axis][child]`), so that one ray is tested against the four boxes together in
//! straight-line `f32` code the compiler vectorises.
//!
//! The far end of each slab test is widened by a few ulps (Ize, "Robust BVH Ray Traversal",
//! JCGT 2013), so that no ray that meets a primitive can miss the boxes around it.

use std::ops::Range;

use arrayvec::ArrayVec;
use glam::{Vec3A, Vec4};
use wide::{f32x8, f64x4, u32x8};

use crate::math::{Aabb, Interval, Ray, Vec3};

/// Primitives per leaf the builder aims for; larger leaves are made only when no split
/// separates the primitives.
const MAX_LEAF_SIZE: usize = 4;
/// Bins of the SAH sweep.
const BINS: usize = 16;
/// Beyond this depth of the binary tree nodes are split in half by count, which bounds the
/// depth by `MAX_DEPTH + 32` whatever the input.
const MAX_DEPTH: usize = 64;
/// Below this many primitives a subtree is built on the current thread. (4096 until
/// session 15: 1024 balances the two threads better, the bunny's load 2.0 % and the dragon's
/// 1.4 % faster, 41 and 21 alternating pairs; 256 gained nothing more.)
#[cfg(feature = "parallel")]
const PARALLEL_THRESHOLD: usize = 1024;
/// Above this many primitives a node's binning pass is split between threads.
#[cfg(feature = "parallel")]
const PARALLEL_BINNING: usize = 1 << 16;
/// Parts of up to this many primitives are partitioned through a scratch array (28 bytes
/// each: 112 KiB, below glibc's threshold for an allocation of its own).
const SCRATCH_ITEMS: usize = 4096;
/// The cost of visiting a node relative to one primitive test, for the SAH. Measured with
/// callgrind on icospheres: 2 and 3 give smaller trees (27 and 22 bytes per triangle instead
/// of 35) but 9 % and 19 % more instructions per ray.
const TRAVERSAL_COST: f32 = 1.0;
/// The `child` of a node's unused slot.
const EMPTY_SLOT: u32 = u32::MAX;

/// An axis-aligned box in `f32`, the builder's working type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Bounds32 {
    min: Vec3A,
    max: Vec3A,
}

impl Bounds32 {
    const EMPTY: Self = Self {
        min: Vec3A::INFINITY,
        max: Vec3A::NEG_INFINITY,
    };

    /// The box around three points (exact: no rounding).
    pub(crate) fn around_triangle(p0: [f32; 3], p1: [f32; 3], p2: [f32; 3]) -> Self {
        let (a, b, c) = (Vec3A::from(p0), Vec3A::from(p1), Vec3A::from(p2));
        Self {
            min: a.min(b).min(c),
            max: a.max(b).max(c),
        }
    }

    /// The smallest `f32` box holding `bounds` (rounded outwards).
    fn outward(bounds: &Aabb) -> Self {
        let down = |x: f64| {
            let y = x as f32;
            if f64::from(y) > x { y.next_down() } else { y }
        };
        let up = |x: f64| {
            let y = x as f32;
            if f64::from(y) < x { y.next_up() } else { y }
        };
        Self {
            min: Vec3A::new(down(bounds.min.x), down(bounds.min.y), down(bounds.min.z)),
            max: Vec3A::new(up(bounds.max.x), up(bounds.max.y), up(bounds.max.z)),
        }
    }

    /// The same box in `f64` (exact).
    pub(crate) fn to_aabb(self) -> Aabb {
        Aabb {
            min: self.min.as_dvec3(),
            max: self.max.as_dvec3(),
        }
    }

    #[inline(always)]
    fn union(self, other: Self) -> Self {
        Self {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    #[inline(always)]
    fn including(self, p: Vec3A) -> Self {
        Self {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// Twice the centroid: the builder only compares centroids, so the halving is skipped.
    #[inline(always)]
    fn doubled_centroid(&self) -> Vec3A {
        self.min + self.max
    }

    /// Half the surface area (0 for an empty box): the SAH only compares areas.
    #[inline(always)]
    fn half_area(&self) -> f32 {
        let d = (self.max - self.min).max(Vec3A::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    }
}

/// A node of four children, boxes stored axis by axis: `slabs[0][axis][child]` is the
/// lower bound, `slabs[1][axis][child]` the upper one (indexed by side, so that a ray picks
/// its near and far sides by index instead of by a branch per axis).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
struct Node {
    slabs: [[Vec4; 3]; 2],
    /// Inner child: its node index. Leaf child: its first primitive. Unused: `EMPTY_SLOT`.
    child: [u32; 4],
    /// Leaf child: its number of primitives (> 0). Inner or unused: 0.
    count: [u32; 4],
}

/// A node where the walks of a bundle of rays may start ([`Bvh::entry`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Entry(u32);

impl Entry {
    /// The root: where any ray may start.
    pub const ROOT: Self = Self(0);
}

impl Node {
    /// The box of child `slot`.
    fn child_bounds(&self, slot: usize) -> Aabb {
        let [low, high] = &self.slabs;
        Bounds32 {
            min: Vec3A::new(low[0][slot], low[1][slot], low[2][slot]),
            max: Vec3A::new(high[0][slot], high[1][slot], high[2][slot]),
        }
        .to_aabb()
    }

    /// A bit mask of the slots that hold leaves (bit `i`: slot `i`).
    #[inline(always)]
    fn leaf_slots(&self) -> u32 {
        (0..4).fold(0, |mask, slot| {
            mask | (u32::from(self.count[slot] > 0) << slot)
        })
    }

    /// No children: empty boxes, which every ray misses.
    const EMPTY: Self = Self {
        slabs: [[Vec4::INFINITY; 3], [Vec4::NEG_INFINITY; 3]],
        child: [EMPTY_SLOT; 4],
        count: [0; 4],
    };
}

/// A four-wide bounding volume hierarchy over primitives numbered `0..n` in the build's order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bvh {
    nodes: Vec<Node>,
}

/// A ray prepared for box tests: `f32` origin and reciprocal direction, the latter also
/// widened for the far sides, and the slack that the origin's rounding calls for.
#[derive(Clone, Copy, Debug)]
struct BvhRay {
    origin: [f32; 3],
    inverse_direction: [f32; 3],
    widened_inverse: [f32; 3],
    /// `2δ`, with `δ` at least `max |õ − o|·|1/d|` over the axes: how much later than the
    /// rounded origin `õ` says each box's exit (and the interval's end) is taken to be, so
    /// that the box tests keep every box the ray itself meets.
    ///
    /// Why: the distances to the planes `x = p` are `(p − o)/d` for the ray's own origin
    /// but `(p − õ)/d` for the rounded one, which moves them all by `s = (õ − o)/d`.
    /// `WIDEN` covers the rounding of the arithmetic, not this. A box is met when its latest
    /// entry is no later than its earliest exit and the interval's end, and its earliest
    /// exit no earlier than the interval's start; shifting each axis' entry and exit by its
    /// own `s`, at most `δ`, moves those tests by at most `2δ`, so adding `2δ` to the exits
    /// and to the interval's end keeps every box the ray meets. Far from the coordinates'
    /// origin `õ − o` is large: a shadow ray from 1,054 units away was rounded 5.8e-5 up,
    /// which moved its entry into a sphere's box 1.9e-4 later, past the end of its
    /// interval, and it missed the sphere.
    ///
    /// `|õ − o|` is bounded by half the spacing of `f32`s at `õ` ([`rounding_bound`]),
    /// found from `õ` alone in `f32`, eight lanes at a time in a bundle. An axis the ray does
    /// not move along in `f32` (`1/d` infinite) adds nothing: its slab is all in or all out,
    /// and rounding to nearest never moves `o` across an `f32` side, only onto one, where
    /// `0·∞` leaves the axis unconstrained. The bound and `δ` are at least
    /// `f32::MIN_POSITIVE`, never subnormal: arithmetic on a subnormal takes a microcode
    /// assist (with a least bound of `2^-149`, the bunny's primary rays one at a time, from a
    /// camera at `x = 0`, were 19–22 % slower for the one subnormal product each).
    ///
    /// The exits take it in the instruction of their product where the CPU has FMA, and
    /// the interval's end when that changes, so the test itself is no longer; preparing the
    /// rays costs a few instructions more (BENCHMARKS.md).
    slack: f32,
    negative: [bool; 3],
}

impl BvhRay {
    fn new(ray: &Ray) -> Self {
        let inverse = ray.direction.recip();
        let inverse_f32 = inverse.as_vec3();
        let origin = ray.origin.as_vec3();
        Self {
            origin: origin.to_array(),
            inverse_direction: inverse_f32.to_array(),
            widened_inverse: (inverse_f32 * WIDEN).to_array(),
            slack: (0..3)
                .map(|axis| {
                    let inverse = inverse_f32[axis];
                    let shift = rounding_bound(origin[axis]) * inverse.abs();
                    if inverse.is_finite() { shift } else { 0.0 }
                })
                .fold(f32::MIN_POSITIVE, f32::max)
                * SLACK_PAD,
            // From the reciprocal, not the direction: −0.0 has a reciprocal of −∞.
            negative: [inverse.x < 0.0, inverse.y < 0.0, inverse.z < 0.0],
        }
    }

    /// `t_max` (an `f32` bound on the ray's interval) with the ray's slack added: the bound
    /// to pass to [`BvhRay::enter`] and to test entry distances against.
    #[inline(always)]
    fn far_bound(&self, t_max: f32) -> f32 {
        // Rounded to nearest: an `f32` no later than the sum is no later than its rounding.
        t_max + self.slack
    }

    /// The entry distances of the ray into the node's four boxes, and a bit mask of those
    /// it meets within `(t_min, t_max)` (bit `i`: child `i`), where `t_max` is a
    /// [`BvhRay::far_bound`]. Each exit distance takes the slack too (see
    /// [`BvhRay::slack`]).
    #[inline(always)]
    fn enter(&self, node: &Node, t_min: f32, t_max: f32) -> (Vec4, u32) {
        let mut near = Vec4::splat(t_min);
        let mut far = Vec4::splat(t_max);
        for axis in 0..3 {
            // A ray going down an axis meets the upper side first.
            let near_side = usize::from(self.negative[axis]);
            let far_side = usize::from(!self.negative[axis]);
            let (low, high) = (node.slabs[near_side][axis], node.slabs[far_side][axis]);
            let origin = Vec4::splat(self.origin[axis]);
            let inverse = Vec4::splat(self.inverse_direction[axis]);
            let widened = Vec4::splat(self.widened_inverse[axis]);
            let t_low = (low - origin) * inverse;
            let t_high = times_plus(high - origin, widened, Vec4::splat(self.slack));
            // 0·∞ on a slab boundary is NaN. With the new value first, `max`/`min` keep the
            // old bound for NaN (`f32::max` ignores NaN, and SSE's `maxps` returns its second
            // operand), which leaves that axis unconstrained: conservative.
            near = t_low.max(near);
            far = t_high.min(far);
        }
        (near, near.cmple(far).bitmask())
    }
}

/// `2·(1 + 2^-17)`: twice `δ`, padded for the rounding of `1/d` and of `δ`'s two products,
/// and for the slab arithmetic's own relative error on it (see [`BvhRay::slack`]).
const SLACK_PAD: f32 = 2.0 * (1.0 + 1.0 / 131072.0);

/// At least `|õ − o|` for any `f64` `o` that rounds to the `f32` `rounded` = `õ`: half the
/// spacing of `f32`s above `|õ|`, `2^(E − 24)` for `|õ|` in `[2^E, 2^(E + 1))` (below a
/// power of two the spacing halves, so the bound holds on both sides), and at least
/// `f32::MIN_POSITIVE`, which also covers the subnormals (spacing `2^-149`).
#[inline(always)]
fn rounding_bound(rounded: f32) -> f32 {
    let power_of_two = f32::from_bits(rounded.to_bits() & EXPONENT_BITS);
    (power_of_two * HALF_SPACING).max(LEAST_F32)
}

/// [`rounding_bound`] for eight values at once, with the same operations.
#[inline(always)]
fn rounding_bounds(rounded: f32x8) -> f32x8 {
    let power_of_two = f32x8::from_bits(rounded.to_bits() & u32x8::splat(EXPONENT_BITS));
    (power_of_two * f32x8::splat(HALF_SPACING)).max(f32x8::splat(LEAST_F32))
}

const EXPONENT_BITS: u32 = 0x7F80_0000;
/// `2^-24`: half an `f32`'s spacing, relative to the power of two below it.
const HALF_SPACING: f32 = 1.0 / 16_777_216.0;
/// The least bound: the least normal `f32`.
const LEAST_F32: f32 = f32::MIN_POSITIVE;

/// `a·b + c`: one fused instruction where the CPU has FMA, else a product and a sum (never
/// a call to `fmaf`). Either keeps the box tests conservative: `WIDEN` allows for the
/// product's rounding (which the fused form skips), and an `f32` no later than the exact sum
/// is no later than the sum rounded to nearest.
#[inline(always)]
fn times_plus(a: Vec4, b: Vec4, c: Vec4) -> Vec4 {
    #[cfg(target_feature = "fma")]
    let sum = a.mul_add(b, c);
    #[cfg(not(target_feature = "fma"))]
    let sum = a * b + c;
    sum
}

/// 1 + 2γ(3) for `f32`, by which a ray's far slab distances are widened: it covers the
/// rounding of the three operations of each slab. It multiplies the reciprocal once per ray
/// instead of each far distance: the far distance then takes the same four roundings as
/// `(high − o)·(1/d)·W`, with the same bound.
const WIDEN: f32 = 1.0 + 2.0 * 3.0 * f32::EPSILON * 0.5;

/// The most rays in a [`BundleRays`].
pub const BUNDLE: usize = 64;

/// The rays of a bundle prepared for [`Bvh::closest_hits`]: ray `8g + k` is lane `k` of
/// group `g`. They all go the same way along each axis (or not at all), so that one choice
/// of a box's near and far sides serves every lane.
#[derive(Clone, Debug)]
pub struct BundleRays {
    len: usize,
    groups: [RayGroup; BUNDLE / GROUP],
    negative: [bool; 3],
    /// The first ray's direction, for the order of a node's children.
    direction: Vec4,
}

/// Rays per SIMD value of a bundle's box tests: eight `f32` lanes, one AVX register.
const GROUP: usize = 8;

/// Up to [`BUNDLE`] rays, coordinate by coordinate, as ray packets keep them: ray `k` starts
/// at `(origin[0][k], origin[1][k], origin[2][k])` and goes along `direction[·][k]`.
#[derive(Clone, Copy, Debug)]
pub struct RayLanes<'a> {
    /// The origins' `x`, `y` and `z`.
    pub origin: [&'a [f64; BUNDLE]; 3],
    /// The directions' `x`, `y` and `z`.
    pub direction: [&'a [f64; BUNDLE]; 3],
}

impl RayLanes<'_> {
    /// Ray `k`.
    #[inline(always)]
    pub fn ray(&self, k: usize) -> Ray {
        let [ox, oy, oz] = self.origin;
        let [dx, dy, dz] = self.direction;
        Ray::new(
            Vec3::new(ox[k], oy[k], oz[k]),
            Vec3::new(dx[k], dy[k], dz[k]),
        )
    }
}

/// A slice of rays copied into [`RayLanes`]' layout.
#[derive(Clone, Debug)]
pub struct RayArrays {
    origin: [[f64; BUNDLE]; 3],
    direction: [[f64; BUNDLE]; 3],
}

impl RayArrays {
    /// The first [`BUNDLE`] of `rays` (lanes past them are zero).
    pub fn of(rays: &[Ray]) -> Self {
        let mut arrays = Self {
            origin: [[0.0; BUNDLE]; 3],
            direction: [[0.0; BUNDLE]; 3],
        };
        let [ox, oy, oz] = &mut arrays.origin;
        let [dx, dy, dz] = &mut arrays.direction;
        for (k, ray) in rays.iter().take(BUNDLE).enumerate() {
            (ox[k], oy[k], oz[k]) = (ray.origin.x, ray.origin.y, ray.origin.z);
            (dx[k], dy[k], dz[k]) = (ray.direction.x, ray.direction.y, ray.direction.z);
        }
        arrays
    }

    /// The rays as lanes.
    pub fn lanes(&self) -> RayLanes<'_> {
        let [ox, oy, oz] = &self.origin;
        let [dx, dy, dz] = &self.direction;
        RayLanes {
            origin: [ox, oy, oz],
            direction: [dx, dy, dz],
        }
    }
}

/// Eight rays' [`BvhRay`]s, coordinate by coordinate.
#[derive(Clone, Copy, Debug, Default)]
struct RayGroup {
    origin: [f32x8; 3],
    inverse_direction: [f32x8; 3],
    widened_inverse: [f32x8; 3],
    slack: f32x8,
}

impl RayGroup {
    /// Rays `8g..8g + 8` of `rays` prepared as [`BvhRay::new`] prepares one ray (the `f64`
    /// reciprocal, then rounded to `f32`), with a bit mask per axis of the rays whose
    /// reciprocal is negative (bit `k`: ray `8g + k`).
    #[inline(always)]
    fn of(rays: &RayLanes, g: usize) -> (Self, [u8; 3]) {
        let lanes = GROUP * g..GROUP * g + GROUP;
        let mut group = Self::default();
        // Each lane's `δ` (see [`BvhRay::slack`]), the most over the axes.
        let mut shifts = f32x8::splat(f32::MIN_POSITIVE);
        let below_zero = std::array::from_fn(|axis| {
            let origin = &rays.origin[axis][lanes.clone()];
            let direction = &rays.direction[axis][lanes.clone()];
            let inverse: [f64; GROUP] = std::array::from_fn(|k| direction[k].recip());
            let negative_half = |half: usize| {
                let four: [f64; 4] = std::array::from_fn(|k| inverse[4 * half + k]);
                f64x4::from(four).simd_lt(f64x4::ZERO).to_bitmask() as u8
            };
            let rounded = f32x8::from_array(std::array::from_fn(|k| origin[k] as f32));
            let inverse = f32x8::from_array(inverse.map(|inverse| inverse as f32));
            let shift = rounding_bounds(rounded) * inverse.abs();
            shifts = shifts.max(inverse.is_finite().select(shift, f32x8::ZERO));
            group.origin[axis] = rounded;
            group.inverse_direction[axis] = inverse;
            group.widened_inverse[axis] = inverse * f32x8::splat(WIDEN);
            negative_half(0) | negative_half(1) << 4
        });
        group.slack = shifts * f32x8::splat(SLACK_PAD);
        (group, below_zero)
    }
}

impl BundleRays {
    /// The bundle of `rays` (at most [`BUNDLE`]; the rest are left out), or `None` when two
    /// of them go opposite ways along an axis.
    pub fn new(rays: &[Ray]) -> Option<Self> {
        let len = rays.len().min(BUNDLE);
        Self::from_lanes(&RayArrays::of(rays).lanes(), first_bits(len))
    }

    /// The bundle of the rays of `rays` whose bits are set in `lanes` (bit `k`: ray `k`), or
    /// `None` when none is, or when two of them go opposite ways along an axis. The other
    /// lanes keep their place, and are never asked about.
    pub fn from_lanes(rays: &RayLanes, lanes: u64) -> Option<Self> {
        if lanes == 0 {
            return None;
        }
        let first = rays.ray(lanes.trailing_zeros() as usize);
        let negative = BvhRay::new(&first).negative;
        // Every group is prepared, lanes outside `lanes` too (their values are never read):
        // straight-line code over whole groups is cheaper than skipping the empty ones.
        let mut going_down = [0u64; 3];
        let groups = std::array::from_fn(|g| {
            let (group, below_zero) = RayGroup::of(rays, g);
            for (axis, bits) in going_down.iter_mut().enumerate() {
                *bits |= u64::from(below_zero[axis]) << (GROUP * g);
            }
            group
        });
        let same_way = (0..3).all(|axis| {
            let expected = if negative[axis] { lanes } else { 0 };
            going_down[axis] & lanes == expected
        });
        same_way.then(|| Self {
            len: (BUNDLE - lanes.leading_zeros() as usize),
            groups,
            negative,
            direction: first.direction.as_vec3().extend(0.0),
        })
    }

    /// Ray `k`'s `t_max` with its slack added, as [`BvhRay::far_bound`].
    #[inline(always)]
    fn far_bound(&self, k: usize, t_max: f32) -> f32 {
        t_max + self.groups[k / GROUP].slack.as_array()[k % GROUP]
    }

    /// For each of the node's four children, the rays among `mask` whose box tests pass
    /// (bit `k`: ray `k`): [`BvhRay::enter`] in lanes of rays instead of lanes of children.
    #[inline(always)]
    fn meet(
        &self,
        node: &Node,
        t_min: &[f32; BUNDLE],
        bounds: &[f32; BUNDLE],
        mask: u64,
    ) -> [u64; 4] {
        let mut met = [0u64; 4];
        for (slot, met) in met.iter_mut().enumerate() {
            if node.child[slot] == EMPTY_SLOT {
                continue;
            }
            let side = |side: usize, axis: usize| f32x8::splat(node.slabs[side][axis][slot]);
            let low = std::array::from_fn::<f32x8, 3, _>(|axis| {
                side(usize::from(self.negative[axis]), axis)
            });
            let high = std::array::from_fn::<f32x8, 3, _>(|axis| {
                side(usize::from(!self.negative[axis]), axis)
            });
            for (g, group) in self.groups.iter().enumerate() {
                let lanes = (mask >> (GROUP * g)) & 0xFF;
                if lanes == 0 {
                    continue;
                }
                let mut near = lanes_of(t_min, g);
                let mut far = lanes_of(bounds, g);
                for axis in 0..3 {
                    let t_low = (low[axis] - group.origin[axis]) * group.inverse_direction[axis];
                    let t_high = (high[axis] - group.origin[axis])
                        .mul_add(group.widened_inverse[axis], group.slack);
                    near = max_keeping_on_nan(near, t_low);
                    far = min_keeping_on_nan(far, t_high);
                }
                let passed = u64::from(near.simd_le(far).to_bitmask() as u8);
                *met |= (passed & lanes) << (GROUP * g);
            }
        }
        met
    }

    /// The distances of the node's children's box centres along the first ray's direction
    /// (twice them, less a constant: enough to order them).
    #[inline(always)]
    fn along(&self, node: &Node) -> [f32; 4] {
        let [low, high] = &node.slabs;
        let d = self.direction;
        let key = (low[0] + high[0]) * d.x + (low[1] + high[1]) * d.y + (low[2] + high[2]) * d.z;
        key.to_array()
    }
}

/// Something to visit: a node (`count == 0`) or a leaf's range of primitives, with the
/// distance at which the ray enters its box.
#[derive(Clone, Copy, Debug, Default)]
struct Visit {
    child: u32,
    count: u32,
    near: f32,
}

/// The traversal stack: a fixed array for the usual depths, a vector beyond (never needed by
/// trees of ordinary depth, but a deep tree must not lose hits). The fixed part is an
/// `ArrayVec`, which leaves its slots uninitialised until they are pushed: zeroing a plain
/// array for every ray was a `memset` call per traversal (3 % of a bunny render).
struct Stack<T = Visit, const N: usize = 24> {
    fixed: ArrayVec<T, N>,
    spill: Vec<T>,
}

impl<T, const N: usize> Stack<T, N> {
    #[inline(always)]
    fn new() -> Self {
        Self {
            fixed: ArrayVec::new(),
            spill: Vec::new(),
        }
    }

    #[inline(always)]
    fn push(&mut self, visit: T) {
        if let Err(full) = self.fixed.try_push(visit) {
            self.spill.push(full.element());
        }
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<T> {
        // Spilled visits were pushed last, so they are popped first.
        self.spill.pop().or_else(|| self.fixed.pop())
    }
}

/// A ray's closest hit so far in a walk of [`Bvh::closest_hits`], to which the test of a
/// leaf offers the hits it finds.
#[derive(Clone, Copy, Debug)]
pub struct ClosestSoFar {
    /// The ray's interval, ending at the closest hit so far.
    range: Interval,
    /// The closest hit so far: its primitive and `t`.
    hit: Option<(usize, f64)>,
}

impl ClosestSoFar {
    const NONE: Self = Self {
        range: Interval::new(0.0, 0.0),
        hit: None,
    };

    /// The interval in which a hit on `primitive` is the closest so far, the interval to
    /// test `primitive` with: up to the closest hit's `t`, and one ulp beyond it when
    /// `primitive` comes first in the build's order, so that a tie goes to the first.
    #[inline(always)]
    pub fn interval_for(&self, primitive: usize) -> Interval {
        tie_breaking(self.range, self.hit, primitive)
    }

    /// Makes the hit on `primitive` at `t`, which lies in `self.interval_for(primitive)`,
    /// the closest so far.
    #[inline(always)]
    pub fn take(&mut self, primitive: usize, t: f64) {
        self.range.max = t;
        self.hit = Some((primitive, t));
    }
}

/// The interval to test `primitive` with, `range` ending at the closest hit so far: one ulp
/// longer when `primitive` comes before that hit's in the build's order, so that a hit at
/// the same `t` takes its place. (A leaf visited later may hold a primitive that comes
/// earlier: the walk's order is not the build's.)
#[inline(always)]
fn tie_breaking(range: Interval, closest: Option<(usize, f64)>, primitive: usize) -> Interval {
    match closest {
        Some((first, _)) if primitive < first => Interval::new(range.min, range.max.next_up()),
        _ => range,
    }
}

/// The bound a box's entry distance is compared with when the closest hit so far is at `t`:
/// `t` rounded up to an `f32` and a few ulps more. An entry distance is rounded too, and a
/// box entered exactly at `t` (a corner or an edge of its triangles, where a ray may meet
/// several at once) must not be cut off by that rounding: one of its triangles may tie.
#[inline(always)]
fn pruning_bound(t: f64) -> f32 {
    /// `1 + 2^-20`: some eight ulps of `f32`.
    const SLACK: f32 = 1.0 + 1.0 / 1048576.0;
    up(t) * SLACK
}

/// The bundle's intervals as `f32` bounds, one lane per ray: each near end rounded down,
/// each far end by `far` as a [`BundleRays::far_bound`] (lanes past the bundle's rays are
/// empty).
fn bounds_in_lanes(
    rays: &BundleRays,
    intervals: &[Interval],
    far: impl Fn(f64) -> f32,
) -> ([f32; BUNDLE], [f32; BUNDLE]) {
    let mut near_ends = [0.0f32; BUNDLE];
    let mut far_ends = [f32::NEG_INFINITY; BUNDLE];
    for (k, interval) in intervals.iter().enumerate().take(BUNDLE) {
        near_ends[k] = down(interval.min);
        far_ends[k] = far(interval.max);
    }
    for (g, group) in rays.groups.iter().enumerate() {
        // Rounded to nearest, as in `BvhRay::far_bound`.
        let padded = lanes_of(&far_ends, g) + group.slack;
        far_ends[GROUP * g..GROUP * g + GROUP].copy_from_slice(&padded.to_array());
    }
    (near_ends, far_ends)
}

/// The mask of the first `len` rays of a bundle (`len ≤ 64`).
pub(crate) fn first_bits(len: usize) -> u64 {
    if len >= BUNDLE {
        u64::MAX
    } else {
        (1u64 << len) - 1
    }
}

/// Rays per group of a bundle's primitive tests: four `f64` lanes.
pub const QUAD: usize = 4;

/// The quads of a bundle that hold rays of `mask`, each with its rays as bits (bit `k`: ray
/// `4q + k`), in order.
#[inline(always)]
pub fn quads_of(mask: u64) -> impl Iterator<Item = (usize, u32)> {
    let mut rest = mask;
    std::iter::from_fn(move || {
        if rest == 0 {
            return None;
        }
        let q = rest.trailing_zeros() as usize / QUAD;
        let lanes = ((rest >> (QUAD * q)) & 0xF) as u32;
        rest &= !(0xF << (QUAD * q));
        Some((q, lanes))
    })
}

/// Lanes `8g..8g + 8` of a bundle's per-ray bounds.
#[inline(always)]
fn lanes_of(values: &[f32; BUNDLE], g: usize) -> f32x8 {
    let mut lanes = [0.0; GROUP];
    lanes.copy_from_slice(&values[GROUP * g..GROUP * g + GROUP]);
    f32x8::from_array(lanes)
}

/// `max(old, new)`, keeping `old` where `new` is NaN (`0·∞` on a slab boundary), which
/// leaves that axis unconstrained: conservative. With SSE or AVX one `maxps` does it, as it
/// returns its second operand when either is NaN.
#[inline(always)]
fn max_keeping_on_nan(old: f32x8, new: f32x8) -> f32x8 {
    #[cfg(target_feature = "sse")]
    let kept = new.fast_max(old);
    #[cfg(not(target_feature = "sse"))]
    let kept = old.max(new);
    kept
}

/// `min(old, new)`, keeping `old` where `new` is NaN, as [`max_keeping_on_nan`].
#[inline(always)]
fn min_keeping_on_nan(old: f32x8, new: f32x8) -> f32x8 {
    #[cfg(target_feature = "sse")]
    let kept = new.fast_min(old);
    #[cfg(not(target_feature = "sse"))]
    let kept = old.min(new);
    kept
}

/// `x` rounded up to an `f32`, so that an `f32` comparison against it never cuts off a
/// distance the `f64` interval still holds.
///
/// Without a branch, so that the loops over a bundle's lanes vectorise. Where rounding to
/// nearest fell below `x`, the step up is one unit of the bits: up for `y ≥ +0`, down for
/// `y < 0`, as `f32::next_up` takes it (`y` is then never −0, NaN or +∞).
#[inline(always)]
fn up(x: f64) -> f32 {
    let y = x as f32;
    let step = if y.is_sign_negative() { -1 } else { 1 };
    let next_up = f32::from_bits(y.to_bits().wrapping_add_signed(step));
    if f64::from(y) < x { next_up } else { y }
}

/// `x` rounded down to an `f32`, as [`up`] without a branch (`y` is then never +0, NaN or
/// −∞).
#[inline(always)]
fn down(x: f64) -> f32 {
    let y = x as f32;
    let step = if y.is_sign_negative() { 1 } else { -1 };
    let next_down = f32::from_bits(y.to_bits().wrapping_add_signed(step));
    if f64::from(y) > x { next_down } else { y }
}

impl Bvh {
    /// Builds the hierarchy over `boxes` and returns it with the order of the primitives:
    /// leaf ranges index `order`, so callers store their primitives in that order
    /// (`permuted[i] = original[order[i]]`).
    pub fn build(boxes: &[Aabb]) -> (Self, Vec<u32>) {
        Self::build_f32(boxes.len(), |i| Bounds32::outward(&boxes[i]))
    }

    /// [`Bvh::build`] over `count` boxes already in `f32`, `bounds_of(i)` the box of
    /// primitive `i`, so that the caller need not hold them all while the builder holds its
    /// own copy (made in parallel).
    pub(crate) fn build_f32(
        count: usize,
        bounds_of: impl Fn(usize) -> Bounds32 + Sync,
    ) -> (Self, Vec<u32>) {
        let item = |index: usize| Item::new(index as u32, bounds_of(index));
        #[cfg(feature = "parallel")]
        let mut items: Vec<Item> = {
            use rayon::prelude::*;
            (0..count).into_par_iter().map(item).collect()
        };
        #[cfg(not(feature = "parallel"))]
        let mut items: Vec<Item> = (0..count).map(item).collect();
        if items.is_empty() {
            return (Self::default(), Vec::new());
        }
        let Bin {
            bounds, centroids, ..
        } = bin_one(&items);
        let builder = Builder {
            traversal_cost: TRAVERSAL_COST,
            placed: Placed::new(items.len()),
        };
        let task = Task {
            first: 0,
            bounds,
            centroids,
            depth: 0,
        };
        let root = builder.part(&items, task);
        let mut piece = Piece::default();
        builder.node(&mut items, &root, &mut piece);
        #[cfg(feature = "parallel")]
        let order = {
            use rayon::prelude::*;
            items.par_iter().map(|item| item.index).collect()
        };
        #[cfg(not(feature = "parallel"))]
        let order = items.iter().map(|item| item.index).collect();
        drop(items);
        (
            Self {
                nodes: builder.placed.finish(piece),
            },
            order,
        )
    }

    /// True when the hierarchy holds nothing.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Bytes of the node array.
    pub fn bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>()
    }

    /// The number of (four-wide) nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The box around every primitive: the union of the root's children (exact, since each
    /// box is the exact union of its primitives' `f32` boxes). Empty for an empty hierarchy.
    pub fn bounds(&self) -> Aabb {
        let Some(root) = self.nodes.first() else {
            return Aabb::EMPTY;
        };
        let [low, high] = &root.slabs;
        let min = Vec3A::new(
            low[0].min_element(),
            low[1].min_element(),
            low[2].min_element(),
        );
        let max = Vec3A::new(
            high[0].max_element(),
            high[1].max_element(),
            high[2].max_element(),
        );
        Bounds32 { min, max }.to_aabb()
    }

    /// The closest primitive `ray` meets with `t` in `interval`; of several met at the same
    /// `t`, the first in the build's order (as [`closest_hit_brute_force`] finds it), so
    /// the answer does not depend on the order the walk visits the leaves in.
    ///
    /// `intersect(i, interval)` tests primitive `i` (in the build's order) and returns its
    /// `t` if it is inside the (shrinking) interval; a `Some` it returns is the closest so far,
    /// so a caller that keeps extra data of each `Some` keeps that of the closest hit.
    #[inline]
    pub fn closest_hit<F>(
        &self,
        ray: &Ray,
        interval: Interval,
        intersect: F,
    ) -> Option<(usize, f64)>
    where
        F: FnMut(usize, Interval) -> Option<f64>,
    {
        self.closest_hit_from(Entry::ROOT, ray, interval, intersect)
    }

    /// [`Bvh::closest_hit`] for a ray of a bundle whose [`Bvh::entry`] is `entry`: the same
    /// answer, ties included, without the walk down to `entry`.
    #[inline]
    pub fn closest_hit_from<F>(
        &self,
        entry: Entry,
        ray: &Ray,
        interval: Interval,
        mut intersect: F,
    ) -> Option<(usize, f64)>
    where
        F: FnMut(usize, Interval) -> Option<f64>,
    {
        if self.nodes.is_empty() {
            return None;
        }
        let bvh_ray = BvhRay::new(ray);
        let mut range = interval;
        let t_min = down(range.min);
        let mut t_max = bvh_ray.far_bound(pruning_bound(range.max));
        let mut closest = None;
        let mut stack: Stack = Stack::new();
        let mut visit = Visit {
            child: entry.0,
            count: 0,
            near: 0.0,
        };
        loop {
            if visit.count > 0 {
                let first = visit.child as usize;
                for primitive in first..first + visit.count as usize {
                    if let Some(t) = intersect(primitive, tie_breaking(range, closest, primitive)) {
                        range.max = t;
                        t_max = bvh_ray.far_bound(pruning_bound(t));
                        closest = Some((primitive, t));
                    }
                }
            } else {
                let node = &self.nodes[visit.child as usize];
                let (near, mut hit) = bvh_ray.enter(node, t_min, t_max);
                if hit != 0 && hit & (hit - 1) == 0 {
                    // One child met (the usual case): nothing to sort.
                    let child = hit.trailing_zeros() as usize;
                    visit = Visit {
                        child: node.child[child],
                        count: node.count[child],
                        near: near[child],
                    };
                    continue;
                }
                // The children met, farthest first, so that the nearest is visited next.
                let mut met = [Visit::default(); 4];
                let mut count = 0;
                while hit != 0 {
                    let child = hit.trailing_zeros() as usize;
                    hit &= hit - 1;
                    let mut at = count;
                    while at > 0 && met[at - 1].near < near[child] {
                        met[at] = met[at - 1];
                        at -= 1;
                    }
                    met[at] = Visit {
                        child: node.child[child],
                        count: node.count[child],
                        near: near[child],
                    };
                    count += 1;
                }
                if count > 0 {
                    for &far in &met[..count - 1] {
                        stack.push(far);
                    }
                    visit = met[count - 1];
                    continue;
                }
            }
            // The next box still in front of the closest hit.
            loop {
                match stack.pop() {
                    None => return closest,
                    Some(next) if next.near <= t_max => {
                        visit = next;
                        break;
                    }
                    Some(_) => {}
                }
            }
        }
    }

    /// Where the rays of a bundle can start their walk: the deepest node below which every
    /// primitive they may meet lies, found by going down from the root while exactly one
    /// child's box (an inner node's) passes `may_meet`, a test that must keep every box some
    /// ray of the bundle meets. Every ray of the bundle walks from there just as from the
    /// root: above it, a ray's box tests can pass only that child, or a box it does not
    /// really meet (the test's own rounding), whose primitives it then cannot hit either.
    pub fn entry(&self, may_meet: impl Fn(&Aabb) -> bool) -> Entry {
        let mut entry = Entry::ROOT;
        while let Some(node) = self.nodes.get(entry.0 as usize) {
            let mut met = (0..4).filter(|&slot| {
                node.child[slot] != EMPTY_SLOT && may_meet(&node.child_bounds(slot))
            });
            match (met.next(), met.next()) {
                (Some(slot), None) if node.count[slot] == 0 => entry = Entry(node.child[slot]),
                _ => return entry,
            }
        }
        entry
    }

    /// [`Bvh::closest_hit_from`] for every ray of a bundle at once (`closest[k]` is ray
    /// `k`'s answer), with each node's boxes tested against four rays at a time. The answers
    /// are the same, ties included: both walks give the closest primitive, and of several at
    /// the same `t` the first in the build's order.
    ///
    /// The rays walk the tree together. At a node, each child's box is tested against the
    /// rays still looking there, eight in one SIMD value, with the arithmetic of the one-ray
    /// walk (so each ray meets the boxes it meets alone); the children met by any ray are
    /// visited, nearest first along the first ray, each with the rays that met it, and a
    /// leaf's primitives are tested for those rays. A ray's answer is the closest of the
    /// primitives it is tested against, ties to the first in the build's order: what the
    /// one-ray walk finds, whichever order the leaves come in.
    ///
    /// `test_leaf(rays, primitives, so_far)` tests the leaf's `primitives` for each ray `k`
    /// whose bit is set in `rays`, in order, offering each hit to `so_far[k]`
    /// ([`ClosestSoFar`]) as `intersect` would return it to [`Bvh::closest_hit`];
    /// `intervals[k]` is ray `k`'s interval.
    pub fn closest_hits<F>(
        &self,
        entry: Entry,
        rays: &BundleRays,
        intervals: &[Interval],
        closest: &mut [Option<(usize, f64)>],
        mut test_leaf: F,
    ) where
        F: FnMut(u64, Range<usize>, &mut [ClosestSoFar; BUNDLE]),
    {
        let len = rays.len.min(intervals.len()).min(closest.len());
        closest[..len].fill(None);
        if self.nodes.is_empty() || len == 0 {
            return;
        }
        let mut so_far = [ClosestSoFar::NONE; BUNDLE];
        for (ray, &interval) in so_far.iter_mut().zip(&intervals[..len]) {
            ray.range = interval;
        }
        // Each ray's bounds as `f32`, in lanes: the near end and the pruning bound.
        let (t_min, mut bounds) = bounds_in_lanes(rays, &intervals[..len], pruning_bound);
        let all = first_bits(len);
        // A node and the rays that go there.
        let mut stack: Stack<(u32, u64), 48> = Stack::new();
        let mut visit = Some((entry.0, all));
        while let Some((index, mask)) = visit.take().or_else(|| stack.pop()) {
            let node = &self.nodes[index as usize];
            let met = rays.meet(node, &t_min, &bounds, mask);
            // Nearest first along the first ray: the children by the distance of their
            // boxes' centres along its direction.
            let mut order = [0usize, 1, 2, 3];
            if met.iter().filter(|&&rays_met| rays_met != 0).count() > 1 {
                let key = rays.along(node);
                order.sort_unstable_by(|&a, &b| key[a].total_cmp(&key[b]));
            }
            let mut inner: ArrayVec<(u32, u64), 4> = ArrayVec::new();
            for slot in order {
                let rays_met = met[slot];
                if rays_met == 0 {
                    continue;
                }
                if node.count[slot] == 0 {
                    inner.push((node.child[slot], rays_met));
                    continue;
                }
                let first = node.child[slot] as usize;
                test_leaf(
                    rays_met,
                    first..first + node.count[slot] as usize,
                    &mut so_far,
                );
                let mut each = rays_met;
                while each != 0 {
                    let k = each.trailing_zeros() as usize;
                    each &= each - 1;
                    bounds[k] = rays.far_bound(k, pruning_bound(so_far[k].range.max));
                }
            }
            // The farthest inner child goes on the stack first, the nearest is next.
            if let Some((&nearest, farther)) = inner.split_first() {
                for &far in farther.iter().rev() {
                    stack.push(far);
                }
                visit = Some(nearest);
            }
        }
        for (answer, ray) in closest[..len].iter_mut().zip(&so_far) {
            *answer = ray.hit;
        }
    }

    /// [`Bvh::any_hit`] for every ray of a bundle at once, walking together as in
    /// [`Bvh::closest_hits`]: bit `k` of the answer is ray `k`'s. A ray leaves the walk at its
    /// first hit; until then it meets the boxes it meets alone, so it finds a hit if and only
    /// if it finds one alone.
    ///
    /// `intersect(i, rays, intervals)` tests primitive `i` for the rays whose bit is set in
    /// `rays` (bit `k`: ray `k`, within `intervals[k]`) and gives the bits of those it meets.
    pub fn any_hits<F>(&self, rays: &BundleRays, intervals: &[Interval], intersect: F) -> u64
    where
        F: FnMut(usize, u64, &[Interval; BUNDLE]) -> u64,
    {
        let len = rays.len.min(intervals.len());
        let mut ranges = [Interval::new(0.0, 0.0); BUNDLE];
        ranges[..len].copy_from_slice(&intervals[..len]);
        self.any_hits_among(rays, &ranges, first_bits(len), intersect)
    }

    /// [`Bvh::any_hits`] for the rays of `lanes` only (bit `k`: ray `k`, within
    /// `intervals[k]`): the bundle's other lanes are not asked about, and their bits in the
    /// answer are 0.
    pub fn any_hits_among<F>(
        &self,
        rays: &BundleRays,
        intervals: &[Interval; BUNDLE],
        lanes: u64,
        mut intersect: F,
    ) -> u64
    where
        F: FnMut(usize, u64, &[Interval; BUNDLE]) -> u64,
    {
        let all = lanes & first_bits(rays.len);
        if self.nodes.is_empty() || all == 0 {
            return 0;
        }
        let (t_min, t_max) = bounds_in_lanes(rays, intervals, up);
        let mut blocked = 0u64;
        // A node and the rays that go there.
        let mut stack: Stack<(u32, u64), 48> = Stack::new();
        let mut visit = Some((0, all));
        while let Some((index, mask)) = visit.take().or_else(|| stack.pop()) {
            let looking = mask & !blocked;
            if looking == 0 {
                continue;
            }
            let node = &self.nodes[index as usize];
            let met = rays.meet(node, &t_min, &t_max, looking);
            let leaf_slots = node.leaf_slots();
            for (slot, &rays_met) in met.iter().enumerate() {
                if leaf_slots & (1 << slot) == 0 || rays_met == 0 {
                    continue;
                }
                let first = node.child[slot] as usize;
                for primitive in first..first + node.count[slot] as usize {
                    let looking = rays_met & !blocked;
                    if looking != 0 {
                        blocked |= intersect(primitive, looking, intervals) & looking;
                    }
                }
            }
            // Farthest first along the first ray: a shadow ray's blocker lies between its
            // surface and its light, seldom in the boxes around the surface it leaves, so
            // walking from the light's end finds it sooner and lets the ray leave the walk.
            // (Measured on the benchmark scenes: 5 % fewer instructions than slot order.)
            let along = rays.along(node);
            let mut inner: ArrayVec<(u32, u64, f32), 4> = ArrayVec::new();
            for (slot, &rays_met) in met.iter().enumerate() {
                if leaf_slots & (1 << slot) == 0 && rays_met & !blocked != 0 {
                    inner.push((node.child[slot], rays_met, along[slot]));
                }
            }
            inner.sort_unstable_by(|a, b| b.2.total_cmp(&a.2));
            if let Some((&(child, rays_met, _), later)) = inner.split_first() {
                for &(child, rays_met, _) in later.iter().rev() {
                    stack.push((child, rays_met));
                }
                visit = Some((child, rays_met));
            }
        }
        blocked & all
    }

    /// Whether any primitive meets `ray` with `t` in `interval`: the shadow query, which stops
    /// at the first hit.
    #[inline]
    pub fn any_hit<F>(&self, ray: &Ray, interval: Interval, mut intersect: F) -> bool
    where
        F: FnMut(usize, Interval) -> bool,
    {
        if self.nodes.is_empty() {
            return false;
        }
        let bvh_ray = BvhRay::new(ray);
        let (t_min, t_max) = (down(interval.min), bvh_ray.far_bound(up(interval.max)));
        let mut stack: Stack = Stack::new();
        let mut node = &self.nodes[0];
        loop {
            let (near, hit) = bvh_ray.enter(node, t_min, t_max);
            // The leaves met are tested at once: any hit will do, in any order, so the stack
            // holds inner nodes only.
            let leaf_slots = node.leaf_slots();
            let mut leaves = hit & leaf_slots;
            while leaves != 0 {
                let slot = leaves.trailing_zeros() as usize;
                leaves &= leaves - 1;
                let first = node.child[slot] as usize;
                if (first..first + node.count[slot] as usize)
                    .any(|primitive| intersect(primitive, interval))
                {
                    return true;
                }
            }
            let mut inner = hit & !leaf_slots;
            if inner != 0 {
                // Farthest entry first, as in `any_hits_among`: the others go on the stack
                // nearest first, so that the farther of them come off it first.
                let near = near.to_array();
                let mut order: ArrayVec<(f32, usize), 4> = ArrayVec::new();
                while inner != 0 {
                    let slot = inner.trailing_zeros() as usize;
                    inner &= inner - 1;
                    order.push((near[slot], slot));
                }
                order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
                let (&(_, farthest), nearer) = order.split_last().expect("an inner child");
                for &(_, slot) in nearer {
                    stack.push(Visit {
                        child: node.child[slot],
                        count: 0,
                        near: 0.0,
                    });
                }
                node = &self.nodes[node.child[farthest] as usize];
                continue;
            }
            match stack.pop() {
                Some(next) => node = &self.nodes[next.child as usize],
                None => return false,
            }
        }
    }
}

/// The brute-force twin of [`Bvh::closest_hit`]: every primitive, in order.
pub fn closest_hit_brute_force<F>(
    count: usize,
    interval: Interval,
    mut intersect: F,
) -> Option<(usize, f64)>
where
    F: FnMut(usize, Interval) -> Option<f64>,
{
    let mut range = interval;
    let mut closest = None;
    for primitive in 0..count {
        if let Some(t) = intersect(primitive, range) {
            range.max = t;
            closest = Some((primitive, t));
        }
    }
    closest
}

/// A primitive as the builder moves it: its box and its index in the caller's numbering,
/// kept together so that the binning and partition passes read memory in order instead of
/// gathering boxes through an index array.
#[derive(Clone, Copy, Debug, Default)]
struct Item {
    min: [f32; 3],
    max: [f32; 3],
    index: u32,
}

impl Item {
    fn new(index: u32, bounds: Bounds32) -> Self {
        Self {
            min: bounds.min.to_array(),
            max: bounds.max.to_array(),
            index,
        }
    }

    #[inline(always)]
    fn bounds(&self) -> Bounds32 {
        Bounds32 {
            min: Vec3A::from(self.min),
            max: Vec3A::from(self.max),
        }
    }
}

/// Four-wide nodes made by one task of the build, numbered from 0 in `nodes`, except the
/// slots marked in `placed` (bit `slot` of the node's mask), which already hold the final
/// index of a subtree that another task built and placed.
#[derive(Default)]
struct Piece {
    nodes: Vec<Node>,
    placed: Vec<u8>,
    /// Room for the task's partitions ([`partition`]), reused by each of them.
    scratch: Vec<Item>,
}

impl Piece {
    /// Appends the piece to `all`, renumbering its nodes with `global`.
    #[cfg(feature = "parallel")]
    fn append_to(&self, all: &mut Vec<Node>, global: impl Fn(u32) -> u32) {
        all.extend(self.nodes.iter().zip(&self.placed).map(|(&node, &placed)| {
            let mut node = node;
            for slot in 0..4 {
                let inner = node.count[slot] == 0 && node.child[slot] != EMPTY_SLOT;
                if inner && placed & (1 << slot) == 0 {
                    node.child[slot] = global(node.child[slot]);
                }
            }
            node
        }));
    }
}

/// Where finished pieces go: one array that every piece is copied into as soon as it is
/// complete, so that a piece's memory is freed (and reused by the next) during the build
/// instead of all pieces being held until the end. Index 0 is kept for the root.
struct Placed {
    #[cfg(feature = "parallel")]
    nodes: std::sync::Mutex<Vec<Node>>,
}

impl Placed {
    /// Room for the tree of `primitives` primitives: a third of a node per primitive is more
    /// than the SAH's leaves of one or two primitives need, so the array is seldom moved as
    /// it grows; the room it does not use is never written, so it costs address space only.
    fn new(primitives: usize) -> Self {
        #[cfg(feature = "parallel")]
        let mut nodes = Vec::with_capacity(primitives / 3 + 64);
        #[cfg(feature = "parallel")]
        nodes.push(Node::EMPTY);
        #[cfg(not(feature = "parallel"))]
        let _ = primitives;
        Self {
            #[cfg(feature = "parallel")]
            nodes: std::sync::Mutex::new(nodes),
        }
    }

    /// Copies a finished piece in; returns the index of its first node.
    #[cfg(feature = "parallel")]
    fn place(&self, piece: Piece) -> u32 {
        let mut all = self.nodes.lock().unwrap_or_else(|e| e.into_inner());
        let base = all.len() as u32;
        piece.append_to(&mut all, |local| base + local);
        base
    }

    /// The whole tree: the root's piece joined to those placed, its first node at 0.
    fn finish(self, root: Piece) -> Vec<Node> {
        #[cfg(feature = "parallel")]
        {
            let mut all = self.nodes.into_inner().unwrap_or_else(|e| e.into_inner());
            if all.len() > 1 {
                // The root piece's node 0 goes to index 0, its others after the placed ones.
                let base = all.len() as u32;
                let global = |local: u32| if local == 0 { 0 } else { base + local - 1 };
                let start = all.len();
                root.append_to(&mut all, global);
                all.swap(0, start);
                all.remove(start);
                // Kept with the room reserved for it (`Placed::new`): the room it does not
                // use was never written, so it costs address space only. (Copying the nodes
                // into an array of the exact size touched that much fresh memory again: the
                // dragon's peak RSS was 94.3 MB with the copy and 90.8 MB without it.)
                return all;
            }
        }
        // Nothing was placed: the root's piece is the tree as it is.
        root.nodes
    }
}

struct Builder {
    traversal_cost: f32,
    placed: Placed,
}

/// The subtree to build: where its primitives start in the final order, their bounds and
/// the bounds of their (doubled) centroids, and its depth in the binary tree of splits.
#[derive(Clone, Copy)]
struct Task {
    first: usize,
    bounds: Bounds32,
    centroids: Bounds32,
    depth: usize,
}

/// A node of the binary tree of splits: its task, its number of primitives, and where they
/// split, or `None` for a leaf. Its primitives are not yet partitioned by the split: that
/// happens when it is opened.
#[derive(Clone, Copy)]
struct Part {
    task: Task,
    count: usize,
    split: Option<Split>,
}

/// Where a part splits: the first `middle` primitives go left, and the two sides' bins.
#[derive(Clone, Copy)]
struct Split {
    middle: usize,
    left: Bin,
    right: Bin,
    divide: Divide,
}

/// How a split decides the side of each primitive.
#[derive(Clone, Copy)]
enum Divide {
    /// The primitives in bins `0..=last` go left.
    ByBin { binning: Binning, last: usize },
    /// The first `middle` go left, in the order they are in (coincident centroids, or a
    /// deep tree).
    ByCount,
}

/// How a part is to be split, decided from its task alone (before its primitives are binned).
#[derive(Clone, Copy)]
enum Plan {
    /// Small, or nothing separates its primitives: no split.
    Leaf,
    /// The binned SAH along the axis of `Binning`.
    Sah(Binning),
    /// Coincident centroids, or a deep tree: in half by count.
    Median,
}

/// The bins of a part along `axis`: `len` of them over the (doubled) centroids' range
/// `low ..= low + len / scale`.
#[derive(Clone, Copy)]
struct Binning {
    axis: usize,
    low: f32,
    scale: f32,
    len: usize,
}

impl Binning {
    /// The bin of `item`: a multiplication instead of a division; the last bin takes the
    /// centroids that rounding puts at or past its end. (Through `i32`, not `usize`: the same
    /// bin for every value, NaN and negatives to 0, but a shorter conversion; the build is 3 %
    /// faster.)
    #[inline(always)]
    fn of(&self, item: &Item) -> usize {
        let centroid = item.min[self.axis] + item.max[self.axis];
        (((centroid - self.low) * self.scale) as i32).clamp(0, self.len as i32 - 1) as usize
    }

    /// Adds every item to its bin.
    fn fill(&self, bins: &mut [Bin], items: &[Item]) {
        for item in items {
            bins[self.of(item)].add(item.bounds());
        }
    }
}

/// The bins of a part (only the first `Binning::len` are used).
type Bins = [Bin; BINS];

impl Plan {
    /// The plan for `count` primitives described by `task`.
    fn of(task: &Task, count: usize) -> Self {
        if count <= 1 {
            return Self::Leaf;
        }
        let extent = task.centroids.max - task.centroids.min;
        let axis = extent.max_position();
        if task.depth < MAX_DEPTH && extent[axis] > 0.0 {
            // Fewer bins for small nodes: most nodes are small, and the sweep's cost is per
            // bin.
            let len = if count <= 16 {
                4
            } else if count <= 256 {
                8
            } else {
                BINS
            };
            let low = task.centroids.min[axis];
            return Self::Sah(Binning {
                axis,
                low,
                scale: len as f32 / (task.centroids.max[axis] - low),
                len,
            });
        }
        // All centroids coincide (or the tree is deep): a leaf if it is small enough,
        // otherwise a split by count so that the tree stays balanced.
        if count <= MAX_LEAF_SIZE * 4 {
            Self::Leaf
        } else {
            Self::Median
        }
    }

    /// The bins its primitives are to be sorted into, if any.
    fn binning(&self) -> Option<Binning> {
        match self {
            Self::Sah(binning) => Some(*binning),
            Self::Leaf | Self::Median => None,
        }
    }
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Bounds32,
    centroids: Bounds32,
    count: usize,
}

impl Bin {
    const EMPTY: Self = Self {
        bounds: Bounds32::EMPTY,
        centroids: Bounds32::EMPTY,
        count: 0,
    };

    fn union(self, other: Self) -> Self {
        Self {
            bounds: self.bounds.union(other.bounds),
            centroids: self.centroids.union(other.centroids),
            count: self.count + other.count,
        }
    }

    #[inline(always)]
    fn add(&mut self, b: Bounds32) {
        self.bounds = self.bounds.union(b);
        self.centroids = self.centroids.including(b.doubled_centroid());
        self.count += 1;
    }
}

impl Builder {
    /// The binary node over `items`, binned here (the root, and the children of splits by
    /// count, whose primitives no partition pass has binned).
    fn part(&self, items: &[Item], task: Task) -> Part {
        let plan = Plan::of(&task, items.len());
        let bins = plan.binning().map(|binning| bin_all(&binning, items));
        self.part_with(items, task, plan, bins.as_ref().map(|b| &b[..]))
    }

    /// The binary node over `items` with its plan and, for the SAH, its bins.
    fn part_with(&self, items: &[Item], task: Task, plan: Plan, bins: Option<&[Bin]>) -> Part {
        let count = items.len();
        let split = match plan {
            Plan::Leaf => None,
            Plan::Median => {
                let middle = count / 2;
                let (left, right) = items.split_at(middle);
                Some(Split {
                    middle,
                    left: bin_one(left),
                    right: bin_one(right),
                    divide: Divide::ByCount,
                })
            }
            Plan::Sah(binning) => {
                let bins = bins.expect("a SAH plan comes with its bins");
                self.sah_split(&task, count, &binning, &bins[..binning.len])
            }
        };
        Part { task, count, split }
    }

    /// The two children of the split `part` (over `items`), each itself split.
    ///
    /// One pass over the primitives both partitions them and sorts each into its child's
    /// bins (the children's binnings depend only on their bounds, which the parent's bins
    /// gave), so every level of the tree costs one pass, not two; a part small enough for
    /// the `scratch` is binned right after its partition, while it is in the cache.
    fn open(&self, items: &mut [Item], part: &Part, scratch: &mut Vec<Item>) -> (Part, Part) {
        let split = part.split.expect("only split parts are opened");
        let task = &part.task;
        let left_task = Task {
            first: task.first,
            bounds: split.left.bounds,
            centroids: split.left.centroids,
            depth: task.depth + 1,
        };
        let right_task = Task {
            first: task.first + split.middle,
            bounds: split.right.bounds,
            centroids: split.right.centroids,
            depth: task.depth + 1,
        };
        let left_plan = Plan::of(&left_task, split.left.count);
        let right_plan = Plan::of(&right_task, split.right.count);
        let Divide::ByBin { binning, last } = split.divide else {
            let (left_items, right_items) = items.split_at_mut(split.middle);
            return (
                self.part(left_items, left_task),
                self.part(right_items, right_task),
            );
        };
        let sides = [(left_task, left_plan), (right_task, right_plan)];
        let len = |plan: Plan| plan.binning().map_or(0, |b| b.len);
        match len(left_plan).max(len(right_plan)) {
            // Two leaves (most opened parts are near the bottom): no bins to fill.
            0 => self.open_with::<0>(items, &binning, last, &split, sides, scratch),
            1..=4 => self.open_with::<4>(items, &binning, last, &split, sides, scratch),
            5..=8 => self.open_with::<8>(items, &binning, last, &split, sides, scratch),
            _ => self.open_with::<BINS>(items, &binning, last, &split, sides, scratch),
        }
    }

    /// [`Builder::open`]'s pass with `N` bins per child: partitions `items` by `binning`
    /// (bins `0..=last` go left), bins each side by its child's plan, and splits both
    /// children (`sides`: their tasks and plans).
    fn open_with<const N: usize>(
        &self,
        items: &mut [Item],
        binning: &Binning,
        last: usize,
        split: &Split,
        sides: [(Task, Plan); 2],
        scratch: &mut Vec<Item>,
    ) -> (Part, Part) {
        let [(left_task, left_plan), (right_task, right_plan)] = sides;
        let (left, right) = (left_plan.binning(), right_plan.binning());
        let (mut left_bins, mut right_bins) = ([Bin::EMPTY; N], [Bin::EMPTY; N]);
        let mut to_left = |item: &Item| {
            if let Some(b) = &left {
                left_bins[b.of(item)].add(item.bounds());
            }
        };
        let mut to_right = |item: &Item| {
            if let Some(b) = &right {
                right_bins[b.of(item)].add(item.bounds());
            }
        };
        let task_bounds = split.left.bounds.union(split.right.bounds);
        let middle = if task_bounds.min.is_finite() && task_bounds.max.is_finite() {
            // With finite boxes no centroid is NaN, and the bin is a non-decreasing
            // function of the centroid, so "in bins 0..=last" is "not beyond the largest
            // centroid of those bins": one comparison instead of finding the bin.
            let axis = binning.axis;
            let largest = split.left.centroids.max[axis];
            partition(
                items,
                scratch,
                |item| item.min[axis] + item.max[axis] <= largest,
                &mut to_left,
                &mut to_right,
            )
        } else {
            partition(
                items,
                scratch,
                |item| binning.of(item) <= last,
                &mut to_left,
                &mut to_right,
            )
        };
        debug_assert_eq!(middle, split.middle);
        let (left_items, right_items) = items.split_at(middle);
        (
            self.part_with(left_items, left_task, left_plan, Some(&left_bins)),
            self.part_with(right_items, right_task, right_plan, Some(&right_bins)),
        )
    }

    /// Appends the four-wide node for `part` (over `items`) and, depth-first, the nodes
    /// below it to `piece`; returns its index there.
    ///
    /// The binary tree of splits is collapsed on the way: of the children gathered so far,
    /// the inner one with the largest surface area (the one rays are likeliest to enter) is
    /// replaced by its two children, until there are four or only leaves are left. Since a
    /// part's split depends only on its own primitives, the tree is the same whichever order
    /// the parts are split in, and so whether or not it is built in parallel.
    fn node(&self, items: &mut [Item], part: &Part, piece: &mut Piece) -> u32 {
        let me = piece.nodes.len();
        piece.nodes.push(Node::EMPTY);
        piece.placed.push(0);
        let base = part.task.first;
        // Parts are large (their split holds both sides' bins): they are moved as little as
        // possible (copying them was 6 % of the dragon's build).
        let mut children: ArrayVec<Part, 4> = ArrayVec::new();
        children.push(*part);
        while !children.is_full() {
            let widest = (0..children.len())
                .filter(|&i| children[i].split.is_some())
                .max_by(|&a, &b| {
                    children[a]
                        .task
                        .bounds
                        .half_area()
                        .total_cmp(&children[b].task.bounds.half_area())
                });
            let Some(i) = widest else { break };
            let opened = &children[i];
            let start = opened.task.first - base;
            let (left, right) = self.open(
                &mut items[start..start + opened.count],
                opened,
                &mut piece.scratch,
            );
            children[i] = left;
            children.push(right);
        }
        let len = children.len();
        let mut node = Node::EMPTY;
        for (slot, child) in children[..len].iter().enumerate() {
            for axis in 0..3 {
                node.slabs[0][axis][slot] = child.task.bounds.min[axis];
                node.slabs[1][axis][slot] = child.task.bounds.max[axis];
            }
            if child.split.is_none() {
                node.child[slot] = child.task.first as u32;
                node.count[slot] = child.count as u32;
            }
        }
        // The children's primitives tile `items`: cut it into one slice per child.
        let mut by_start = [0, 1, 2, 3];
        by_start[..len].sort_unstable_by_key(|&c| children[c].task.first);
        let mut slices: [&mut [Item]; 4] = Default::default();
        let mut rest = items;
        for &c in &by_start[..len] {
            let (head, tail) = std::mem::take(&mut rest).split_at_mut(children[c].count);
            slices[c] = head;
            rest = tail;
        }
        // Large subtrees become pieces of their own, built in parallel with the rest (only
        // near the top: most nodes take the sequential loop below, without allocating).
        #[cfg(feature = "parallel")]
        if children[..len]
            .iter()
            .any(|child| child.split.is_some() && child.count > PARALLEL_THRESHOLD)
        {
            let mut large = Vec::new();
            let mut small = Vec::new();
            for (slot, (items, child)) in slices.into_iter().zip(&children).enumerate().take(len) {
                if child.split.is_none() {
                    continue;
                }
                if child.count > PARALLEL_THRESHOLD {
                    large.push((slot, items, child));
                } else {
                    small.push((slot, items, child));
                }
            }
            let (placed, ()) = rayon::join(
                || {
                    use rayon::prelude::*;
                    large
                        .into_par_iter()
                        .map(|(slot, items, child)| {
                            let mut own = Piece::default();
                            self.node(items, child, &mut own);
                            (slot, self.placed.place(own))
                        })
                        .collect::<Vec<_>>()
                },
                || {
                    for (slot, items, child) in small {
                        node.child[slot] = self.node(items, child, piece);
                    }
                },
            );
            for (slot, index) in placed {
                node.child[slot] = index;
                piece.placed[me] |= 1 << slot;
            }
            piece.nodes[me] = node;
            return me as u32;
        }
        for (slot, items) in slices.into_iter().enumerate().take(len) {
            if children[slot].split.is_some() {
                node.child[slot] = self.node(items, &children[slot], piece);
            }
        }
        piece.nodes[me] = node;
        me as u32
    }

    /// The cheapest split of `count` primitives with `bins` by the binned surface area
    /// heuristic, or `None` when a leaf is cheaper and small enough.
    fn sah_split(
        &self,
        task: &Task,
        count: usize,
        binning: &Binning,
        bins: &[Bin],
    ) -> Option<Split> {
        let n = bins.len();
        // Sweep from the right for each right side's cost (area × count), then from the
        // left for the costs of the splits; the sides' bins are joined only for the best.
        let mut right_costs = [0.0f32; BINS];
        let mut right_counts = [0usize; BINS];
        let (mut bounds, mut accumulated) = (Bounds32::EMPTY, 0);
        for i in (1..n).rev() {
            bounds = bounds.union(bins[i].bounds);
            accumulated += bins[i].count;
            right_costs[i] = bounds.half_area() * accumulated as f32;
            right_counts[i] = accumulated;
        }
        let (mut bounds, mut accumulated) = (Bounds32::EMPTY, 0);
        let mut best: Option<(usize, f32)> = None;
        for i in 0..n - 1 {
            bounds = bounds.union(bins[i].bounds);
            accumulated += bins[i].count;
            if accumulated == 0 || right_counts[i + 1] == 0 {
                continue;
            }
            let cost = bounds.half_area() * accumulated as f32 + right_costs[i + 1];
            if best.is_none_or(|(_, best_cost)| cost < best_cost) {
                best = Some((i, cost));
            }
        }
        // The lowest and the highest centroid fall in the first and the last bin, so there
        // is always a split with primitives on both sides.
        let (last, cost) = best?;
        // Traversal costs about one primitive test; a leaf costs one test per primitive.
        let split_cost =
            self.traversal_cost + cost / task.bounds.half_area().max(f32::MIN_POSITIVE);
        if split_cost >= count as f32 && count <= MAX_LEAF_SIZE {
            return None;
        }
        let left = bins[..=last]
            .iter()
            .fold(Bin::EMPTY, |side, &bin| side.union(bin));
        let right = bins[last + 1..]
            .iter()
            .rev()
            .fold(Bin::EMPTY, |side, &bin| side.union(bin));
        Some(Split {
            middle: left.count,
            left,
            right,
            divide: Divide::ByBin {
                binning: *binning,
                last,
            },
        })
    }
}

/// `items` sorted into the bins of `binning`. Unions and sums do not depend on the order
/// they are taken in, so binning large nodes in parallel gives the same bins.
fn bin_all(binning: &Binning, items: &[Item]) -> Bins {
    #[cfg(feature = "parallel")]
    if items.len() > PARALLEL_BINNING {
        use rayon::prelude::*;
        return items
            .par_chunks(PARALLEL_BINNING / 2)
            .map(|chunk| bin_all(binning, chunk))
            .reduce(
                || [Bin::EMPTY; BINS],
                |a, b| std::array::from_fn(|i| a[i].union(b[i])),
            );
    }
    let mut bins = [Bin::EMPTY; BINS];
    binning.fill(&mut bins, items);
    bins
}

/// All of `items` as one bin: their bounds and their centroids' bounds (in parallel for
/// many items; unions do not depend on the order they are taken in).
fn bin_one(items: &[Item]) -> Bin {
    #[cfg(feature = "parallel")]
    if items.len() > PARALLEL_BINNING {
        use rayon::prelude::*;
        return items
            .par_chunks(PARALLEL_BINNING / 2)
            .map(bin_one)
            .reduce(|| Bin::EMPTY, Bin::union);
    }
    items.iter().fold(Bin::EMPTY, |mut bin, item| {
        bin.add(item.bounds());
        bin
    })
}

/// Moves the elements for which `left` holds to the front; returns how many there are. Each
/// element is then passed once to `to_left` or `to_right`, by its side.
///
/// Up to [`SCRATCH_ITEMS`] elements are dealt out through `scratch`, the left ones from its
/// front and the right ones from its back, with no branch on the side: the sides of
/// neighbouring elements are close to random in most of the tree, and a branch on each was
/// mispredicted about every other time. The left side keeps its order and the right side
/// comes out reversed. Larger parts are partitioned in place ([`partition_in_place`]), so
/// that the scratch stays small: the dragon's root alone would need 24 MB.
fn partition<T: Copy + Default>(
    items: &mut [T],
    scratch: &mut Vec<T>,
    left: impl Fn(&T) -> bool,
    mut to_left: impl FnMut(&T),
    mut to_right: impl FnMut(&T),
) -> usize {
    let n = items.len();
    if n > SCRATCH_ITEMS {
        return partition_in_place(items, left, to_left, to_right);
    }
    if scratch.len() < n {
        scratch.resize(n, T::default());
    }
    let scratch = &mut scratch[..n];
    let (mut front, mut back) = (0, n);
    for item in items.iter() {
        // Written at both ends; only the end that moves keeps it (the other slot is
        // overwritten later, or is the same slot when only one is left).
        let goes_left = left(item);
        scratch[front] = *item;
        scratch[back - 1] = *item;
        front += usize::from(goes_left);
        back -= usize::from(!goes_left);
    }
    items.copy_from_slice(scratch);
    let (left_items, right_items) = items.split_at(front);
    left_items.iter().for_each(&mut to_left);
    right_items.iter().for_each(&mut to_right);
    front
}

/// Moves the elements for which `left` holds to the front, in place (Hoare's scheme);
/// returns how many there are. Each element is passed once, when its side is known, to
/// `to_left` or `to_right`.
fn partition_in_place<T>(
    items: &mut [T],
    left: impl Fn(&T) -> bool,
    mut to_left: impl FnMut(&T),
    mut to_right: impl FnMut(&T),
) -> usize {
    let (mut i, mut j) = (0, items.len());
    loop {
        // From the front, up to the first element that goes right.
        while i < j && left(&items[i]) {
            to_left(&items[i]);
            i += 1;
        }
        if i == j {
            return i;
        }
        // From the back, down to the first element that goes left (items[i] goes right).
        while j - 1 > i && !left(&items[j - 1]) {
            to_right(&items[j - 1]);
            j -= 1;
        }
        if j - 1 == i {
            to_right(&items[i]);
            return i;
        }
        items.swap(i, j - 1);
        to_left(&items[i]);
        to_right(&items[j - 1]);
        i += 1;
        j -= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    /// `up` and `down` as `f32::next_up` and `f32::next_down` define the step, with a branch.
    fn up_with_a_branch(x: f64) -> f32 {
        let y = x as f32;
        if f64::from(y) < x { y.next_up() } else { y }
    }

    fn down_with_a_branch(x: f64) -> f32 {
        let y = x as f32;
        if f64::from(y) > x { y.next_down() } else { y }
    }

    fn assert_rounds_outward(x: f64) {
        let (low, high) = (down(x), up(x));
        let same = |a: f32, b: f32| a.to_bits() == b.to_bits() || a.is_nan() && b.is_nan();
        assert!(same(high, up_with_a_branch(x)), "up({x:e}) = {high:e}");
        assert!(same(low, down_with_a_branch(x)), "down({x:e}) = {low:e}");
        if !x.is_nan() {
            assert!(
                f64::from(low) <= x && x <= f64::from(high),
                "{x:e}: {low:e} .. {high:e}"
            );
        }
    }

    #[test]
    fn rounding_to_f32_outward_brackets_the_value_at_the_edges_of_the_range() {
        let max = f64::from(f32::MAX);
        let tiny = f64::from(f32::from_bits(1));
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            -0.1,
            tiny,
            -tiny,
            tiny / 3.0,
            -tiny / 3.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            max,
            -max,
            max * (1.0 + 1e-9),
            -max * (1.0 + 1e-9),
            max * 2.0,
            -max * 2.0,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            assert_rounds_outward(x);
        }
    }

    proptest::proptest! {
        #[test]
        fn rounding_to_f32_outward_brackets_any_value(bits in proptest::num::u64::ANY) {
            assert_rounds_outward(f64::from_bits(bits));
        }

        #[test]
        fn rounding_to_f32_outward_brackets_any_distance_along_a_ray(t in -1e6f64..1e6) {
            assert_rounds_outward(t);
        }

        #[test]
        fn the_rounding_bound_covers_the_rounding_of_any_value(bits in proptest::num::u64::ANY) {
            let x = f64::from_bits(bits);
            let rounded = x as f32;
            if rounded.is_finite() {
                let bound = rounding_bound(rounded);
                assert!((f64::from(rounded) - x).abs() <= f64::from(bound), "{x:e}: {bound:e}");
                assert!(bound.is_normal());
                let lanes = rounding_bounds(f32x8::splat(rounded)).to_array();
                assert!(lanes.iter().all(|lane| lane.to_bits() == bound.to_bits()));
            }
        }
    }

    fn unit_boxes_along_x(n: usize) -> Vec<Aabb> {
        (0..n)
            .map(|i| {
                let x = i as f64 * 2.0;
                Aabb::EMPTY
                    .including(Vec3::new(x, 0.0, 0.0))
                    .including(Vec3::new(x + 1.0, 1.0, 1.0))
            })
            .collect()
    }

    /// The box as a primitive: the ray's entry `t` into it.
    fn box_hit(b: &Aabb, ray: &Ray, interval: Interval) -> Option<f64> {
        let mut near = interval.min;
        let mut far = interval.max;
        for axis in 0..3 {
            let inverse = 1.0 / ray.direction[axis];
            let mut t0 = (b.min[axis] - ray.origin[axis]) * inverse;
            let mut t1 = (b.max[axis] - ray.origin[axis]) * inverse;
            if t0 > t1 {
                std::mem::swap(&mut t0, &mut t1);
            }
            near = near.max(t0);
            far = far.min(t1);
        }
        (near <= far && interval.surrounds(near)).then_some(near)
    }

    #[test]
    fn every_primitive_appears_once_in_the_order() {
        let (bvh, mut order) = Bvh::build(&unit_boxes_along_x(100));
        assert!(!bvh.is_empty());
        order.sort_unstable();
        assert_eq!(order, (0..100).collect::<Vec<u32>>());
    }

    #[test]
    fn the_bounds_are_the_union_of_every_box() {
        assert_eq!(Bvh::default().bounds(), Aabb::EMPTY);
        for n in [1, 3, 4, 5, 100] {
            let boxes = unit_boxes_along_x(n);
            let union = boxes.iter().fold(Aabb::EMPTY, |all, b| all.union(*b));
            assert_eq!(Bvh::build(&boxes).0.bounds(), union, "{n} boxes");
        }
    }

    #[test]
    fn the_closest_of_a_row_of_boxes_is_the_first_along_the_ray() {
        let boxes = unit_boxes_along_x(50);
        let (bvh, order) = Bvh::build(&boxes);
        let ray = Ray::new(Vec3::new(-5.0, 0.5, 0.5), Vec3::X);
        let hit = bvh.closest_hit(&ray, Interval::POSITIVE, |i, range| {
            box_hit(&boxes[order[i] as usize], &ray, range)
        });
        let (primitive, t) = hit.unwrap();
        assert_eq!(order[primitive], 0);
        assert_eq!(t, 5.0);
        // From the other end, the last box is first.
        let back = Ray::new(Vec3::new(200.0, 0.5, 0.5), -Vec3::X);
        let (primitive, _) = bvh
            .closest_hit(&back, Interval::POSITIVE, |i, range| {
                box_hit(&boxes[order[i] as usize], &back, range)
            })
            .unwrap();
        assert_eq!(order[primitive], 49);
    }

    #[test]
    fn any_hit_respects_the_interval() {
        let boxes = unit_boxes_along_x(10);
        let (bvh, order) = Bvh::build(&boxes);
        let ray = Ray::new(Vec3::new(-5.0, 0.5, 0.5), Vec3::X);
        let test =
            |i: usize, range: Interval| box_hit(&boxes[order[i] as usize], &ray, range).is_some();
        assert!(bvh.any_hit(&ray, Interval::new(0.0, 6.0), test));
        assert!(!bvh.any_hit(&ray, Interval::new(0.0, 4.0), test));
    }

    #[test]
    fn a_ray_with_negative_zero_components_still_finds_its_boxes() {
        let boxes = unit_boxes_along_x(3);
        let (bvh, order) = Bvh::build(&boxes);
        let ray = Ray::new(Vec3::new(20.0, 0.5, 0.5), Vec3::new(-1.0, -0.0, -0.0));
        let hit = bvh.closest_hit(&ray, Interval::POSITIVE, |i, range| {
            box_hit(&boxes[order[i] as usize], &ray, range)
        });
        assert_eq!(hit.map(|(p, _)| order[p]), Some(2));
    }

    #[test]
    fn a_ray_in_the_plane_of_a_box_face_still_finds_the_box() {
        // y = 0 is the bottom face of every box and the ray has no y component: the slab
        // test computes (0 − 0)·∞ = NaN for y, which must leave y unconstrained. Going −x
        // from x = 20, the first box met is the last one, [18, 19], entered at t = 20 − 19.
        let boxes = unit_boxes_along_x(10);
        let (bvh, order) = Bvh::build(&boxes);
        let ray = Ray::new(Vec3::new(20.0, 0.0, 0.5), Vec3::new(-1.0, 0.0, 0.0));
        let hit = bvh.closest_hit(&ray, Interval::POSITIVE, |i, range| {
            box_hit(&boxes[order[i] as usize], &ray, range)
        });
        assert_eq!(hit.map(|(p, t)| (order[p], t)), Some((9, 1.0)));
    }

    /// Asserts that `ray` meets the one box of `boxes` within `interval`, and that each of
    /// the four walks (one ray and bundle, closest and any hit) keeps it.
    fn every_walk_keeps_the_box(boxes: &[Aabb; 1], ray: &Ray, interval: Interval) {
        let (bvh, _) = Bvh::build(boxes);
        let hit = |range| box_hit(&boxes[0], ray, range);
        assert!(hit(interval).is_some(), "the ray meets the box");
        assert!(bvh.any_hit(ray, interval, |_, _| true), "one ray, any hit");
        assert!(
            bvh.closest_hit(ray, interval, |_, range| hit(range))
                .is_some(),
            "one ray, closest hit"
        );
        let bundle = BundleRays::new(&[*ray]).expect("one ray is a bundle");
        let blocked = bvh.any_hits(&bundle, &[interval], |_, rays, _| rays);
        assert_eq!(blocked, 1, "bundle, any hit");
        let mut closest = [None];
        bvh.closest_hits(
            Entry::ROOT,
            &bundle,
            &[interval],
            &mut closest,
            |rays, _, so_far| {
                if rays & 1 != 0
                    && let Some(t) = hit(so_far[0].interval_for(0))
                {
                    so_far[0].take(0, t);
                }
            },
        );
        assert!(closest[0].is_some(), "bundle, closest hit");
    }

    #[test]
    fn a_ray_from_far_away_still_finds_a_box_it_enters_at_the_end_of_its_interval() {
        // Found by `tests/packets.rs`: a shadow ray from a far point of a plane, towards a
        // light on a sphere's surface, meets the sphere's box 3.8e-6 before its interval
        // ends. Its origin's x, 1054.2037990048716, is 5.8e-5 below the nearest `f32`:
        // rounded to nearest, the origin puts the box's near side 1.9e-4 later along the
        // ray, past the end, and the box was missed.
        let center = Vec3::new(-0.3588495868216636, 0.22346570113188008, 1.1945110118844777);
        let radius = Vec3::splat(0.18640447524204978);
        let boxes = [Aabb {
            min: center - radius,
            max: center + radius,
        }];
        let ray = Ray::new(
            Vec3::new(1054.2037990048716, 12.624263838727039, -3207.574276993487),
            Vec3::new(
                -0.31216895650439974,
                -0.0036715048746740007,
                0.950019506456004,
            ),
        );
        every_walk_keeps_the_box(&boxes, &ray, Interval::new(0.0, 3377.581989960286));
    }

    #[test]
    fn a_ray_from_far_away_still_finds_a_box_whose_corner_it_clips() {
        // The ray x + y = 1000 + 1e-5 (z = 0) clips the corner (1000, 0) of the box
        // [1000, 1001] × [0, 1] × [−1, 1], inside it for 1e-5 of x. Its origin's
        // x = 1000.250025 rounds to 1000.25: the rounded ray, x + y = 999.999985, passes
        // outside the corner, entering by y (at x = 1000 − 1.5e-5) after leaving by x.
        let boxes = [Aabb {
            min: Vec3::new(1000.0, 0.0, -1.0),
            max: Vec3::new(1001.0, 1.0, 1.0),
        }];
        let origin = Vec3::new(1000.250025, -0.250015, 0.0);
        assert_eq!(origin.x as f32, 1000.25);
        let ray = Ray::new(origin, Vec3::new(-1.0, 1.0, 0.0).normalize());
        every_walk_keeps_the_box(&boxes, &ray, Interval::new(0.0, 10.0));
    }

    #[test]
    fn an_empty_hierarchy_is_never_hit() {
        let (bvh, _) = Bvh::build(&[]);
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        assert_eq!(
            bvh.closest_hit(&ray, Interval::POSITIVE, |_, _| Some(1.0)),
            None
        );
        assert!(!bvh.any_hit(&ray, Interval::POSITIVE, |_, _| true));
    }

    /// The boxes of an icosphere's triangles: enough of them that the build splits its
    /// binning passes and its subtrees between threads.
    fn icosphere_boxes(level: u32) -> Vec<Aabb> {
        let data = crate::geometry::mesh::icosphere(level);
        data.position_indices
            .iter()
            .map(|corners| {
                corners.iter().fold(Aabb::EMPTY, |b, &i| {
                    let [x, y, z] = data.positions[i as usize];
                    b.including(Vec3::new(x.into(), y.into(), z.into()))
                })
            })
            .collect()
    }

    /// Visits the tree from the root; returns how many times each primitive is in a leaf
    /// and how many times each node is reached.
    fn coverage(bvh: &Bvh, primitives: usize) -> (Vec<u32>, Vec<u32>) {
        let mut in_leaves = vec![0; primitives];
        let mut reached = vec![0; bvh.nodes.len()];
        let mut pending = vec![0usize];
        while let Some(index) = pending.pop() {
            reached[index] += 1;
            let node = &bvh.nodes[index];
            for slot in 0..4 {
                match (node.child[slot], node.count[slot]) {
                    (EMPTY_SLOT, _) => {}
                    (child, 0) => pending.push(child as usize),
                    (first, count) => {
                        for p in first..first + count {
                            in_leaves[p as usize] += 1;
                        }
                    }
                }
            }
        }
        (in_leaves, reached)
    }

    #[test]
    fn a_tree_built_in_pieces_reaches_every_node_and_primitive_once() {
        let boxes = icosphere_boxes(6); // 81,920 triangles: pieces and parallel binning
        let (bvh, _) = Bvh::build(&boxes);
        let (in_leaves, reached) = coverage(&bvh, boxes.len());
        assert!(in_leaves.iter().all(|&n| n == 1));
        assert!(reached.iter().all(|&n| n == 1));
    }

    #[test]
    fn the_tree_does_not_depend_on_the_number_of_threads() {
        let boxes = icosphere_boxes(6);
        let on = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| Bvh::build(&boxes))
        };
        let (one, order_one) = on(1);
        let (four, order_four) = on(4);
        assert_eq!(order_one, order_four);
        // Pieces are placed as they finish, so the numbering may differ: compare the nodes
        // in depth-first order, inner children numbered by that order.
        assert!(depth_first(&one) == depth_first(&four));
    }

    fn depth_first(bvh: &Bvh) -> Vec<Node> {
        fn visit(bvh: &Bvh, index: usize, out: &mut Vec<Node>) -> u32 {
            let me = out.len();
            out.push(bvh.nodes[index]);
            for slot in 0..4 {
                let node = bvh.nodes[index];
                if node.count[slot] == 0 && node.child[slot] != EMPTY_SLOT {
                    let child = visit(bvh, node.child[slot] as usize, out);
                    out[me].child[slot] = child;
                }
            }
            me as u32
        }
        let mut out = Vec::new();
        visit(bvh, 0, &mut out);
        out
    }

    #[test]
    fn partition_in_place_moves_the_left_elements_to_the_front_and_reports_each_once() {
        // Hoare's scheme on [5, 1, 4, 2, 3] with "≤ 2" going left: 5 stops the front scan,
        // 3 goes right from the back and 2 stops it; 5 and 2 swap: [2, 1, 4, 5, 3]. Then 1
        // goes left, 4 stops the front scan and is the last one left: it goes right.
        let mut items = [5, 1, 4, 2, 3];
        let (mut lefts, mut rights) = (Vec::new(), Vec::new());
        let middle = partition_in_place(
            &mut items,
            |&x| x <= 2,
            |&x| lefts.push(x),
            |&x| rights.push(x),
        );
        assert_eq!(middle, 2);
        assert_eq!(items, [2, 1, 4, 5, 3]);
        assert_eq!(lefts, [2, 1]);
        assert_eq!(rights, [3, 5, 4]);
    }

    #[test]
    fn partition_through_the_scratch_keeps_the_left_order_and_reverses_the_right() {
        // [5, 1, 4, 2, 3] with "≤ 2" going left: 1 and 2 are dealt from the front, 5, 4 and
        // 3 from the back (5 last, 4 before it, 3 before that): [1, 2, 3, 4, 5].
        let mut items = [5, 1, 4, 2, 3];
        let mut scratch = Vec::new();
        let (mut lefts, mut rights) = (Vec::new(), Vec::new());
        let middle = partition(
            &mut items,
            &mut scratch,
            |&x| x <= 2,
            |&x| lefts.push(x),
            |&x| rights.push(x),
        );
        assert_eq!(middle, 2);
        assert_eq!(items, [1, 2, 3, 4, 5]);
        assert_eq!(lefts, [1, 2]);
        assert_eq!(rights, [3, 4, 5]);
    }

    #[test]
    fn a_part_larger_than_the_scratch_is_partitioned_in_place() {
        let original: Vec<u32> = (0..SCRATCH_ITEMS as u32 + 1)
            .map(|i| i * 7919 % 1000)
            .collect();
        let (mut through, mut in_place) = (original.clone(), original.clone());
        let mut scratch = Vec::new();
        let middle = partition(&mut through, &mut scratch, |&x| x < 500, |_| {}, |_| {});
        assert_eq!(
            middle,
            partition_in_place(&mut in_place, |&x| x < 500, |_| {}, |_| {})
        );
        assert_eq!(through, in_place);
        assert!(scratch.is_empty(), "the scratch is not used, so not grown");
    }

    #[test]
    fn a_bundle_near_one_box_enters_below_the_root_and_finds_what_the_root_finds() {
        let boxes = unit_boxes_along_x(200);
        let (bvh, order) = Bvh::build(&boxes);
        // A bundle of vertical rays around box 120 (x from 240 to 241), nowhere near the rest.
        let bundle = Aabb::EMPTY
            .including(Vec3::new(239.9, -10.0, 0.2))
            .including(Vec3::new(241.1, 10.0, 0.8));
        let entry = bvh.entry(|b| b.min.x <= bundle.max.x && bundle.min.x <= b.max.x);
        assert_ne!(entry, Entry::ROOT, "the walk should start below the root");
        // Nothing the bundle cannot meet lies under the entry's siblings, so every ray of the
        // bundle finds the same primitive from the entry as from the root, and a ray outside
        // it misses from the entry (which is why only the bundle's rays may use it).
        for x in [239.9, 240.0, 240.5, 241.0, 241.1] {
            let ray = Ray::new(Vec3::new(x, -10.0, 0.5), Vec3::Y);
            let test = |i: usize, range: Interval| box_hit(&boxes[order[i] as usize], &ray, range);
            let from_root = bvh.closest_hit(&ray, Interval::POSITIVE, test);
            let from_entry = bvh.closest_hit_from(entry, &ray, Interval::POSITIVE, test);
            assert_eq!(from_entry, from_root, "x = {x}");
        }
        let hit = |x: f64| {
            let ray = Ray::new(Vec3::new(x, -10.0, 0.5), Vec3::Y);
            let test = |i: usize, range: Interval| box_hit(&boxes[order[i] as usize], &ray, range);
            bvh.closest_hit_from(entry, &ray, Interval::POSITIVE, test)
                .map(|(primitive, _)| order[primitive])
        };
        assert_eq!(hit(240.5), Some(120));
        assert_eq!(hit(10.5), None);
        // A test that keeps everything keeps the root.
        assert_eq!(bvh.entry(|_| true), Entry::ROOT);
    }

    #[test]
    fn every_centroid_falls_in_a_bin_even_outside_the_range_or_nan() {
        let binning = Binning {
            axis: 0,
            low: 2.0,
            scale: 0.5,
            len: 8,
        };
        let bin_of = |doubled_centroid: f32| {
            let half = 0.5 * doubled_centroid;
            let bounds = Bounds32 {
                min: Vec3A::new(half, 0.0, 0.0),
                max: Vec3A::new(half, 0.0, 0.0),
            };
            binning.of(&Item::new(0, bounds))
        };
        // Bins of width 2 from 2: [2, 4) is bin 0, [16, 18) bin 7.
        assert_eq!(bin_of(2.0), 0);
        assert_eq!(bin_of(3.9), 0);
        assert_eq!(bin_of(4.0), 1);
        assert_eq!(bin_of(17.0), 7);
        // Rounding may put a centroid at or past either end: the end bins take it.
        assert_eq!(bin_of(18.0), 7);
        assert_eq!(bin_of(1.0), 0);
        assert_eq!(bin_of(-1e30), 0);
        assert_eq!(bin_of(1e30), 7);
        assert_eq!(bin_of(f32::INFINITY), 7);
        assert_eq!(bin_of(f32::NEG_INFINITY), 0);
        assert_eq!(bin_of(f32::NAN), 0);
    }

    #[test]
    fn partition_of_all_left_or_all_right_reports_every_element() {
        let mut items = [1, 2, 3];
        let mut seen = 0;
        assert_eq!(
            partition_in_place(&mut items, |_| true, |_| seen += 1, |_| {}),
            3
        );
        assert_eq!(
            partition_in_place(&mut items, |_| false, |_| {}, |_| seen += 1),
            0
        );
        assert_eq!(items, [1, 2, 3], "in place, nothing moves");
        let mut scratch = Vec::new();
        assert_eq!(
            partition(&mut items, &mut scratch, |_| true, |_| seen += 1, |_| {}),
            3
        );
        assert_eq!(items, [1, 2, 3], "all left: in order");
        assert_eq!(
            partition(&mut items, &mut scratch, |_| false, |_| {}, |_| seen += 1),
            0
        );
        assert_eq!(items, [3, 2, 1], "all right: reversed");
        assert_eq!(seen, 12);
    }

    #[test]
    fn identical_boxes_still_build_a_usable_tree() {
        let boxes = vec![unit_boxes_along_x(1)[0]; 1000];
        let (bvh, order) = Bvh::build(&boxes);
        let ray = Ray::new(Vec3::new(-5.0, 0.5, 0.5), Vec3::X);
        let hit = bvh.closest_hit(&ray, Interval::POSITIVE, |i, range| {
            box_hit(&boxes[order[i] as usize], &ray, range)
        });
        assert_eq!(hit.map(|(_, t)| t), Some(5.0));
    }
}
