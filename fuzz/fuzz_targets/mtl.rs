//! The MTL reader. The input is MTL text, then optionally a NUL byte and the bytes served as
//! every texture it names (`map_Kd`), so the texture decoder is fuzzed through it.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use phong::io::parse_mtl;

fuzz_target!(|data: &[u8]| {
    let (mtl, texture) = match data.iter().position(|&b| b == 0) {
        Some(nul) => (&data[..nul], &data[nul + 1..]),
        None => (data, &[][..]),
    };
    let text = String::from_utf8_lossy(mtl);
    let texture = texture.to_vec();
    let read_file = move |_: &Path| -> std::io::Result<Vec<u8>> { Ok(texture.clone()) };
    if let Ok(library) = parse_mtl(&text, Path::new("/nonexistent-fuzz/m.mtl"), &read_file) {
        for material in &library.materials {
            if let Some(texture) = &material.diffuse_texture {
                assert_eq!(
                    texture.texels.len(),
                    texture.width as usize * texture.height as usize
                );
            }
        }
    }
});
