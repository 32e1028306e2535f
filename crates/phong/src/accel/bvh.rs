//! A binary BVH built with the binned surface area heuristic, stored depth-first in one
//! array of 32-byte nodes with `f32` bounds.
//!
//! Bounds are rounded outwards when converted to `f32`, and the far end of each slab test is
//! widened by a few ulps (Ize, "Robust BVH Ray Traversal", JCGT 2013), so that no ray that
//! meets a primitive can miss the boxes around it.

use crate::math::{Aabb, Interval, Ray, Vec3};

/// Primitives per leaf the builder aims for; larger leaves are made only when splitting
/// does not pay.
const MAX_LEAF_SIZE: usize = 4;
/// Bins of the SAH sweep.
const BINS: usize = 16;
/// Below this many primitives a subtree is built on the current thread.
#[cfg(feature = "parallel")]
const PARALLEL_THRESHOLD: usize = 8192;

/// One node: its bounds, and either two children or a range of primitives.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
struct Node {
    min: [f32; 3],
    max: [f32; 3],
    /// Leaf: the first primitive of its range. Inner node: the index of the second child
    /// (the first child follows the node itself).
    offset: u32,
    /// Leaf: the number of primitives (> 0). Inner node: 0 in the low 16 bits, the split axis
    /// in the high 16 bits.
    count_and_axis: u32,
}

impl Node {
    fn is_leaf(&self) -> bool {
        self.count_and_axis & 0xffff != 0
    }

    fn count(&self) -> usize {
        (self.count_and_axis & 0xffff) as usize
    }

    fn axis(&self) -> usize {
        (self.count_and_axis >> 16) as usize
    }
}

/// A bounding volume hierarchy over primitives numbered `0..n` in the build's order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bvh {
    nodes: Vec<Node>,
}

/// A ray prepared for box tests: `f32` origin and reciprocal direction.
#[derive(Clone, Copy, Debug)]
pub struct BvhRay {
    origin: [f32; 3],
    inverse_direction: [f32; 3],
    negative: [bool; 3],
}

impl BvhRay {
    /// Prepares `ray` for traversal.
    pub fn new(ray: &Ray) -> Self {
        let inverse = ray.direction.recip();
        Self {
            origin: ray.origin.as_vec3().to_array(),
            inverse_direction: inverse.as_vec3().to_array(),
            // From the reciprocal, not the direction: −0.0 has a reciprocal of −∞.
            negative: [inverse.x < 0.0, inverse.y < 0.0, inverse.z < 0.0],
        }
    }

    /// The entry distance of the ray into the node's box, if it meets the box within
    /// `(t_min, t_max)`.
    #[inline(always)]
    fn enter(&self, node: &Node, t_min: f32, t_max: f32) -> Option<f32> {
        // 1 + 2γ(3) for f32: covers the rounding of the three operations of each slab.
        const WIDEN: f32 = 1.0 + 2.0 * 3.0 * f32::EPSILON * 0.5;
        let mut near = t_min;
        let mut far = t_max;
        for axis in 0..3 {
            let (low, high) = if self.negative[axis] {
                (node.max[axis], node.min[axis])
            } else {
                (node.min[axis], node.max[axis])
            };
            let t_low = (low - self.origin[axis]) * self.inverse_direction[axis];
            let t_high = (high - self.origin[axis]) * self.inverse_direction[axis] * WIDEN;
            // `max`/`min` return the other operand for NaN (0·∞ on a slab boundary), which
            // leaves that axis unconstrained: conservative.
            near = near.max(t_low);
            far = far.min(t_high);
        }
        (near <= far).then_some(near)
    }
}

/// A node under construction.
enum BuildNode {
    Leaf {
        bounds: Aabb,
        first: usize,
        count: usize,
    },
    Inner {
        bounds: Aabb,
        axis: usize,
        children: Box<[BuildNode; 2]>,
    },
}

impl Bvh {
    /// Builds the hierarchy over `boxes` and returns it with the order of the primitives:
    /// leaf ranges index `order`, so callers store their primitives in that order
    /// (`permuted[i] = original[order[i]]`).
    pub fn build(boxes: &[Aabb]) -> (Self, Vec<u32>) {
        let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
        if boxes.is_empty() {
            return (Self::default(), order);
        }
        let centroids: Vec<Vec3> = boxes.iter().map(|b| 0.5 * (b.min + b.max)).collect();
        let builder = Builder {
            boxes,
            centroids: &centroids,
        };
        let root = builder.build(&mut order, 0);
        let mut nodes = Vec::with_capacity(2 * boxes.len() / MAX_LEAF_SIZE + 1);
        flatten(&root, &mut nodes);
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

    /// The number of nodes.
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
        let mut closest = None;
        let mut stack = [0u32; 64];
        let mut depth = 0;
        let mut index = 0usize;
        loop {
            let node = &self.nodes[index];
            if bvh_ray
                .enter(node, range.min as f32, range.max as f32)
                .is_some()
            {
                if node.is_leaf() {
                    let first = node.offset as usize;
                    for primitive in first..first + node.count() {
                        if let Some(t) = intersect(primitive, range) {
                            range.max = t;
                            closest = Some((primitive, t));
                        }
                    }
                } else {
                    // Visit the child on the ray's side of the split first.
                    let (near, far) = if bvh_ray.negative[node.axis()] {
                        (node.offset as usize, index + 1)
                    } else {
                        (index + 1, node.offset as usize)
                    };
                    if depth < stack.len() {
                        stack[depth] = far as u32;
                        depth += 1;
                    }
                    index = near;
                    continue;
                }
            }
            if depth == 0 {
                return closest;
            }
            depth -= 1;
            index = stack[depth] as usize;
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
        let (t_min, t_max) = (interval.min as f32, interval.max as f32);
        let mut stack = [0u32; 64];
        let mut depth = 0;
        let mut index = 0usize;
        loop {
            let node = &self.nodes[index];
            if bvh_ray.enter(node, t_min, t_max).is_some() {
                if node.is_leaf() {
                    let first = node.offset as usize;
                    if (first..first + node.count()).any(|primitive| intersect(primitive, interval))
                    {
                        return true;
                    }
                } else {
                    if depth < stack.len() {
                        stack[depth] = node.offset;
                        depth += 1;
                    }
                    index += 1;
                    continue;
                }
            }
            if depth == 0 {
                return false;
            }
            depth -= 1;
            index = stack[depth] as usize;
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

struct Builder<'a> {
    boxes: &'a [Aabb],
    centroids: &'a [Vec3],
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Aabb,
    count: usize,
}

impl Builder<'_> {
    /// Builds the subtree over `primitives`, which start at `first` in the final order.
    fn build(&self, primitives: &mut [u32], first: usize) -> BuildNode {
        let bounds = primitives
            .iter()
            .fold(Aabb::EMPTY, |b, &p| b.union(self.boxes[p as usize]));
        let count = primitives.len();
        let leaf = BuildNode::Leaf {
            bounds,
            first,
            count,
        };
        if count <= 1 {
            return leaf;
        }
        let centroid_bounds = primitives
            .iter()
            .fold(Aabb::EMPTY, |b, &p| b.including(self.centroids[p as usize]));
        let extent = centroid_bounds.max - centroid_bounds.min;
        let axis = extent.max_position();
        let split = if extent[axis] > 0.0 {
            self.best_split(primitives, &centroid_bounds, axis, bounds)
        } else {
            None
        };
        let middle = match split {
            Some(bin) => {
                let bin_of = |p: u32| self.bin_of(p, &centroid_bounds, axis);
                partition(primitives, |&p| bin_of(p) <= bin)
            }
            None => 0,
        };
        // No useful split (all centroids coincide, or splitting never pays): a leaf if it is
        // small enough, otherwise a split by count so that the tree stays balanced.
        let middle = if middle == 0 || middle == count {
            if count <= MAX_LEAF_SIZE * 4 {
                return leaf;
            }
            count / 2
        } else {
            middle
        };
        let (left, right) = primitives.split_at_mut(middle);
        let children = self.build_pair(left, right, first, count);
        BuildNode::Inner {
            bounds,
            axis,
            children: Box::new(children),
        }
    }

    #[cfg(feature = "parallel")]
    fn build_pair(
        &self,
        left: &mut [u32],
        right: &mut [u32],
        first: usize,
        count: usize,
    ) -> [BuildNode; 2] {
        let right_first = first + left.len();
        if count > PARALLEL_THRESHOLD {
            let (a, b) = rayon::join(
                || self.build(left, first),
                || self.build(right, right_first),
            );
            [a, b]
        } else {
            [self.build(left, first), self.build(right, right_first)]
        }
    }

    #[cfg(not(feature = "parallel"))]
    fn build_pair(
        &self,
        left: &mut [u32],
        right: &mut [u32],
        first: usize,
        _count: usize,
    ) -> [BuildNode; 2] {
        let right_first = first + left.len();
        [self.build(left, first), self.build(right, right_first)]
    }

    fn bin_of(&self, primitive: u32, centroid_bounds: &Aabb, axis: usize) -> usize {
        let low = centroid_bounds.min[axis];
        let extent = centroid_bounds.max[axis] - low;
        let position = (self.centroids[primitive as usize][axis] - low) / extent;
        ((position * BINS as f64) as usize).min(BINS - 1)
    }

    /// The last bin of the left side of the cheapest split by the surface area heuristic,
    /// or `None` when no split is cheaper than a leaf.
    fn best_split(
        &self,
        primitives: &[u32],
        centroid_bounds: &Aabb,
        axis: usize,
        bounds: Aabb,
    ) -> Option<usize> {
        let mut bins = [Bin {
            bounds: Aabb::EMPTY,
            count: 0,
        }; BINS];
        for &p in primitives {
            let bin = &mut bins[self.bin_of(p, centroid_bounds, axis)];
            bin.bounds = bin.bounds.union(self.boxes[p as usize]);
            bin.count += 1;
        }
        // Sweep from the right to know each right side's area and count.
        let mut right_area = [0.0; BINS];
        let mut right_count = [0usize; BINS];
        let mut accumulated = Bin {
            bounds: Aabb::EMPTY,
            count: 0,
        };
        for i in (1..BINS).rev() {
            accumulated.bounds = accumulated.bounds.union(bins[i].bounds);
            accumulated.count += bins[i].count;
            right_area[i] = surface_area(&accumulated.bounds);
            right_count[i] = accumulated.count;
        }
        let mut left = Bin {
            bounds: Aabb::EMPTY,
            count: 0,
        };
        let mut best: Option<(usize, f64)> = None;
        for i in 0..BINS - 1 {
            left.bounds = left.bounds.union(bins[i].bounds);
            left.count += bins[i].count;
            if left.count == 0 || right_count[i + 1] == 0 {
                continue;
            }
            let cost = surface_area(&left.bounds) * left.count as f64
                + right_area[i + 1] * right_count[i + 1] as f64;
            if best.is_none_or(|(_, best_cost)| cost < best_cost) {
                best = Some((i, cost));
            }
        }
        let (bin, cost) = best?;
        // Traversal costs about one primitive test; a leaf costs one test per primitive.
        let split_cost = 1.0 + cost / surface_area(&bounds).max(f64::MIN_POSITIVE);
        let leaf_cost = primitives.len() as f64;
        (split_cost < leaf_cost || primitives.len() > MAX_LEAF_SIZE).then_some(bin)
    }
}

fn surface_area(b: &Aabb) -> f64 {
    if b.is_empty() {
        return 0.0;
    }
    let d = b.max - b.min;
    2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
}

/// Moves the elements for which `left` holds to the front; returns how many there are.
fn partition(items: &mut [u32], left: impl Fn(&u32) -> bool) -> usize {
    let mut next = 0;
    for i in 0..items.len() {
        if left(&items[i]) {
            items.swap(i, next);
            next += 1;
        }
    }
    next
}

/// Bounds in `f32`, rounded outwards so that the `f32` box holds the `f64` one.
fn outward(bounds: &Aabb) -> ([f32; 3], [f32; 3]) {
    let down = |x: f64| {
        let y = x as f32;
        if f64::from(y) > x { y.next_down() } else { y }
    };
    let up = |x: f64| {
        let y = x as f32;
        if f64::from(y) < x { y.next_up() } else { y }
    };
    (
        [down(bounds.min.x), down(bounds.min.y), down(bounds.min.z)],
        [up(bounds.max.x), up(bounds.max.y), up(bounds.max.z)],
    )
}

/// Writes the subtree depth-first: each inner node is followed by its first child.
fn flatten(node: &BuildNode, nodes: &mut Vec<Node>) {
    match node {
        BuildNode::Leaf {
            bounds,
            first,
            count,
        } => {
            let (min, max) = outward(bounds);
            nodes.push(Node {
                min,
                max,
                offset: *first as u32,
                count_and_axis: *count as u32,
            });
        }
        BuildNode::Inner {
            bounds,
            axis,
            children,
        } => {
            let (min, max) = outward(bounds);
            let index = nodes.len();
            nodes.push(Node {
                min,
                max,
                offset: 0,
                count_and_axis: (*axis as u32) << 16,
            });
            flatten(&children[0], nodes);
            nodes[index].offset = nodes.len() as u32;
            flatten(&children[1], nodes);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
