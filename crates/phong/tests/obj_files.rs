//! The OBJ loader on real files: the two Cornell boxes of the McGuire Computer Graphics
//! Archive (see `tests/data/README.md`), with their MTL files.

use std::path::Path;

use phong::Color;
use phong::io::load_obj;
use phong::material::Illumination;
use phong::mesh::{MeshData, NO_INDEX};

fn load(name: &str) -> MeshData {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    load_obj(&path).unwrap_or_else(|error| panic!("{error}"))
}

/// The number of triangles that use each material, by name.
fn triangles_of(mesh: &MeshData, name: &str) -> usize {
    let id = mesh.materials.iter().position(|m| m.name == name).unwrap() as u32;
    mesh.material_indices.iter().filter(|&&m| m == id).count()
}

#[test]
fn the_original_cornell_box_has_36_triangles_and_eight_materials() {
    let mesh = load("CornellBox-Original.obj");
    assert_eq!(mesh.triangle_count(), 36);
    assert_eq!(mesh.positions.len(), 72); // 4 per wall and light, 24 per box
    assert!(mesh.warnings.is_empty(), "{:?}", mesh.warnings);
    let names: Vec<&str> = mesh.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "leftWall",
            "rightWall",
            "floor",
            "ceiling",
            "backWall",
            "shortBox",
            "tallBox",
            "light"
        ]
    );
    // Every face follows a usemtl; the boxes are 6 quads each, the walls and light 1.
    assert!(!mesh.material_indices.contains(&NO_INDEX));
    assert_eq!(triangles_of(&mesh, "tallBox"), 12);
    assert_eq!(triangles_of(&mesh, "leftWall"), 2);

    // From the MTL file: `Ka` and `Kd 0.63 0.065 0.05` (red), `Ns 10`, `illum 2`.
    let left = &mesh.materials[0];
    assert!(left.ka_from_file);
    assert_eq!(left.material.kd, Color::new(0.63, 0.065, 0.05));
    assert_eq!(left.material.ka, Color::new(0.63, 0.065, 0.05));
    assert_eq!(left.material.ns, 10.0);
    assert_eq!(left.material.illumination, Illumination::Full);
    assert_eq!(mesh.materials[1].material.kd, Color::new(0.14, 0.45, 0.091));
    // The light: `Kd 0.78 0.78 0.78`, `Ke 17 12 4`.
    let light = &mesh.materials[7];
    assert_eq!(light.material.kd, Color::splat(0.78));
    assert_eq!(light.material.ke, Color::new(17.0, 12.0, 4.0));

    // The floor is the first face, `f -4 -3 -2 -1` after four vertices: corners 0 1 2 3.
    assert_eq!(mesh.position_indices[..2], [[0, 1, 2], [0, 2, 3]]);
    assert_eq!(mesh.positions[0], [-1.01, 0.0, 0.99]);
}

#[test]
fn the_glossy_cornell_box_has_1112_triangles_with_normals_and_texture_coordinates() {
    let mesh = load("CornellBox-Glossy.obj");
    assert_eq!(mesh.triangle_count(), 1112);
    assert_eq!(mesh.positions.len(), 578);
    assert!(mesh.warnings.is_empty(), "{:?}", mesh.warnings);
    assert_eq!(mesh.normal_indices.len(), 1112);
    assert_eq!(mesh.texcoord_indices.len(), 1112);
    // The first face: `f 1/1/1 2/2/2 3/3/3`.
    assert_eq!(mesh.position_indices[0], [0, 1, 2]);
    assert_eq!(mesh.texcoord_indices[0], [0, 1, 2]);
    assert_eq!(mesh.normal_indices[0], [0, 1, 2]);
    assert_eq!(triangles_of(&mesh, "sphere"), 1088);

    let material = |name: &str| {
        &mesh
            .materials
            .iter()
            .find(|m| m.name == name)
            .unwrap_or_else(|| panic!("no material {name}"))
            .material
    };
    // `sphere`: `Kd 0.486 0.631 0.663`, `Ks 0.7 0.7 0.7`, `Ns 32`; no `Ka`, so ka = kd.
    let sphere = material("sphere");
    assert_eq!(sphere.kd, Color::new(0.486, 0.631, 0.663));
    assert_eq!(sphere.ka, sphere.kd);
    assert_eq!(sphere.ks, Color::splat(0.7));
    assert_eq!(sphere.ns, 32.0);
    assert!(mesh.materials.iter().all(|m| !m.ka_from_file));
    // `floor`: `Kd 0.7250 0.7100 0.6800`, `Ks 0.3`, `Ns 80`.
    assert_eq!(material("floor").kd, Color::new(0.725, 0.71, 0.68));
    assert_eq!(material("floor").ns, 80.0);
    assert_eq!(material("rightWall").kd, Color::new(0.3725, 0.648, 0.3137));
    // `light`: `Ke 1 1 1` and no `Kd`: the default grey.
    assert_eq!(material("light").ke, Color::ONE);
    assert_eq!(material("light").kd, Color::splat(0.8));
}

#[test]
fn a_missing_obj_file_names_the_path() {
    let message = load_obj(Path::new("tests/data/no-such.obj"))
        .unwrap_err()
        .to_string();
    assert!(
        message.starts_with("tests/data/no-such.obj: cannot read: "),
        "{message}"
    );
}
