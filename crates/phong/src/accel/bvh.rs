//! A four-wide BVH built with the binned surface area heuristic.
//!
//! The builder works on `f32` boxes (a mesh's corners are `f32`, so its triangle boxes are
//! exact; other boxes are rounded outwards) and makes a binary tree: each node is split where
//! the binned SAH is cheapest, and the bins also give both children's bounds and centroid
//! bounds, so each node costs one binning pass and one partition pass. Large subtrees are
//! built in parallel. The binary tree is then collapsed into nodes of four children whose
//! boxes are stored axis by axis (`min[axis][child]`), so that one ray is tested against the
//! four boxes together in straight-line `f32` code the compiler vectorises.
//!
//! The far end of each slab test is widened by a few ulps (Ize, "Robust BVH Ray Traversal",
//! JCGT 2013), so that no ray that meets a primitive can miss the boxes around it.

use glam::{Vec3A, Vec4};

use crate::math::{Aabb, Interval, Ray};

/// Primitives per leaf the builder aims for; larger leaves are made only when no split
/// separates the primitives.
const MAX_LEAF_SIZE: usize = 4;
/// Bins of the SAH sweep.
const BINS: usize = 16;
/// Beyond this depth of the binary tree nodes are split in half by count, which bounds the
/// depth by `MAX_DEPTH + 32` whatever the input.
const MAX_DEPTH: usize = 64;
/// Below this many primitives a subtree is built on the current thread.
#[cfg(feature = "parallel")]
const PARALLEL_THRESHOLD: usize = 4096;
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

/// A node of four children, boxes stored axis by axis: `min[axis][child]`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
struct Node {
    min: [Vec4; 3],
    max: [Vec4; 3],
    /// Inner child: its node index. Leaf child: its first primitive. Unused: `EMPTY_SLOT`.
    child: [u32; 4],
    /// Leaf child: its number of primitives (> 0). Inner or unused: 0.
    count: [u32; 4],
}

impl Node {
    /// No children: empty boxes, which every ray misses.
    const EMPTY: Self = Self {
        min: [Vec4::INFINITY; 3],
        max: [Vec4::NEG_INFINITY; 3],
        child: [EMPTY_SLOT; 4],
        count: [0; 4],
    };
}

/// A node of the binary tree the builder makes before it is collapsed.
#[derive(Clone, Copy, Debug)]
struct BinaryNode {
    min: [f32; 3],
    max: [f32; 3],
    /// Leaf: the first primitive. Inner node: the index of the second child (the first
    /// follows the node itself).
    offset: u32,
    /// Leaf: the number of primitives (> 0). Inner node: 0.
    count: u32,
}

impl BinaryNode {
    fn half_area(&self) -> f32 {
        Bounds32 {
            min: self.min.into(),
            max: self.max.into(),
        }
        .half_area()
    }
}

/// A four-wide bounding volume hierarchy over primitives numbered `0..n` in the build's order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bvh {
    nodes: Vec<Node>,
}

/// A ray prepared for box tests: `f32` origin and reciprocal direction.
#[derive(Clone, Copy, Debug)]
struct BvhRay {
    origin: [f32; 3],
    inverse_direction: [f32; 3],
    negative: [bool; 3],
}

impl BvhRay {
    fn new(ray: &Ray) -> Self {
        let inverse = ray.direction.recip();
        Self {
            origin: ray.origin.as_vec3().to_array(),
            inverse_direction: inverse.as_vec3().to_array(),
            // From the reciprocal, not the direction: −0.0 has a reciprocal of −∞.
            negative: [inverse.x < 0.0, inverse.y < 0.0, inverse.z < 0.0],
        }
    }

    /// The entry distances of the ray into the node's four boxes, and a bit mask of those
    /// it meets within `(t_min, t_max)` (bit `i`: child `i`).
    #[inline(always)]
    fn enter(&self, node: &Node, t_min: f32, t_max: f32) -> (Vec4, u32) {
        // 1 + 2γ(3) for f32: covers the rounding of the three operations of each slab.
        const WIDEN: f32 = 1.0 + 2.0 * 3.0 * f32::EPSILON * 0.5;
        let mut near = Vec4::splat(t_min);
        let mut far = Vec4::splat(t_max);
        for axis in 0..3 {
            let (low, high) = if self.negative[axis] {
                (node.max[axis], node.min[axis])
            } else {
                (node.min[axis], node.max[axis])
            };
            let origin = Vec4::splat(self.origin[axis]);
            let inverse = Vec4::splat(self.inverse_direction[axis]);
            let t_low = (low - origin) * inverse;
            let t_high = (high - origin) * inverse * WIDEN;
            // 0·∞ on a slab boundary is NaN. With the new value first, `max`/`min` keep the
            // old bound for NaN (`f32::max` ignores NaN, and SSE's `maxps` returns its second
            // operand), which leaves that axis unconstrained: conservative.
            near = t_low.max(near);
            far = t_high.min(far);
        }
        (near, near.cmple(far).bitmask())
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
/// trees of ordinary depth, but a deep tree must not lose hits). The fixed part is zeroed for
/// every ray, so it is kept small (24 entries, 288 bytes; deeper traversals spill, correctly);
/// 48 cost 6 % of a "spheres" render in `memset` alone.
struct Stack {
    fixed: [Visit; 24],
    len: usize,
    spill: Vec<Visit>,
}

impl Stack {
    #[inline(always)]
    fn new() -> Self {
        Self {
            fixed: [Visit::default(); 24],
            len: 0,
            spill: Vec::new(),
        }
    }

    #[inline(always)]
    fn push(&mut self, visit: Visit) {
        if self.len < self.fixed.len() {
            self.fixed[self.len] = visit;
        } else {
            self.spill.push(visit);
        }
        self.len += 1;
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<Visit> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        if self.len < self.fixed.len() {
            Some(self.fixed[self.len])
        } else {
            self.spill.pop()
        }
    }
}

/// `x` rounded up to an `f32`, so that an `f32` comparison against it never cuts off a
/// distance the `f64` interval still holds.
fn up(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) < x { y.next_up() } else { y }
}

/// `x` rounded down to an `f32`.
fn down(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) > x { y.next_down() } else { y }
}

impl Bvh {
    /// Builds the hierarchy over `boxes` and returns it with the order of the primitives:
    /// leaf ranges index `order`, so callers store their primitives in that order
    /// (`permuted[i] = original[order[i]]`).
    pub fn build(boxes: &[Aabb]) -> (Self, Vec<u32>) {
        Self::build_f32(boxes.iter().map(Bounds32::outward).collect())
    }

    /// [`Bvh::build`] over boxes already in `f32`.
    pub(crate) fn build_f32(boxes: Vec<Bounds32>) -> (Self, Vec<u32>) {
        let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
        if boxes.is_empty() {
            return (Self::default(), order);
        }
        let (bounds, centroids) =
            boxes
                .iter()
                .fold((Bounds32::EMPTY, Bounds32::EMPTY), |(b, c), primitive| {
                    (
                        b.union(*primitive),
                        c.including(primitive.doubled_centroid()),
                    )
                });
        let builder = Builder {
            boxes: &boxes,
            traversal_cost: TRAVERSAL_COST,
        };
        let mut binary = Vec::with_capacity(boxes.len() / 2 + 1);
        builder.build(
            &mut order,
            Task {
                first: 0,
                bounds,
                centroids,
                depth: 0,
            },
            &mut binary,
        );
        drop(boxes);
        let mut nodes = Vec::with_capacity(binary.len() / 3 + 1);
        collapse(&binary, 0, &mut nodes);
        (Self { nodes }, order)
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

    /// The closest primitive `ray` meets with `t` in `interval`.
    ///
    /// `intersect(i, interval)` tests primitive `i` (in the build's order) and returns its
    /// `t` if it is inside the (shrinking) interval; a `Some` it returns is the closest so far,
    /// so a caller that keeps extra data of each `Some` keeps that of the closest hit.
    #[inline]
    pub fn closest_hit<F>(
        &self,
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
        let mut t_max = up(range.max);
        let mut closest = None;
        let mut stack = Stack::new();
        let mut visit = Visit::default();
        loop {
            if visit.count > 0 {
                let first = visit.child as usize;
                for primitive in first..first + visit.count as usize {
                    if let Some(t) = intersect(primitive, range) {
                        range.max = t;
                        t_max = up(t);
                        closest = Some((primitive, t));
                    }
                }
            } else {
                let node = &self.nodes[visit.child as usize];
                let (near, mut hit) = bvh_ray.enter(node, t_min, t_max);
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
        let (t_min, t_max) = (down(interval.min), up(interval.max));
        let mut stack = Stack::new();
        let mut visit = Visit::default();
        loop {
            if visit.count > 0 {
                let first = visit.child as usize;
                if (first..first + visit.count as usize)
                    .any(|primitive| intersect(primitive, interval))
                {
                    return true;
                }
            } else {
                let node = &self.nodes[visit.child as usize];
                let (_, mut hit) = bvh_ray.enter(node, t_min, t_max);
                while hit != 0 {
                    let child = hit.trailing_zeros() as usize;
                    hit &= hit - 1;
                    stack.push(Visit {
                        child: node.child[child],
                        count: node.count[child],
                        near: 0.0,
                    });
                }
            }
            match stack.pop() {
                Some(next) => visit = next,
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

/// Collapses the binary subtree at `index` into four-wide nodes, appended to `nodes`;
/// returns the index of its top node.
///
/// Of the children gathered so far, the inner one with the largest surface area (the one
/// rays are likeliest to enter) is replaced by its two children, until there are four or
/// only leaves are left.
fn collapse(binary: &[BinaryNode], index: usize, nodes: &mut Vec<Node>) -> u32 {
    let me = nodes.len();
    nodes.push(Node::EMPTY);
    let mut children = [index; 4];
    let mut len = 1;
    while len < 4 {
        let widest = (0..len)
            .filter(|&i| binary[children[i]].count == 0)
            .max_by(|&a, &b| {
                binary[children[a]]
                    .half_area()
                    .total_cmp(&binary[children[b]].half_area())
            });
        let Some(i) = widest else { break };
        let opened = children[i];
        children[i] = opened + 1;
        children[len] = binary[opened].offset as usize;
        len += 1;
    }
    let mut node = Node::EMPTY;
    for (slot, &child) in children[..len].iter().enumerate() {
        let b = &binary[child];
        for axis in 0..3 {
            node.min[axis][slot] = b.min[axis];
            node.max[axis][slot] = b.max[axis];
        }
        if b.count > 0 {
            node.child[slot] = b.offset;
            node.count[slot] = b.count;
        } else {
            node.child[slot] = collapse(binary, child, nodes);
        }
    }
    nodes[me] = node;
    me as u32
}

struct Builder<'a> {
    boxes: &'a [Bounds32],
    traversal_cost: f32,
}

/// The subtree to build: where its primitives start in the final order, their bounds and
/// the bounds of their (doubled) centroids, and its depth.
#[derive(Clone, Copy)]
struct Task {
    first: usize,
    bounds: Bounds32,
    centroids: Bounds32,
    depth: usize,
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
}

impl Builder<'_> {
    /// Appends the subtree over `primitives` to `nodes`, depth-first: each inner node is
    /// followed by its first child.
    fn build(&self, primitives: &mut [u32], task: Task, nodes: &mut Vec<BinaryNode>) {
        let index = nodes.len();
        nodes.push(BinaryNode {
            min: task.bounds.min.to_array(),
            max: task.bounds.max.to_array(),
            offset: task.first as u32,
            count: primitives.len() as u32,
        });
        let Some((middle, left, right)) = self.split(primitives, &task) else {
            return;
        };
        nodes[index].count = 0;
        let (left_primitives, right_primitives) = primitives.split_at_mut(middle);
        let left_task = Task {
            first: task.first,
            bounds: left.bounds,
            centroids: left.centroids,
            depth: task.depth + 1,
        };
        let right_task = Task {
            first: task.first + middle,
            bounds: right.bounds,
            centroids: right.centroids,
            depth: task.depth + 1,
        };
        #[cfg(feature = "parallel")]
        if left_primitives.len() + right_primitives.len() > PARALLEL_THRESHOLD {
            // The second child into a vector of its own, whose node indices then move by
            // where it lands.
            let mut right_nodes = Vec::with_capacity(right_primitives.len() / 2 + 1);
            rayon::join(
                || self.build(left_primitives, left_task, nodes),
                || self.build(right_primitives, right_task, &mut right_nodes),
            );
            let base = nodes.len() as u32;
            nodes[index].offset = base;
            nodes.extend(right_nodes.into_iter().map(|mut node| {
                if node.count == 0 {
                    node.offset += base;
                }
                node
            }));
            return;
        }
        self.build(left_primitives, left_task, nodes);
        nodes[index].offset = nodes.len() as u32;
        self.build(right_primitives, right_task, nodes);
    }

    /// Where to split `primitives` (reordered so that the first `middle` go left) and the
    /// two sides' bins, or `None` for a leaf.
    fn split(&self, primitives: &mut [u32], task: &Task) -> Option<(usize, Bin, Bin)> {
        let count = primitives.len();
        if count <= 1 {
            return None;
        }
        let extent = task.centroids.max - task.centroids.min;
        let axis = extent.max_position();
        if task.depth < MAX_DEPTH && extent[axis] > 0.0 {
            return self.sah_split(primitives, task, axis);
        }
        // All centroids coincide (or the tree is deep): a leaf if it is small enough,
        // otherwise a split by count so that the tree stays balanced.
        if count <= MAX_LEAF_SIZE * 4 {
            return None;
        }
        let middle = count / 2;
        let side = |primitives: &[u32]| {
            primitives.iter().fold(Bin::EMPTY, |bin, &p| {
                let b = self.boxes[p as usize];
                Bin {
                    bounds: bin.bounds.union(b),
                    centroids: bin.centroids.including(b.doubled_centroid()),
                    count: bin.count + 1,
                }
            })
        };
        let (left, right) = primitives.split_at(middle);
        Some((middle, side(left), side(right)))
    }

    /// The cheapest split by the binned surface area heuristic along `axis` (on which the
    /// centroids spread), or `None` when a leaf is cheaper and small enough.
    fn sah_split(
        &self,
        primitives: &mut [u32],
        task: &Task,
        axis: usize,
    ) -> Option<(usize, Bin, Bin)> {
        // Fewer bins for small nodes: most nodes are small, and the sweep's cost is per bin.
        if primitives.len() <= 16 {
            self.sah_split_with::<4>(primitives, task, axis)
        } else if primitives.len() <= 256 {
            self.sah_split_with::<8>(primitives, task, axis)
        } else {
            self.sah_split_with::<BINS>(primitives, task, axis)
        }
    }

    fn sah_split_with<const N: usize>(
        &self,
        primitives: &mut [u32],
        task: &Task,
        axis: usize,
    ) -> Option<(usize, Bin, Bin)> {
        let low = task.centroids.min[axis];
        // A multiplication per primitive instead of a division; the last bin takes the
        // centroids that rounding puts at or past its end.
        let scale = N as f32 / (task.centroids.max[axis] - low);
        let bin_of =
            |b: &Bounds32| (((b.doubled_centroid()[axis] - low) * scale) as usize).min(N - 1);
        let mut bins = [Bin::EMPTY; N];
        for &p in primitives.iter() {
            let b = self.boxes[p as usize];
            let bin = &mut bins[bin_of(&b)];
            bin.bounds = bin.bounds.union(b);
            bin.centroids = bin.centroids.including(b.doubled_centroid());
            bin.count += 1;
        }
        // Sweep from the right to know each right side, then from the left for the costs.
        let mut right_sides = [Bin::EMPTY; N];
        let mut accumulated = Bin::EMPTY;
        for i in (1..N).rev() {
            accumulated = accumulated.union(bins[i]);
            right_sides[i] = accumulated;
        }
        let mut left = Bin::EMPTY;
        let mut best: Option<(usize, f32, Bin)> = None;
        for i in 0..N - 1 {
            left = left.union(bins[i]);
            let right = &right_sides[i + 1];
            if left.count == 0 || right.count == 0 {
                continue;
            }
            let cost = left.bounds.half_area() * left.count as f32
                + right.bounds.half_area() * right.count as f32;
            if best.is_none_or(|(_, best_cost, _)| cost < best_cost) {
                best = Some((i, cost, left));
            }
        }
        // The lowest and the highest centroid fall in the first and the last bin, so there
        // is always a split with primitives on both sides.
        let (bin, cost, left) = best?;
        // Traversal costs about one primitive test; a leaf costs one test per primitive.
        let count = primitives.len();
        let split_cost =
            self.traversal_cost + cost / task.bounds.half_area().max(f32::MIN_POSITIVE);
        if split_cost >= count as f32 && count <= MAX_LEAF_SIZE {
            return None;
        }
        let middle = partition(primitives, |p| bin_of(&self.boxes[p as usize]) <= bin);
        debug_assert_eq!(middle, left.count);
        Some((middle, left, right_sides[bin + 1]))
    }
}

/// Moves the elements for which `left` holds to the front; returns how many there are.
fn partition(items: &mut [u32], left: impl Fn(u32) -> bool) -> usize {
    let (mut i, mut j) = (0, items.len());
    loop {
        while i < j && left(items[i]) {
            i += 1;
        }
        while i < j && !left(items[j - 1]) {
            j -= 1;
        }
        if i >= j {
            return i;
        }
        items.swap(i, j - 1);
        i += 1;
        j -= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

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
