//! Reading glTF 2.0 scenes (`.gltf` with external or embedded buffers, and binary `.glb`)
//! into one [`MeshData`], with the `gltf` crate doing the JSON, the buffers and the image
//! decoding.
//!
//! Geometry: the nodes of the default scene (or of every scene when none is the default, or
//! every root node when the file has no scenes) are walked from the roots down; each node's
//! world transform (its `matrix`, or `translation · rotation · scale`, after its parents')
//! moves the positions, and the inverse transpose of its 3×3 part turns the normals, which
//! are renormalised. A transform that mirrors (negative determinant) also reverses the
//! triangles' winding, as glTF requires, so the winding still agrees with the normals. All
//! primitives in `TRIANGLES`, `TRIANGLE_STRIP` and `TRIANGLE_FAN` mode are read, indexed or
//! not; points and lines are skipped with a warning. A mesh used by two nodes is stored
//! twice, once per placement. Vertices are never merged.
//!
//! Materials (the mapping to the Phong coefficients; `docs/gltf-materials.md` says why):
//!
//! | glTF                                     | phong                                   |
//! |------------------------------------------|-----------------------------------------|
//! | `baseColorFactor` (linear RGB; alpha dropped) | `kd`, and `ka = kd`                |
//! | `baseColorTexture` (sRGB, via its `texCoord` set) | `diffuse_texture` (multiplies `kd`) |
//! | `emissiveFactor` (linear RGB)            | `ke`                                    |
//! | `metallicFactor`, `roughnessFactor`, their texture, normal / occlusion / emissive textures, alpha | ignored |
//! | —                                        | `ks = 0`, `ns = 1`, `kr = 0`            |
//! | a primitive without material             | none ([`NO_INDEX`]): the scene's default |
//!
//! Texture coordinates: glTF's `v` runs down the image, [`MeshData`]'s runs up (as in OBJ),
//! so `v' = 1 − v`. Vertex colours (`COLOR_0`, linear) multiply the base colour in glTF; since
//! [`MeshData`]'s colours are used *as* `kd`, they are stored premultiplied by the material's
//! `baseColorFactor`, and when only some primitives have colours, the others get one colour
//! each, their `kd`, so that every triangle has one.
//!
//! Errors carry no line: glTF's JSON parser and validator report by JSON path, so a
//! [`MeshError::Malformed`] here has [`MeshPlace::File`] and the `gltf` crate's message.

use std::path::Path;

use ::gltf::mesh::Mode;
use glam::{DMat3, DMat4, DVec3};

use crate::color::linear_from_srgb;
use crate::io::mesh_error::{MeshError, MeshPlace};
use crate::material::Material;
use crate::mesh::{MeshData, MeshMaterial, NO_INDEX};
use crate::texture::Texture;

/// Reads the glTF file (`.gltf` or `.glb`) at `path`, with the buffers and images it refers
/// to (relative to its folder).
///
/// # Errors
///
/// [`MeshError::Read`] when the file cannot be read, and every error of [`parse_gltf`].
pub fn load_gltf(path: &Path) -> Result<MeshData, MeshError> {
    let bytes = std::fs::read(path).map_err(|source| MeshError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_gltf(&bytes, path)
}

/// Parses a glTF file held in memory (JSON text or GLB bytes); `path` names it in errors,
/// and buffers or images given by a relative URI are read from `path`'s folder (where there
/// is no file system, as on the web, only embedded data can be used).
///
/// # Errors
///
/// [`MeshError::Malformed`] (at [`MeshPlace::File`]) when the `gltf` crate rejects the
/// file, a buffer or image cannot be read or decoded, an index is out of range, a position
/// is not finite or the node hierarchy has a cycle; [`MeshError::Empty`] when the scene
/// holds no triangles.
pub fn parse_gltf(bytes: &[u8], path: &Path) -> Result<MeshData, MeshError> {
    parse_gltf_from(bytes, path, Some(path.parent().unwrap_or(Path::new("."))))
}

/// Parses a self-contained glTF file held in memory: its buffers and images must be
/// embedded (`data:` URIs, or the GLB's binary chunk), and no file is ever read, so it is
/// safe on input from strangers; `path` only names the file in errors.
///
/// # Errors
///
/// Those of [`parse_gltf`]; a buffer or image given by a file URI is
/// [`MeshError::Malformed`].
pub fn parse_gltf_embedded(bytes: &[u8], path: &Path) -> Result<MeshData, MeshError> {
    parse_gltf_from(bytes, path, None)
}

/// [`parse_gltf`] with the folder that relative URIs are read from, or `None` to read none.
fn parse_gltf_from(bytes: &[u8], path: &Path, base: Option<&Path>) -> Result<MeshData, MeshError> {
    let malformed = |message: String| MeshError::Malformed {
        path: path.to_path_buf(),
        place: MeshPlace::File,
        message,
    };
    let ::gltf::Gltf { document, blob } =
        read_document(bytes).map_err(|e| malformed(format!("not a valid glTF file: {e}")))?;
    let buffers = ::gltf::import_buffers(&document, base, blob)
        .map_err(|e| malformed(format!("cannot load a buffer: {e}")))?;
    let images = ::gltf::import_images(&document, base, &buffers)
        .map_err(|e| malformed(format!("cannot load an image: {e}")))?;

    let mut mesh = MeshData::default();
    for material in document.materials() {
        mesh.materials
            .push(mesh_material(&material, &images).map_err(&malformed)?);
    }

    let mut walker = Walker {
        buffers: &buffers,
        node_count: document.nodes().len(),
        any_colors: document
            .meshes()
            .flat_map(|m| m.primitives())
            .any(|p| p.get(&::gltf::Semantic::Colors(0)).is_some()),
        skipped_primitives: 0,
        mesh: &mut mesh,
    };
    for node in root_nodes(&document) {
        walker
            .visit(&node, DMat4::IDENTITY, 0)
            .map_err(&malformed)?;
    }
    let skipped = walker.skipped_primitives;

    if skipped > 0 {
        mesh.warnings.push(format!(
            "skipped {skipped} primitive(s) of points or lines; only triangles are rendered"
        ));
    }
    if mesh.position_indices.is_empty() {
        return Err(MeshError::Empty {
            path: path.to_path_buf(),
        });
    }
    // The per-corner index lists are empty when nothing uses them (MeshData's rule).
    if mesh.normals.is_empty() {
        mesh.normal_indices.clear();
    }
    if mesh.texcoords.is_empty() {
        mesh.texcoord_indices.clear();
    }
    if mesh.materials.is_empty() {
        mesh.material_indices.clear();
    }
    Ok(mesh)
}

/// Parses and validates the JSON (or GLB) of a glTF file, refusing first the files on which
/// the `gltf` crate (1.4) would panic instead of reporting an error: its validator indexes the
/// accessors with a primitive's `POSITION` before checking that index, and its importer
/// unwraps the percent-decoding of a relative URI, which fails when the bytes are not UTF-8;
/// and its GLB reader subtracts the 12-byte header from the file length the header states,
/// which overflows (a panic where overflow is checked) when that length is less than 12.
pub(crate) fn read_document(bytes: &[u8]) -> Result<::gltf::Gltf, String> {
    if let Some(&[_, _, _, _, l0, l1, l2, l3]) =
        bytes.strip_prefix(b"glTF").and_then(|h| h.get(..8))
    {
        let length = u32::from_le_bytes([l0, l1, l2, l3]);
        if length < 12 {
            return Err(format!(
                "the GLB header gives a length of {length} bytes, less than the 12 of the header itself"
            ));
        }
    }
    let gltf = ::gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| e.to_string())?;
    let json = gltf.document.as_json();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = primitive
                .attributes
                .get(&::gltf::json::validation::Checked::Valid(
                    ::gltf::json::mesh::Semantic::Positions,
                ));
            if let Some(index) = position
                && index.value() >= json.accessors.len()
            {
                return Err(format!(
                    "meshes[{m}].primitives[{p}].attributes.POSITION: accessor {} does not exist",
                    index.value()
                ));
            }
        }
    }
    let buffer_uris = json.buffers.iter().filter_map(|b| b.uri.as_deref());
    let image_uris = json.images.iter().filter_map(|i| i.uri.as_deref());
    for uri in buffer_uris.chain(image_uris) {
        if !uri.contains(':') && String::from_utf8(percent_decoded(uri)).is_err() {
            return Err(format!(
                "the URI \"{uri}\" does not percent-decode to UTF-8 text"
            ));
        }
    }
    let ::gltf::Gltf { document, blob } = gltf;
    let document = ::gltf::Document::from_json(document.into_json()).map_err(|e| e.to_string())?;
    Ok(::gltf::Gltf { document, blob })
}

/// The bytes of a URI with each `%` and two hex digits replaced by the byte they spell (other
/// `%` signs stay), as the `gltf` crate decodes a relative URI.
fn percent_decoded(uri: &str) -> Vec<u8> {
    let hex = |b: u8| char::from(b).to_digit(16).map(|d| d as u8);
    let bytes = uri.as_bytes();
    let mut decoded = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let escaped = (bytes[i] == b'%')
            .then(|| Some((hex(*bytes.get(i + 1)?)?, hex(*bytes.get(i + 2)?)?)))
            .flatten();
        match escaped {
            Some((high, low)) => {
                decoded.push(high << 4 | low);
                i += 3;
            }
            None => {
                decoded.push(bytes[i]);
                i += 1;
            }
        }
    }
    decoded
}

/// The `gltf` crate's validator does not check the component types of the indices, texture
/// coordinates and colours, and its readers hit `unreachable!` on one they do not take (a
/// `TEXCOORD_0` of `UNSIGNED_INT`, say): such a primitive is refused here first.
fn check_component_types(primitive: &::gltf::Primitive<'_>) -> Result<(), String> {
    use ::gltf::accessor::DataType::{F32, U8, U16, U32};
    use ::gltf::accessor::Dimensions::{Vec3, Vec4};
    let refuse = |what: &str, accessor: &::gltf::Accessor<'_>| {
        Err(format!(
            "{what} (accessor {}) has components of type {:?} in {:?}, which glTF does not allow there",
            accessor.index(),
            accessor.data_type(),
            accessor.dimensions()
        ))
    };
    // Its accessor iterator also computes `offset + stride · (count − 1)`, which overflows for
    // an empty accessor, and asserts (in debug builds) a stride no shorter than an element.
    let usable = |accessor: &::gltf::Accessor<'_>| {
        accessor.count() > 0
            && accessor
                .view()
                .and_then(|view| view.stride())
                .is_none_or(|stride| stride >= accessor.size())
    };
    let unusable = |what: &str, accessor: &::gltf::Accessor<'_>| {
        Err(format!(
            "{what} (accessor {}) has no elements, or a stride shorter than one",
            accessor.index()
        ))
    };
    if let Some(indices) = primitive.indices() {
        if !usable(&indices) {
            return unusable("the indices", &indices);
        }
        if !matches!(indices.data_type(), U8 | U16 | U32) {
            return refuse("the indices", &indices);
        }
    }
    for (semantic, accessor) in primitive.attributes() {
        if !usable(&accessor) {
            return unusable(&format!("the attribute {semantic:?}"), &accessor);
        }
        let allowed = match semantic {
            ::gltf::Semantic::Positions | ::gltf::Semantic::Normals => {
                accessor.data_type() == F32 && accessor.dimensions() == Vec3
            }
            ::gltf::Semantic::TexCoords(_) => {
                matches!(accessor.data_type(), U8 | U16 | F32)
                    && accessor.dimensions() == ::gltf::accessor::Dimensions::Vec2
            }
            ::gltf::Semantic::Colors(_) => {
                matches!(accessor.data_type(), U8 | U16 | F32)
                    && matches!(accessor.dimensions(), Vec3 | Vec4)
            }
            _ => true,
        };
        if !allowed {
            return refuse(&format!("the attribute {semantic:?}"), &accessor);
        }
    }
    Ok(())
}

/// The nodes to start from: the default scene's, else every scene's, else every node that
/// is no other node's child.
fn root_nodes(document: &::gltf::Document) -> Vec<::gltf::Node<'_>> {
    if let Some(scene) = document.default_scene() {
        return scene.nodes().collect();
    }
    if document.scenes().len() > 0 {
        return document.scenes().flat_map(|s| s.nodes()).collect();
    }
    let mut is_child = vec![false; document.nodes().len()];
    for node in document.nodes() {
        for child in node.children() {
            is_child[child.index()] = true;
        }
    }
    document
        .nodes()
        .filter(|node| !is_child[node.index()])
        .collect()
}

/// A glTF material as Phong coefficients (the table in the module docs).
fn mesh_material(
    material: &::gltf::Material<'_>,
    images: &[::gltf::image::Data],
) -> Result<MeshMaterial, String> {
    let pbr = material.pbr_metallic_roughness();
    let [r, g, b, _alpha] = pbr.base_color_factor().map(f64::from);
    let [er, eg, eb] = material.emissive_factor().map(f64::from);
    let mut coefficients = Material::diffuse(DVec3::new(r, g, b));
    coefficients.ke = DVec3::new(er, eg, eb);

    let name = match (material.name(), material.index()) {
        (Some(name), _) => name.to_string(),
        (None, Some(index)) => format!("material {index}"),
        (None, None) => "default".to_string(),
    };
    let diffuse_texture = match pbr.base_color_texture() {
        Some(info) => {
            let image = info.texture().source().index();
            let data = images.get(image).ok_or_else(|| {
                format!("material \"{name}\" uses image {image}, which is missing")
            })?;
            Some(
                texture_from_image(data)
                    .map_err(|e| format!("material \"{name}\": base colour texture: {e}"))?,
            )
        }
        None => None,
    };
    Ok(MeshMaterial {
        name,
        material: coefficients,
        diffuse_texture,
        ka_from_file: false,
    })
}

/// A decoded glTF image as a linear-RGB [`Texture`].
///
/// glTF base colour textures are sRGB-encoded: 8- and 16-bit channels are scaled to `[0, 1]`
/// and decoded with [`linear_from_srgb`]; 32-bit float channels are taken as linear. Grey
/// images give grey texels; alpha is dropped.
fn texture_from_image(image: &::gltf::image::Data) -> Result<Texture, String> {
    use ::gltf::image::Format;

    // (channels, bytes per channel) of each layout the image decoder can hand over.
    let (channels, channel_bytes) = match image.format {
        Format::R8 => (1, 1),
        Format::R8G8 => (2, 1),
        Format::R8G8B8 => (3, 1),
        Format::R8G8B8A8 => (4, 1),
        Format::R16 => (1, 2),
        Format::R16G16 => (2, 2),
        Format::R16G16B16 => (3, 2),
        Format::R16G16B16A16 => (4, 2),
        Format::R32G32B32FLOAT => (3, 4),
        Format::R32G32B32A32FLOAT => (4, 4),
    };
    // Images in data URIs are decoded by the gltf crate before the scene's budget sees them;
    // the size limit is applied here, before the 12-byte-a-texel linear copy is made.
    let largest = crate::texture::MAX_TEXTURE_SIZE;
    if image.width > largest || image.height > largest {
        return Err(format!(
            "the image is {}×{} texels; at most {largest}×{largest} are allowed",
            image.width, image.height
        ));
    }
    let texel_count = image.width as usize * image.height as usize;
    let stride = channels * channel_bytes;
    if texel_count == 0 || image.pixels.len() != texel_count * stride {
        return Err(format!(
            "a {}×{} image has {} bytes of pixels; expected {}",
            image.width,
            image.height,
            image.pixels.len(),
            texel_count * stride
        ));
    }

    // Every 8-bit value decodes the same way: decode the 256 of them once.
    let srgb8: Vec<f32> = (0..=255u8)
        .map(|v| linear_from_srgb(f64::from(v) / 255.0) as f32)
        .collect();
    let channel = |raw: &[u8]| -> f32 {
        match channel_bytes {
            1 => srgb8[usize::from(raw[0])],
            // The decoder stores wider channels in the machine's byte order.
            2 => linear_from_srgb(f64::from(u16::from_ne_bytes([raw[0], raw[1]])) / 65535.0) as f32,
            _ => f32::from_ne_bytes([raw[0], raw[1], raw[2], raw[3]]),
        }
    };
    let texels = image
        .pixels
        .chunks_exact(stride)
        .map(|texel| {
            let value = |c: usize| channel(&texel[c * channel_bytes..(c + 1) * channel_bytes]);
            if channels < 3 {
                let grey = value(0);
                [grey; 3]
            } else {
                [value(0), value(1), value(2)]
            }
        })
        .collect();
    Ok(Texture {
        width: image.width,
        height: image.height,
        texels,
    })
}

/// Walks the node tree, appending each primitive's triangles to `mesh`.
struct Walker<'a> {
    buffers: &'a [::gltf::buffer::Data],
    /// A path from a root longer than this must repeat a node: the file has a cycle.
    node_count: usize,
    /// Whether any primitive of the file has vertex colours (then every triangle gets one).
    any_colors: bool,
    skipped_primitives: usize,
    mesh: &'a mut MeshData,
}

impl Walker<'_> {
    fn visit(
        &mut self,
        node: &::gltf::Node<'_>,
        parent_from_world: DMat4,
        depth: usize,
    ) -> Result<(), String> {
        if depth > self.node_count {
            return Err(format!(
                "the node hierarchy has a cycle through node {}",
                node.index()
            ));
        }
        // world_from_node = world_from_parent · parent_from_node.
        let parent_from_node = DMat4::from_cols_array_2d(
            &node
                .transform()
                .matrix()
                .map(|column| column.map(f64::from)),
        );
        let world_from_node = parent_from_world * parent_from_node;
        if let Some(mesh) = node.mesh() {
            for (index, primitive) in mesh.primitives().enumerate() {
                self.add_primitive(&primitive, world_from_node)
                    .map_err(|e| {
                        let name = mesh.name().map_or(String::new(), |n| format!(" \"{n}\""));
                        format!("mesh {}{name}, primitive {index}: {e}", mesh.index())
                    })?;
            }
        }
        for child in node.children() {
            self.visit(&child, world_from_node, depth + 1)?;
        }
        Ok(())
    }

    fn add_primitive(
        &mut self,
        primitive: &::gltf::Primitive<'_>,
        world_from_object: DMat4,
    ) -> Result<(), String> {
        let mode = primitive.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            self.skipped_primitives += 1;
            return Ok(());
        }
        check_component_types(primitive)?;
        let buffers = self.buffers;
        let reader = primitive.reader(|buffer| buffers.get(buffer.index()).map(|data| &data[..]));
        let mesh = &mut *self.mesh;

        // Positions, moved into the world.
        let first_position = mesh.positions.len() as u32;
        let positions = reader
            .read_positions()
            .ok_or("the primitive has no POSITION attribute")?;
        for p in positions {
            let world = world_from_object.transform_point3(DVec3::from(p.map(f64::from)));
            let world = world.as_vec3();
            if !world.is_finite() {
                return Err(format!(
                    "the position {p:?} is not a finite point after the node transform"
                ));
            }
            mesh.positions.push(world.to_array());
        }
        let vertex_count = mesh.positions.len() as u32 - first_position;

        // Normals, turned by the inverse transpose; dropped (for the renderer to compute)
        // where the transform squashes space flat and has no inverse.
        let linear = DMat3::from_mat4(world_from_object);
        let determinant = linear.determinant();
        let first_normal = mesh.normals.len() as u32;
        let has_normals = match reader.read_normals() {
            Some(normals) if determinant != 0.0 && determinant.is_finite() => {
                let normal_matrix = linear.inverse().transpose();
                for n in normals {
                    let world = (normal_matrix * DVec3::from(n.map(f64::from))).normalize_or_zero();
                    mesh.normals.push(world.as_vec3().to_array());
                }
                mesh.normals.len() as u32 - first_normal == vertex_count
            }
            _ => false,
        };

        // Texture coordinates of the set the base colour texture uses, flipped to v upwards.
        let material = primitive.material();
        let set = material
            .pbr_metallic_roughness()
            .base_color_texture()
            .map_or(0, |info| info.tex_coord());
        let first_texcoord = mesh.texcoords.len() as u32;
        let has_texcoords = match reader.read_tex_coords(set) {
            Some(texcoords) => {
                for [u, v] in texcoords.into_f32() {
                    mesh.texcoords.push([u, 1.0 - v]);
                }
                mesh.texcoords.len() as u32 - first_texcoord == vertex_count
            }
            None => false,
        };

        // Vertex colours as kd: COLOR_0 times the base colour factor (see the module docs).
        let kd = match material.index() {
            Some(_) => {
                let [r, g, b, _] = material.pbr_metallic_roughness().base_color_factor();
                [r, g, b]
            }
            None => Material::mesh_default().kd.as_vec3().to_array(),
        };
        let first_color = mesh.colors.len() as u32;
        let mut per_vertex_colors = false;
        if let Some(colors) = reader.read_colors(0) {
            for [r, g, b] in colors.into_rgb_f32() {
                mesh.colors.push([r * kd[0], g * kd[1], b * kd[2]]);
            }
            per_vertex_colors = mesh.colors.len() as u32 - first_color == vertex_count;
            if !per_vertex_colors {
                mesh.colors.truncate(first_color as usize); // of the wrong length: unusable
            }
        }
        if self.any_colors && !per_vertex_colors {
            mesh.colors.push(kd); // one colour for the whole primitive
        }

        // The corners, as triangles of the primitive's own vertex numbers.
        let corners: Vec<u32> = match reader.read_indices() {
            Some(indices) => indices.into_u32().collect(),
            None => (0..vertex_count).collect(),
        };
        if let Some(&bad) = corners.iter().find(|&&i| i >= vertex_count) {
            return Err(format!(
                "index {bad} is out of range; the primitive has {vertex_count} vertices"
            ));
        }
        let mut triangles: Vec<[u32; 3]> = match mode {
            Mode::TriangleStrip => (0..corners.len().saturating_sub(2))
                .map(|i| {
                    // glTF: {v_i, v_(i+1+i%2), v_(i+2−i%2)}: every other triangle is turned
                    // round so that all of them wind the same way.
                    let (a, b) = if i % 2 == 0 { (1, 2) } else { (2, 1) };
                    [corners[i], corners[i + a], corners[i + b]]
                })
                .collect(),
            // glTF's {v_(i+1), v_(i+2), v_0}, started at v_0: the fan (v0, vk, vk+1) of SPEC §3.
            Mode::TriangleFan => (1..corners.len().saturating_sub(1))
                .map(|k| [corners[0], corners[k], corners[k + 1]])
                .collect(),
            _ => corners
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect(),
        };
        if determinant < 0.0 {
            for triangle in &mut triangles {
                triangle.swap(1, 2);
            }
        }

        let material_index = material.index().map_or(NO_INDEX, |i| i as u32);
        let offset = |first: u32, present: bool, t: [u32; 3]| {
            if present {
                t.map(|i| first + i)
            } else {
                [NO_INDEX; 3]
            }
        };
        for t in triangles {
            mesh.position_indices.push(t.map(|i| first_position + i));
            mesh.normal_indices
                .push(offset(first_normal, has_normals, t));
            mesh.texcoord_indices
                .push(offset(first_texcoord, has_texcoords, t));
            if per_vertex_colors {
                mesh.color_indices.push(t.map(|i| first_color + i));
            } else if self.any_colors {
                mesh.color_indices.push([first_color; 3]);
            }
            mesh.material_indices.push(material_index);
        }
        // Attributes of the wrong length are not used: drop what was read of them.
        if !has_normals {
            mesh.normals.truncate(first_normal as usize);
        }
        if !has_texcoords {
            mesh.texcoords.truncate(first_texcoord as usize);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_image_wider_than_the_texture_limit_is_refused_before_it_is_converted() {
        // A grey image one texel wider than 16384: 16385 bytes of pixels, a 16385 × 1 texture
        // would be 196 KB, but the limit is on each side, as for MTL textures.
        let image = ::gltf::image::Data {
            pixels: vec![128; 16_385],
            format: ::gltf::image::Format::R8,
            width: 16_385,
            height: 1,
        };
        let error = texture_from_image(&image).unwrap_err();
        assert_eq!(
            error,
            "the image is 16385×1 texels; at most 16384×16384 are allowed"
        );
    }

    /// Standard base64 with padding (RFC 4648), for data URIs.
    fn base64(bytes: &[u8]) -> String {
        const ALPHABET: &[u8; 64] =
            b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::new();
        for chunk in bytes.chunks(3) {
            let b = [
                chunk[0],
                *chunk.get(1).unwrap_or(&0),
                *chunk.get(2).unwrap_or(&0),
            ];
            let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
            for k in 0..4 {
                if k <= chunk.len() {
                    out.push(ALPHABET[(n >> (18 - 6 * k) & 63) as usize] as char);
                } else {
                    out.push('=');
                }
            }
        }
        out
    }

    #[test]
    fn the_test_base64_encoder_matches_rfc_4648() {
        // RFC 4648 §10 test vectors.
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }

    /// Builds the buffer, buffer views and accessors of a small glTF file.
    #[derive(Default)]
    struct Builder {
        buffer: Vec<u8>,
        views: Vec<String>,
        accessors: Vec<String>,
    }

    impl Builder {
        /// Adds `bytes` as a buffer view (4-byte aligned) and returns its index.
        fn view(&mut self, bytes: &[u8]) -> usize {
            while !self.buffer.len().is_multiple_of(4) {
                self.buffer.push(0);
            }
            self.views.push(format!(
                r#"{{"buffer":0,"byteOffset":{},"byteLength":{}}}"#,
                self.buffer.len(),
                bytes.len()
            ));
            self.buffer.extend_from_slice(bytes);
            self.views.len() - 1
        }

        /// Adds float vectors (VEC2 or VEC3) as an accessor and returns its index.
        fn floats<const N: usize>(&mut self, data: &[[f32; N]]) -> usize {
            let bytes: Vec<u8> = data
                .iter()
                .flatten()
                .flat_map(|v| v.to_le_bytes())
                .collect();
            let view = self.view(&bytes);
            let min: Vec<f32> = (0..N)
                .map(|c| data.iter().map(|v| v[c]).fold(f32::INFINITY, f32::min))
                .collect();
            let max: Vec<f32> = (0..N)
                .map(|c| data.iter().map(|v| v[c]).fold(f32::NEG_INFINITY, f32::max))
                .collect();
            self.accessors.push(format!(
                r#"{{"bufferView":{view},"componentType":5126,"count":{},"type":"VEC{N}","min":{min:?},"max":{max:?}}}"#,
                data.len()
            ));
            self.accessors.len() - 1
        }

        /// Adds 16-bit indices as an accessor and returns its index.
        fn indices(&mut self, data: &[u16]) -> usize {
            let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
            let view = self.view(&bytes);
            self.accessors.push(format!(
                r#"{{"bufferView":{view},"componentType":5123,"count":{},"type":"SCALAR"}}"#,
                data.len()
            ));
            self.accessors.len() - 1
        }

        /// The glTF JSON: the buffer as a data URI, then `rest` (meshes, nodes, scenes, …).
        fn json(&self, rest: &str) -> String {
            format!(
                r#"{{"asset":{{"version":"2.0"}},
                "buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{}"}}],
                "bufferViews":[{}],"accessors":[{}],{rest}}}"#,
                self.buffer.len(),
                base64(&self.buffer),
                self.views.join(","),
                self.accessors.join(",")
            )
        }
    }

    fn parse(json: &str) -> Result<MeshData, MeshError> {
        parse_gltf(json.as_bytes(), Path::new("t.gltf"))
    }

    fn assert_close(actual: [f32; 3], expected: [f32; 3]) {
        for c in 0..3 {
            assert!(
                (actual[c] - expected[c]).abs() < 1e-6,
                "{actual:?} is not {expected:?}"
            );
        }
    }

    const TRIANGLE: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

    /// One triangle (positions only) in mesh 0, placed by one node with `node` fields.
    fn one_triangle(node: &str) -> String {
        let mut b = Builder::default();
        let positions = b.floats(&TRIANGLE);
        b.json(&format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{positions}}}}}]}}],
            "nodes":[{{"mesh":0{node}}}],"scenes":[{{"nodes":[0]}}],"scene":0"#
        ))
    }

    #[test]
    fn a_single_unindexed_triangle_is_read_as_it_is() {
        let mesh = parse(&one_triangle("")).unwrap();
        assert_eq!(mesh.positions, TRIANGLE.to_vec());
        assert_eq!(mesh.position_indices, vec![[0, 1, 2]]);
        assert!(mesh.normals.is_empty() && mesh.normal_indices.is_empty());
        assert!(mesh.texcoords.is_empty() && mesh.texcoord_indices.is_empty());
        assert!(mesh.colors.is_empty() && mesh.color_indices.is_empty());
        // No materials in the file: no material indices either.
        assert!(mesh.materials.is_empty() && mesh.material_indices.is_empty());
        assert!(mesh.warnings.is_empty());
    }

    #[test]
    fn an_indexed_quad_gives_two_triangles_sharing_vertices() {
        let mut b = Builder::default();
        let positions = b.floats(&[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ]);
        let normals = b.floats(&[[0.0, 0.0, 1.0]; 4]);
        let indices = b.indices(&[0, 1, 2, 0, 2, 3]);
        let json = b.json(&format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{positions},"NORMAL":{normals}}},"indices":{indices}}}]}}],
            "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}]"#
        ));
        let mesh = parse(&json).unwrap();
        assert_eq!(mesh.positions.len(), 4);
        assert_eq!(mesh.position_indices, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(mesh.normals, vec![[0.0, 0.0, 1.0]; 4]);
        assert_eq!(mesh.normal_indices, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn a_node_translation_and_scale_move_the_positions() {
        // p' = T + S·p with S = diag(2, 3, 4), T = (1, 2, 3):
        // (0,0,0) → (1,2,3); (1,0,0) → (3,2,3); (0,1,0) → (1,5,3).
        let mesh = parse(&one_triangle(r#","translation":[1,2,3],"scale":[2,3,4]"#)).unwrap();
        assert_eq!(
            mesh.positions,
            vec![[1.0, 2.0, 3.0], [3.0, 2.0, 3.0], [1.0, 5.0, 3.0]]
        );
    }

    #[test]
    fn normals_follow_the_inverse_transpose_and_are_renormalised() {
        let mut b = Builder::default();
        let positions = b.floats(&TRIANGLE);
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let normals = b.floats(&[[s, s, 0.0]; 3]);
        let json = b.json(&format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{positions},"NORMAL":{normals}}}}}]}}],
            "nodes":[{{"mesh":0,"scale":[2,1,1]}}],"scenes":[{{"nodes":[0]}}]"#
        ));
        let mesh = parse(&json).unwrap();
        // The inverse transpose of diag(2,1,1) is diag(1/2,1,1): (1,1,0)/√2 → (1/2,1,0)/√2,
        // whose direction is (1/2,1,0)/|(1/2,1,0)| = (0.5, 1, 0)/1.118034 = (0.447214, 0.894427, 0).
        // (Scaling the normal like a position, (2,1,0), would tilt it the wrong way.)
        assert_close(mesh.normals[0], [0.447_213_6, 0.894_427_2, 0.0]);
        assert_eq!(mesh.normal_indices, vec![[0, 1, 2]]);
    }

    #[test]
    fn a_child_node_is_placed_by_its_parent_after_its_own_transform() {
        let mut b = Builder::default();
        let positions = b.floats(&TRIANGLE);
        let normals = b.floats(&[[1.0, 0.0, 0.0]; 3]);
        // The child turns 90° about z (quaternion (0, 0, sin 45°, cos 45°)); the parent then
        // moves it by (10, 0, 0): (1,0,0) → (0,1,0) → (10,1,0); (0,1,0) → (−1,0,0) → (9,0,0).
        // The normal (1,0,0) turns to (0,1,0) and is not moved.
        let h = std::f32::consts::FRAC_1_SQRT_2;
        let json = b.json(&format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{positions},"NORMAL":{normals}}}}}]}}],
            "nodes":[{{"children":[1],"translation":[10,0,0]}},{{"mesh":0,"rotation":[0,0,{h},{h}]}}],
            "scenes":[{{"nodes":[0]}}],"scene":0"#
        ));
        let mesh = parse(&json).unwrap();
        assert_close(mesh.positions[0], [10.0, 0.0, 0.0]);
        assert_close(mesh.positions[1], [10.0, 1.0, 0.0]);
        assert_close(mesh.positions[2], [9.0, 0.0, 0.0]);
        assert_close(mesh.normals[0], [0.0, 1.0, 0.0]);
    }

    #[test]
    fn a_node_matrix_is_applied_column_by_column() {
        // glTF matrices are column-major: the last four numbers are the translation (5,6,7).
        let mesh = parse(&one_triangle(
            r#","matrix":[1,0,0,0, 0,1,0,0, 0,0,1,0, 5,6,7,1]"#,
        ))
        .unwrap();
        assert_eq!(mesh.positions[1], [6.0, 6.0, 7.0]);
    }

    #[test]
    fn a_mirroring_transform_reverses_the_winding() {
        let mesh = parse(&one_triangle(r#","scale":[-1,1,1]"#)).unwrap();
        assert_eq!(
            mesh.positions,
            vec![[0.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        );
        // (0,1,2) wound counter-clockwise seen from +z becomes clockwise when mirrored;
        // reversed to (0,2,1) it is counter-clockwise again.
        assert_eq!(mesh.position_indices, vec![[0, 2, 1]]);
    }

    #[test]
    fn only_the_default_scene_is_read() {
        let mut b = Builder::default();
        let positions = b.floats(&TRIANGLE);
        let json = b.json(&format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{positions}}}}}]}}],
            "nodes":[{{"mesh":0}},{{"mesh":0,"translation":[0,0,5]}}],
            "scenes":[{{"nodes":[0]}},{{"nodes":[1]}}],"scene":1"#
        ));
        let mesh = parse(&json).unwrap();
        assert_eq!(mesh.triangle_count(), 1);
        assert_eq!(mesh.positions[0], [0.0, 0.0, 5.0]);
    }

    #[test]
    fn without_scenes_every_root_node_is_read() {
        let mut b = Builder::default();
        let positions = b.floats(&TRIANGLE);
        // Node 0 is the parent of node 1, node 2 stands alone: roots are 0 and 2, and node 1
        // is reached once, through node 0 — three triangles in all.
        let json = b.json(&format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{positions}}}}}]}}],
            "nodes":[{{"mesh":0,"children":[1]}},{{"mesh":0}},{{"mesh":0}}]"#
        ));
        assert_eq!(parse(&json).unwrap().triangle_count(), 3);
    }

    #[test]
    fn strips_and_fans_become_triangles_and_points_are_skipped() {
        let mut b = Builder::default();
        let square = b.floats(&[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ]);
        let json = b.json(&format!(
            r#""meshes":[{{"primitives":[
                {{"attributes":{{"POSITION":{square}}},"mode":5}},
                {{"attributes":{{"POSITION":{square}}},"mode":6}},
                {{"attributes":{{"POSITION":{square}}},"mode":0}},
                {{"attributes":{{"POSITION":{square}}},"mode":1}}]}}],
            "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}]"#
        ));
        let mesh = parse(&json).unwrap();
        // Strip 0 1 2 3: {v0, v1, v2}, then {v1, v3, v2} (turned round); both wind
        // counter-clockwise seen from +z. Fan 0 1 2 3 (vertices 4..8): (4,5,6), (4,6,7).
        assert_eq!(
            mesh.position_indices,
            vec![[0, 1, 2], [1, 3, 2], [4, 5, 6], [4, 6, 7]]
        );
        assert_eq!(
            mesh.warnings,
            vec!["skipped 2 primitive(s) of points or lines; only triangles are rendered"]
        );
    }

    #[test]
    fn a_base_colour_factor_becomes_kd_and_ka_and_the_emissive_factor_ke() {
        let mut b = Builder::default();
        let positions = b.floats(&TRIANGLE);
        let json = b.json(&format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{positions}}},"material":0}},
                                       {{"attributes":{{"POSITION":{positions}}}}}]}}],
            "materials":[{{"name":"brick","pbrMetallicRoughness":{{"baseColorFactor":[0.5,0.25,1.0,0.3],
                "metallicFactor":1.0,"roughnessFactor":0.2}},"emissiveFactor":[0.125,0,0]}}],
            "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}]"#
        ));
        let mesh = parse(&json).unwrap();
        assert_eq!(mesh.materials.len(), 1);
        let brick = &mesh.materials[0];
        assert_eq!(brick.name, "brick");
        assert_eq!(brick.material.kd, DVec3::new(0.5, 0.25, 1.0));
        assert_eq!(brick.material.ka, DVec3::new(0.5, 0.25, 1.0));
        assert_eq!(brick.material.ke, DVec3::new(0.125, 0.0, 0.0));
        assert_eq!(brick.material.ks, DVec3::ZERO);
        assert_eq!(brick.material.ns, 1.0);
        assert_eq!(brick.material.kr, DVec3::ZERO);
        assert!(brick.diffuse_texture.is_none());
        assert!(!brick.ka_from_file);
        // The second primitive has no material: the scene's default applies.
        assert_eq!(mesh.material_indices, vec![0, NO_INDEX]);
    }

    /// A 2×2 RGB PNG: top row red (255,0,0), grey (128,128,128); bottom row black, white.
    fn two_by_two_png() -> Vec<u8> {
        let mut png_bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut png_bytes, 2, 2);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().unwrap();
        writer
            .write_image_data(&[255, 0, 0, 128, 128, 128, 0, 0, 0, 255, 255, 255])
            .unwrap();
        writer.finish().unwrap();
        png_bytes
    }

    #[test]
    fn a_base_colour_texture_is_decoded_to_linear_texels_and_v_is_flipped() {
        let mut b = Builder::default();
        let positions = b.floats(&TRIANGLE);
        let texcoords = b.floats(&[[0.0, 0.0], [1.0, 0.25], [0.5, 1.0]]);
        let json = b.json(&format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{positions},"TEXCOORD_0":{texcoords}}},"material":0}}]}}],
            "materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}}}}],
            "textures":[{{"source":0}}],
            "images":[{{"uri":"data:image/png;base64,{}"}}],
            "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}]"#,
            base64(&two_by_two_png())
        ));
        let mesh = parse(&json).unwrap();
        // v' = 1 − v: 0 → 1, 0.25 → 0.75, 1 → 0.
        assert_eq!(mesh.texcoords, vec![[0.0, 1.0], [1.0, 0.75], [0.5, 0.0]]);
        assert_eq!(mesh.texcoord_indices, vec![[0, 1, 2]]);
        let material = &mesh.materials[0];
        assert_eq!(material.name, "material 0");
        // No baseColorFactor: glTF's default, 1.
        assert_eq!(material.material.kd, DVec3::ONE);
        let texture = material.diffuse_texture.as_ref().unwrap();
        assert_eq!((texture.width, texture.height), (2, 2));
        // sRGB 128/255 = 0.501961 → ((0.501961 + 0.055)/1.055)^2.4 = 0.215861 (as in PLY).
        let grey = 0.215_861;
        let expected = [
            [1.0, 0.0, 0.0],
            [grey, grey, grey],
            [0.0, 0.0, 0.0],
            [1.0, 1.0, 1.0],
        ];
        for (texel, want) in texture.texels.iter().zip(expected) {
            for c in 0..3 {
                assert!((texel[c] - want[c]).abs() < 1e-5, "{texel:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn vertex_colours_are_premultiplied_by_the_base_colour_and_others_get_their_kd() {
        let mut b = Builder::default();
        let positions = b.floats(&TRIANGLE);
        let colors = b.floats(&[[1.0, 1.0, 1.0], [0.5, 0.5, 0.5], [0.0, 1.0, 0.0]]);
        let json = b.json(&format!(
            r#""meshes":[{{"primitives":[
                {{"attributes":{{"POSITION":{positions},"COLOR_0":{colors}}},"material":0}},
                {{"attributes":{{"POSITION":{positions}}},"material":0}}]}}],
            "materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.5,1,0.25,1]}}}}],
            "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}]"#
        ));
        let mesh = parse(&json).unwrap();
        // (1,1,1)·(0.5,1,0.25) = (0.5,1,0.25); (0.5,0.5,0.5)·… = (0.25,0.5,0.125);
        // (0,1,0)·… = (0,1,0); then the second primitive's one colour, its kd (0.5,1,0.25).
        assert_eq!(
            mesh.colors,
            vec![
                [0.5, 1.0, 0.25],
                [0.25, 0.5, 0.125],
                [0.0, 1.0, 0.0],
                [0.5, 1.0, 0.25]
            ]
        );
        assert_eq!(mesh.color_indices, vec![[0, 1, 2], [3, 3, 3]]);
    }

    #[test]
    fn a_glb_file_reads_like_its_json() {
        let mut b = Builder::default();
        let positions = b.floats(&TRIANGLE);
        let json = format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{}}}],
            "bufferViews":[{}],"accessors":[{}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":{positions}}}}}]}}],
            "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}]}}"#,
            b.buffer.len(),
            b.views.join(","),
            b.accessors.join(",")
        );
        // GLB: a 12-byte header ("glTF", version 2, total length), then chunks of
        // (length, type, data), the JSON padded with spaces and the BIN with zeros to 4 bytes.
        let mut json_chunk = json.into_bytes();
        while json_chunk.len() % 4 != 0 {
            json_chunk.push(b' ');
        }
        let bin_chunk = b.buffer.clone(); // 36 bytes of floats: already a multiple of 4
        let total = 12 + 8 + json_chunk.len() + 8 + bin_chunk.len();
        let mut glb = Vec::new();
        glb.extend_from_slice(b"glTF");
        glb.extend_from_slice(&2u32.to_le_bytes());
        glb.extend_from_slice(&(total as u32).to_le_bytes());
        glb.extend_from_slice(&(json_chunk.len() as u32).to_le_bytes());
        glb.extend_from_slice(b"JSON");
        glb.extend_from_slice(&json_chunk);
        glb.extend_from_slice(&(bin_chunk.len() as u32).to_le_bytes());
        glb.extend_from_slice(b"BIN\0");
        glb.extend_from_slice(&bin_chunk);

        let mesh = parse_gltf(&glb, Path::new("t.glb")).unwrap();
        assert_eq!(mesh.positions, TRIANGLE.to_vec());
        assert_eq!(mesh.position_indices, vec![[0, 1, 2]]);
    }

    #[test]
    fn load_gltf_reads_an_external_buffer_next_to_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let mut b = Builder::default();
        let positions = b.floats(&TRIANGLE);
        std::fs::write(dir.path().join("triangle.bin"), &b.buffer).unwrap();
        let json = format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{},"uri":"triangle.bin"}}],
            "bufferViews":[{}],"accessors":[{}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":{positions}}}}}]}}],
            "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}]}}"#,
            b.buffer.len(),
            b.views.join(","),
            b.accessors.join(",")
        );
        let path = dir.path().join("triangle.gltf");
        std::fs::write(&path, json).unwrap();
        assert_eq!(load_gltf(&path).unwrap().positions, TRIANGLE.to_vec());
        // Without the .bin, the file cannot be used.
        std::fs::remove_file(dir.path().join("triangle.bin")).unwrap();
        let error = load_gltf(&path).unwrap_err();
        assert!(
            matches!(&error, MeshError::Malformed { place: MeshPlace::File, message, .. }
                if message.starts_with("cannot load a buffer")),
            "{error}"
        );
    }

    #[test]
    fn text_that_is_not_gltf_is_an_error_naming_the_file() {
        let error = parse("{\"asset\": ").unwrap_err();
        assert!(matches!(
            error,
            MeshError::Malformed {
                place: MeshPlace::File,
                ..
            }
        ));
        assert!(
            error
                .to_string()
                .starts_with("t.gltf: not a valid glTF file: "),
            "{error}"
        );
    }

    #[test]
    fn an_index_out_of_range_says_how_many_vertices_the_primitive_has() {
        let mut b = Builder::default();
        let positions = b.floats(&TRIANGLE);
        let indices = b.indices(&[0, 1, 3]);
        let json = b.json(&format!(
            r#""meshes":[{{"name":"bad","primitives":[{{"attributes":{{"POSITION":{positions}}},"indices":{indices}}}]}}],
            "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}]"#
        ));
        let error = parse(&json).unwrap_err().to_string();
        assert_eq!(
            error,
            "t.gltf: mesh 0 \"bad\", primitive 0: index 3 is out of range; the primitive has 3 vertices"
        );
    }

    #[test]
    fn a_scene_of_points_only_is_an_empty_mesh() {
        let mut b = Builder::default();
        let positions = b.floats(&TRIANGLE);
        let json = b.json(&format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{positions}}},"mode":0}}]}}],
            "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}]"#
        ));
        assert!(matches!(parse(&json), Err(MeshError::Empty { .. })));
    }

    #[test]
    fn a_node_hierarchy_with_a_cycle_is_an_error_not_a_hang() {
        let mut b = Builder::default();
        let positions = b.floats(&TRIANGLE);
        let json = b.json(&format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{positions}}}}}]}}],
            "nodes":[{{"mesh":0,"children":[1]}},{{"children":[0]}}],"scenes":[{{"nodes":[0]}}]"#
        ));
        // The gltf crate does not check for cycles; the walk does, by depth.
        let error = parse(&json).unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::Malformed {
                    place: MeshPlace::File,
                    ..
                }
            ),
            "{error}"
        );
        assert_eq!(
            error.to_string(),
            "t.gltf: the node hierarchy has a cycle through node 1"
        );
    }

    #[test]
    fn a_missing_file_is_a_read_error() {
        let error = load_gltf(Path::new("no/such/scene.glb")).unwrap_err();
        assert!(matches!(error, MeshError::Read { .. }), "{error}");
    }

    #[test]
    fn the_embedded_reader_refuses_a_buffer_in_a_file() {
        // `data.bin` exists next to the named file, so only the policy can stop the read.
        let folder = tempfile::tempdir().unwrap();
        std::fs::write(folder.path().join("data.bin"), [0u8; 4]).unwrap();
        let json = r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"data.bin","byteLength":4}]}"#;
        let error =
            parse_gltf_embedded(json.as_bytes(), &folder.path().join("t.gltf")).unwrap_err();
        assert!(
            error.to_string().contains("cannot load a buffer"),
            "{error}"
        );
    }
}
