//! The binary on a CPU older than the one it was built for (`phong::cpu`): it says so and
//! what to do, with exit status 2, instead of dying of an illegal instruction.
//!
//! The older CPU is emulated by `qemu-x86_64 -cpu Nehalem` (no AVX) and `-cpu SandyBridge`
//! (AVX but no AVX2, FMA or BMI); `.ci/run` installs it (Debian's `qemu-user`). Where it is
//! not installed, or the build is one for any x86-64, there is nothing to check and the test
//! says so.

use std::process::Command;

fn emulator_present() -> bool {
    Command::new("qemu-x86_64")
        .arg("--version")
        .output()
        .is_ok_and(|output| output.status.success())
}

#[test]
fn an_older_cpu_gets_a_message_and_status_2() {
    if !cfg!(all(target_arch = "x86_64", target_feature = "avx2")) {
        eprintln!("skipped: this build runs on any x86-64");
        return;
    }
    if !emulator_present() {
        eprintln!("skipped: qemu-x86_64 is not installed (apt-get install qemu-user)");
        return;
    }
    let phong = assert_cmd::cargo::cargo_bin("phong");
    let folder = tempfile::tempdir().expect("a temporary folder");
    for cpu in ["Nehalem", "SandyBridge"] {
        let output = Command::new("qemu-x86_64")
            .args(["-cpu", cpu])
            .arg(&phong)
            .args([
                "render",
                "--width",
                "8",
                "--height",
                "8",
                "-o",
                "never-written.png",
            ])
            .current_dir(folder.path())
            .output()
            .expect("qemu-x86_64 runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{cpu}: {stderr}");
        assert!(
            stderr.contains("built for CPUs with instructions that this one lacks")
                && stderr.contains("RUSTFLAGS=\"-C target-cpu=x86-64\""),
            "{cpu}: {stderr}"
        );
    }
    assert!(!folder.path().join("never-written.png").exists());
}

#[test]
fn the_cpu_that_runs_the_tests_can_run_their_build() {
    // The tests were built with the program's flags; they run here, so the check must agree.
    assert!(phong::cpu::can_run_this_build());
}
