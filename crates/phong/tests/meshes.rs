//! Meshes against their brute-force twins and against cracks: the BVH finds exactly the hit
//! that testing every triangle finds, one ray at a time or a bundle of rays together, and
//! rays through the shared edges and vertices of a closed mesh never slip through.

use phong::accel::Entry;
use phong::geometry::Transform;
use phong::geometry::mesh::{Mesh, MeshShading, icosphere};
use phong::geometry::triangle::{ShearedRay, TriangleHit};
use phong::math::{Interval, Ray, Vec3};
use phong::mesh::MeshData;
use proptest::prelude::*;

fn build(data: &MeshData) -> Mesh {
    Mesh::build(data, &Transform::default(), MeshShading::Phong, |_| 0, true)
        .expect("a valid mesh")
        .0
}

/// A mesh of `count` random triangles inside the box [−1, 1]³.
fn random_mesh() -> impl Strategy<Value = MeshData> {
    prop::collection::vec(prop::array::uniform9(-1.0f32..1.0), 1..200).prop_map(|triangles| {
        let mut data = MeshData::default();
        for (t, corners) in triangles.iter().enumerate() {
            for c in 0..3 {
                data.positions
                    .push([corners[3 * c], corners[3 * c + 1], corners[3 * c + 2]]);
            }
            let first = 3 * t as u32;
            data.position_indices.push([first, first + 1, first + 2]);
        }
        data
    })
}

fn random_ray() -> impl Strategy<Value = Ray> {
    (
        prop::array::uniform3(-3.0f64..3.0),
        prop::array::uniform3(-1.0f64..1.0),
    )
        .prop_filter_map("a direction", |(origin, direction)| {
            let direction = Vec3::from_array(direction).try_normalize()?;
            Some(Ray::new(Vec3::from_array(origin), direction))
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn the_bvh_finds_the_same_closest_hit_as_brute_force(
        data in random_mesh(),
        rays in prop::collection::vec(random_ray(), 32),
    ) {
        let mesh = build(&data);
        for ray in &rays {
            // The same triangle and the same numbers: ties go to the first triangle in
            // both, whatever order the walk visits the leaves in.
            let fast = mesh.intersect(ray, Interval::POSITIVE);
            let slow = mesh.intersect_brute_force(ray, Interval::POSITIVE);
            prop_assert_eq!(fast, slow);
            prop_assert_eq!(
                mesh.occludes(ray, Interval::new(0.0, 2.0)),
                slow.is_some_and(|(_, hit)| hit.t < 2.0)
            );
        }
    }
}

/// Up to 64 rays from one point (a camera's), towards random points of a small square in
/// front of it: nearly always going the same way along each axis, as a tile's rays do.
fn random_bundle() -> impl Strategy<Value = Vec<Ray>> {
    (
        prop::array::uniform3(-3.0f64..3.0),
        prop::array::uniform3(-0.5f64..0.5),
        prop::collection::vec(prop::array::uniform2(-0.3f64..0.3), 1..=64),
    )
        .prop_map(|(origin, aim, offsets)| {
            let origin = Vec3::from_array(origin);
            // Towards the mesh (about the origin), from wherever the camera is.
            let centre = Vec3::from_array(aim);
            let forward = (centre - origin).normalize_or(Vec3::Z);
            let side = forward.any_orthonormal_vector();
            let up = forward.cross(side);
            offsets
                .iter()
                .map(|&[a, b]| {
                    let direction = (forward + a * side + b * up).normalize();
                    Ray::new(origin, direction)
                })
                .collect()
        })
}

/// The bundle's hits, or each ray's alone when the bundle cannot walk together.
fn bundle_hits(mesh: &Mesh, rays: &[Ray]) -> (bool, Vec<Option<(usize, TriangleHit)>>) {
    let intervals = vec![Interval::POSITIVE; rays.len()];
    let mut hits = vec![None; rays.len()];
    let together = mesh.intersect_bundle(Entry::ROOT, rays, &intervals, &mut hits);
    (together, hits)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn a_bundle_of_rays_finds_what_each_ray_finds_alone(
        data in random_mesh(),
        rays in random_bundle(),
    ) {
        let mesh = build(&data);
        let (together, hits) = bundle_hits(&mesh, &rays);
        if together {
            for (ray, hit) in rays.iter().zip(&hits) {
                prop_assert_eq!(*hit, mesh.intersect_brute_force(ray, Interval::POSITIVE));
            }
        }
        // Shadow rays: each blocked (bit k) exactly when its brute-force hit is before 2.
        let intervals = vec![Interval::new(0.0, 2.0); rays.len()];
        if let Some(blocked) = mesh.occludes_bundle(&rays, &intervals) {
            for (k, ray) in rays.iter().enumerate() {
                let slow = mesh.intersect_brute_force(ray, intervals[k]).is_some();
                prop_assert_eq!(blocked & (1 << k) != 0, slow, "ray {}", k);
            }
        }
    }
}

/// An 8 × 8 tile of a camera's rays at a sphere: they go the same way along each axis, so
/// they walk the BVH together, and each finds what it finds alone.
#[test]
fn a_tile_of_camera_rays_walks_together() {
    let mesh = build(&icosphere(3));
    let origin = Vec3::new(0.3, 0.4, 4.0);
    let rays: Vec<Ray> = (0..64)
        .map(|i| {
            let (x, y) = (f64::from(i % 8), f64::from(i / 8));
            let direction = Vec3::new(-0.12 + 0.01 * x, -0.14 + 0.01 * y, -1.0);
            Ray::new(origin, direction.normalize())
        })
        .collect();
    let (together, hits) = bundle_hits(&mesh, &rays);
    assert!(together);
    assert!(hits.iter().all(Option::is_some));
    for (ray, hit) in rays.iter().zip(&hits) {
        assert_eq!(*hit, mesh.intersect_brute_force(ray, Interval::POSITIVE));
    }
    // As shadow rays, ending before the sphere, at it and past it.
    for (end, expected) in [(3.0, 0), (10.0, u64::MAX)] {
        let intervals = vec![Interval::new(0.0, end); rays.len()];
        assert_eq!(mesh.occludes_bundle(&rays, &intervals), Some(expected));
    }
    // One ray going the other way along x: one by one instead.
    let mut mixed = rays.clone();
    mixed[5] = Ray::new(origin, Vec3::new(0.2, -0.1, -1.0).normalize());
    assert!(!bundle_hits(&mesh, &mixed).0);
    assert_eq!(
        mesh.occludes_bundle(&mixed, &[Interval::POSITIVE; 64]),
        None
    );
}

/// A packet's shadow rays are tested where the packet keeps them, only those of a mask: the
/// other lanes may hold anything (here rays going the other way, and NaN), and are neither
/// looked at nor answered.
#[test]
fn only_the_lanes_of_the_mask_are_tested() {
    use phong::accel::{BUNDLE, RayArrays};
    let mesh = build(&icosphere(3));
    let origin = Vec3::new(0.3, 0.4, 4.0);
    let mask = 0x00F0_FF0F_3C00_81FFu64;
    let rays: Vec<Ray> = (0..64)
        .map(|i| {
            let (x, y) = (f64::from(i % 8), f64::from(i / 8));
            let direction = Vec3::new(-0.12 + 0.01 * x, -0.14 + 0.01 * y, -1.0).normalize();
            match (mask >> i & 1 == 1, i % 3) {
                (true, _) => Ray::new(origin, direction),
                (false, 0) => Ray::new(origin, -direction),
                (false, _) => Ray {
                    origin: Vec3::NAN,
                    direction: Vec3::NAN,
                },
            }
        })
        .collect();
    let arrays = RayArrays::of(&rays);
    for (end, expected) in [(3.0, 0), (10.0, mask)] {
        let intervals = [Interval::new(0.0, end); BUNDLE];
        assert_eq!(
            mesh.occludes_lanes(&arrays.lanes(), &intervals, mask),
            Some(expected)
        );
    }
    // Two lanes of the mask going opposite ways: one by one instead.
    let mut mixed = rays.clone();
    mixed[3] = Ray::new(origin, -rays[3].direction);
    let intervals = [Interval::POSITIVE; BUNDLE];
    let mixed = RayArrays::of(&mixed);
    assert_eq!(mesh.occludes_lanes(&mixed.lanes(), &intervals, mask), None);
    assert_eq!(mesh.occludes_lanes(&mixed.lanes(), &intervals, 0), None);
}

/// Where the builder cannot split the triangles (they share the centre of their boxes), a
/// leaf holds more than four, and is tested four at a time. A tile's rays still find what
/// each finds alone: the first of the copies that tie, the flipped copy where only it is,
/// and the tilted copy where it is nearest.
#[test]
fn a_bundle_finds_in_a_large_leaf_what_each_ray_finds_alone() {
    let upright = [[-1.0f32, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]];
    let flipped = [[-1.0f32, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, -1.0, 0.0]];
    // Nearer the camera (at z = 4) at its top, farther at its bottom.
    let tilted = [[-1.0f32, -1.0, -0.2], [1.0, -1.0, -0.2], [0.0, 1.0, 0.2]];
    let triangles = [upright; 4]
        .into_iter()
        .chain([flipped; 2])
        .chain([tilted; 2]);
    let mut data = MeshData::default();
    for corners in triangles {
        let first = data.positions.len() as u32;
        data.positions.extend(corners);
        data.position_indices.push([first, first + 1, first + 2]);
    }
    let mesh = build(&data);
    // A tile's rays across the square the triangles fill, all going the same way along
    // each axis.
    let origin = Vec3::new(-1.2, -1.2, 4.0);
    let rays: Vec<Ray> = (0..64)
        .map(|i| {
            let (x, y) = (f64::from(i % 8), f64::from(i / 8));
            let target = Vec3::new(-0.95 + 1.9 / 7.0 * x, -0.95 + 1.9 / 7.0 * y, 0.0);
            Ray::new(origin, (target - origin).normalize())
        })
        .collect();
    let (together, hits) = bundle_hits(&mesh, &rays);
    assert!(together);
    let mut found = [0; 8];
    for (ray, hit) in rays.iter().zip(&hits) {
        assert_eq!(*hit, mesh.intersect_brute_force(ray, Interval::POSITIVE));
        assert_eq!(*hit, mesh.intersect(ray, Interval::POSITIVE));
        if let Some((triangle, _)) = hit {
            found[*triangle] += 1;
        }
    }
    // The builder keeps the file's order in a leaf it cannot split: each kind's first copy
    // is found, never a later one.
    assert!(found[0] > 0 && found[4] > 0 && found[6] > 0, "{found:?}");
    assert_eq!([found[1], found[2], found[3], found[5], found[7]], [0; 5]);
}

/// Rays from far outside aimed exactly at the corners and edge midpoints of a closed mesh
/// all hit it: none slips through a crack between triangles.
#[test]
fn rays_through_shared_vertices_and_edges_of_a_closed_mesh_never_slip_through() {
    let data = icosphere(3);
    let mesh = build(&data);
    let mut targets: Vec<Vec3> = Vec::new();
    for corners in &data.position_indices {
        let p = corners.map(|i| Vec3::from_array(data.positions[i as usize].map(f64::from)));
        targets.extend(p);
        targets.extend([
            (p[0] + p[1]) / 2.0,
            (p[1] + p[2]) / 2.0,
            (p[2] + p[0]) / 2.0,
        ]);
    }
    let mut rays = Vec::new();
    for (k, target) in targets.iter().enumerate() {
        // From outside, roughly along the outward direction of the target but tilted a
        // little differently each time, through the target point, towards the far side.
        let tilt = Vec3::new(0.1 * (k % 7) as f64 - 0.3, 0.1 * (k % 5) as f64 - 0.2, 0.05);
        let origin = *target * 10.0 + tilt;
        let ray = Ray::new(origin, (*target - origin).normalize());
        let hit = mesh.intersect(&ray, Interval::POSITIVE);
        assert!(hit.is_some(), "the ray through {target:?} slipped through");
        // Through a shared edge or corner several triangles may be met at the same `t`:
        // the walk picks the first of them, as the brute-force twin does.
        assert_eq!(hit, mesh.intersect_brute_force(&ray, Interval::POSITIVE));
        rays.push(ray);
    }
    // The same rays in bundles (each from its own origin) of those that go the same way.
    let mut bundles = 0;
    for chunk in rays.chunks(16) {
        for bundle in [chunk, &chunk[..1]] {
            let (together, hits) = bundle_hits(&mesh, bundle);
            bundles += usize::from(together);
            for (ray, hit) in bundle.iter().zip(&hits).filter(|_| together) {
                assert_eq!(*hit, mesh.intersect_brute_force(ray, Interval::POSITIVE));
            }
        }
    }
    assert!(bundles > rays.len() / 16, "too few bundles walked together");
}

#[test]
fn the_sheared_ray_is_usable_for_axis_aligned_directions() {
    for direction in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z] {
        let _ = ShearedRay::new(&Ray::new(Vec3::ZERO, direction));
        let mesh = build(&icosphere(1));
        let ray = Ray::new(-3.0 * direction, direction);
        assert!(mesh.intersect(&ray, Interval::POSITIVE).is_some());
    }
}
