//! The binary on a CPU older than the one it was built for (`phong::cpu`): it says so and
//! what to do, with exit status 2, instead of dying of an illegal instruction.
//!
//! The older CPU is emulated by `qemu-x86_64 -cpu Nehalem` (no AVX) and `-cpu SandyBridge`
//! (AVX but no AVX2, FMA or BMI); `.ci/run` installs it (Debian's `qemu-user`), and on CI
//! its absence fails the test. A build for any x86-64 must instead render there.

use std::process::Command;

fn emulator_present() -> bool {
    Command::new("qemu-x86_64")
        .arg("--version")
        .output()
        .is_ok_and(|output| output.status.success())
}

#[test]
fn an_older_cpu_gets_a_message_and_status_2_or_the_image() {
    if !emulator_present() {
        // CI installs the emulator (`.ci/run`), so there its absence is a failure; elsewhere
        // (a fresh clone on a machine without it) there is no old CPU to run on.
        assert!(
            std::env::var_os("CI").is_none(),
            "qemu-x86_64 is missing on CI; .ci/run installs it (apt-get install qemu-user)"
        );
        eprintln!("not run: qemu-x86_64 is not installed (apt-get install qemu-user)");
        return;
    }
    let built_for_avx2 = cfg!(all(target_arch = "x86_64", target_feature = "avx2"));
    let phong = assert_cmd::cargo::cargo_bin("phong");
    let folder = tempfile::tempdir().expect("a temporary folder");
    for cpu in ["Nehalem", "SandyBridge"] {
        let output = Command::new("qemu-x86_64")
            .args(["-cpu", cpu])
            .arg(&phong)
            .args(["render", "--width", "8", "--height", "8", "-o", "image.png"])
            .current_dir(folder.path())
            .output()
            .expect("qemu-x86_64 runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        let image = folder.path().join("image.png");
        if built_for_avx2 {
            // The x86-64-v3 build (the workspace's): turned away, with what to do.
            assert_eq!(output.status.code(), Some(2), "{cpu}: {stderr}");
            assert!(
                stderr.contains("built for CPUs with instructions that this one lacks")
                    && stderr.contains("RUSTFLAGS=\"-C target-cpu=x86-64\""),
                "{cpu}: {stderr}"
            );
            assert!(!image.exists(), "{cpu}: an image was written");
        } else {
            // A build for any x86-64 runs there.
            assert!(output.status.success(), "{cpu}: {stderr}");
            assert!(image.exists(), "{cpu}: no image");
            std::fs::remove_file(&image).unwrap();
        }
    }
}

#[test]
fn the_cpu_that_runs_the_tests_can_run_their_build() {
    // The tests were built with the program's flags; they run here, so the check must agree.
    assert!(phong::cpu::can_run_this_build());
}
