//! Every input the fuzzers (`fuzz/`, see FUZZING.md) found to crash, hang or exhaust memory,
//! fed to the public API exactly as found: each must now give a clear error (or a correct
//! result), never a panic.

use std::path::Path;

use phong::io::{MeshError, MeshPlace, parse_gltf, parse_gltf_embedded};

/// The bytes of a file under `tests/fuzz-regressions/`.
fn regression(name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz-regressions")
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The message of a `Malformed` error for the whole file, or a panic naming what came instead.
fn malformed_message(result: Result<phong::mesh::MeshData, MeshError>) -> String {
    match result {
        Err(MeshError::Malformed {
            place: MeshPlace::File,
            message,
            ..
        }) => message,
        other => panic!("expected a malformed-file error, got {other:?}"),
    }
}

#[test]
fn a_gltf_primitive_whose_position_accessor_does_not_exist_is_an_error() {
    // Found by the gltf target: the primitive's POSITION is accessor 0 but the mutated file
    // has no `accessors` array; gltf-json 1.4's validator indexed it and panicked.
    let bytes = regression("gltf-position-accessor-missing.gltf");
    let message = malformed_message(parse_gltf_embedded(&bytes, Path::new("fuzz.gltf")));
    assert!(
        message.contains("POSITION: accessor 0 does not exist"),
        "{message}"
    );
}

#[test]
fn a_gltf_buffer_uri_that_percent_decodes_to_invalid_utf8_is_an_error() {
    // `%ff` decodes to the byte 0xFF, which is not UTF-8; the gltf crate's importer unwrapped
    // that decoding and panicked. Both entry points (with and without a folder) refuse it.
    let bytes = regression("gltf-uri-not-utf8.gltf");
    for result in [
        parse_gltf(&bytes, Path::new("/nonexistent/fuzz.gltf")),
        parse_gltf_embedded(&bytes, Path::new("fuzz.gltf")),
    ] {
        let message = malformed_message(result);
        assert!(message.contains("\"%ff\""), "{message}");
    }
}

#[test]
fn a_glb_whose_header_length_is_shorter_than_the_header_is_an_error() {
    // Found by the gltf target: `glTF`, version 2, then a total length of 0; the gltf crate
    // computed `length − 12` and overflowed (a panic with overflow checks, as in tests).
    let bytes = regression("glb-length-below-header.glb");
    assert_eq!(&bytes[..12], b"glTF\x02\x00\x00\x00\x00\x00\x00\x00");
    let message = malformed_message(parse_gltf_embedded(&bytes, Path::new("fuzz.glb")));
    assert!(
        message.contains("a length of 0 bytes, less than the 12 of the header"),
        "{message}"
    );
}

#[test]
fn a_gltf_texcoord_accessor_of_unsigned_int_is_an_error() {
    // Found by the gltf target: the GLB seed with TEXCOORD_0's componentType mutated to 5125
    // (UNSIGNED_INT), which glTF does not allow for texture coordinates; the gltf crate's
    // reader reached `unreachable!`.
    let bytes = regression("glb-texcoord-unsigned-int.glb");
    let message = malformed_message(parse_gltf_embedded(&bytes, Path::new("fuzz.glb")));
    assert!(
        message.contains("TexCoords(0) (accessor 2) has components of type U32"),
        "{message}"
    );
}

#[test]
fn a_gltf_indices_accessor_with_no_elements_is_an_error() {
    // Found by the gltf target: the GLB seed with the indices accessor's `count` mutated to 0;
    // the gltf crate's accessor iterator computed `count − 1` and overflowed.
    let bytes = regression("glb-accessor-count-zero.glb");
    let message = malformed_message(parse_gltf_embedded(&bytes, Path::new("fuzz.glb")));
    assert!(
        message.contains("the indices (accessor 4) has no elements"),
        "{message}"
    );
}

#[test]
fn a_ply_header_that_promises_billions_of_elements_is_an_error_not_an_abort() {
    // 4e9 vertices and 4e9 faces over 12 bytes of data: reserving room for what the header
    // promises would ask for some 100 GB and abort the process; the parser reserves only
    // what the data can hold (every record takes a byte at least), then finds it short.
    for format in ["binary_little_endian", "binary_big_endian", "ascii"] {
        let mut bytes = format!(
            "ply\nformat {format} 1.0\nelement vertex 4000000000\nproperty float x\n\
             property float y\nproperty float z\nelement face 4000000000\n\
             property list uchar int vertex_indices\nend_header\n"
        )
        .into_bytes();
        bytes.extend_from_slice(&[0; 12]);
        let result = phong::io::parse_ply(&bytes, std::path::Path::new("promises.ply"));
        assert!(result.is_err(), "{format}: a short file must be an error");
    }
}
