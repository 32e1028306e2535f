//! What this build needs of the CPU it runs on.
//!
//! The workspace compiles x86-64 code for the x86-64-v3 level (`.cargo/config.toml`): AVX2,
//! FMA, BMI2 and the rest, which Intel CPUs have had since Haswell (2013) and AMD ones since
//! Excavator and every Zen. On those the packets' four `f64` lanes take one AVX instruction
//! instead of two SSE2 ones. The images do not depend on it: every lane still rounds each
//! `+ − × ÷ √` as IEEE says, and Rust never fuses a multiply and an add, so a build for any
//! x86-64 (`RUSTFLAGS="-C target-cpu=x86-64"`) makes the same pixels, only slower.
//!
//! On an older CPU such a build would stop at its first AVX instruction with "illegal
//! instruction"; [`can_run_this_build`] lets a program say why, and what to do, first.

/// Whether the running CPU has every instruction-set extension this build was compiled to
/// use: always off x86-64, and for a build made for any x86-64.
///
/// It asks the CPU itself (`cpuid`): `is_x86_feature_detected!` answers `true` for a
/// feature the build was compiled with, without asking. It moves no value wider than eight
/// bytes, so that the compiler has no reason to use an AVX register in it: it must run on
/// the CPUs it is meant to turn away (checked under `qemu-x86_64 -cpu Nehalem` and `-cpu
/// SandyBridge`).
pub fn can_run_this_build() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        x86_64::FEATURES
            .iter()
            .all(|feature| !feature.compiled_in || feature.present())
    }
    #[cfg(not(target_arch = "x86_64"))]
    true
}

#[cfg(target_arch = "x86_64")]
mod x86_64 {
    use std::arch::x86_64::__cpuid_count;

    /// The register of a `cpuid` leaf that holds a feature's bit.
    #[derive(Clone, Copy)]
    enum Register {
        Ebx,
        Ecx,
    }

    /// An instruction-set extension: whether this build uses it, and where `cpuid` reports
    /// it, the leaf, the register and the bit (Intel SDM vol. 2A, "CPUID"; AMD APM vol. 3,
    /// appendix E).
    pub(super) struct Feature {
        pub compiled_in: bool,
        leaf: u32,
        register: Register,
        bit: u32,
        /// AVX state: usable only where the operating system saves the wide registers.
        wide: bool,
    }

    macro_rules! features {
        (@wide) => { false };
        (@wide wide) => { true };
        ($($name:tt: leaf $leaf:literal, $register:ident bit $bit:literal $(, $wide:ident)?;)*) => {
            &[$(Feature {
                compiled_in: cfg!(target_feature = $name),
                leaf: $leaf,
                register: Register::$register,
                bit: $bit,
                wide: features!(@wide $($wide)?),
            }),*]
        };
    }

    /// `wide`: an extension of AVX.
    pub(super) const FEATURES: &[Feature] = features! {
        "sse3": leaf 0x1, Ecx bit 0;
        "ssse3": leaf 0x1, Ecx bit 9;
        "fma": leaf 0x1, Ecx bit 12, wide;
        "sse4.1": leaf 0x1, Ecx bit 19;
        "sse4.2": leaf 0x1, Ecx bit 20;
        "movbe": leaf 0x1, Ecx bit 22;
        "popcnt": leaf 0x1, Ecx bit 23;
        "xsave": leaf 0x1, Ecx bit 26;
        "avx": leaf 0x1, Ecx bit 28, wide;
        "f16c": leaf 0x1, Ecx bit 29, wide;
        "bmi1": leaf 0x7, Ebx bit 3;
        "avx2": leaf 0x7, Ebx bit 5, wide;
        "bmi2": leaf 0x7, Ebx bit 8;
        "avx512f": leaf 0x7, Ebx bit 16, wide;
        "avx512dq": leaf 0x7, Ebx bit 17, wide;
        "avx512bw": leaf 0x7, Ebx bit 30, wide;
        "avx512vl": leaf 0x7, Ebx bit 31, wide;
        "lzcnt": leaf 0x8000_0001, Ecx bit 5;
    };

    /// OSXSAVE (leaf 1, ECX bit 27): the operating system saves the wide registers.
    const OS_SAVES_WIDE_REGISTERS: u32 = 1 << 27;

    impl Feature {
        pub(super) fn present(&self) -> bool {
            // A leaf above the highest of its range (basic or extended) reads as zeros.
            let highest = __cpuid_count(self.leaf & 0x8000_0000, 0).eax;
            if self.leaf > highest {
                return false;
            }
            let register = match self.register {
                Register::Ebx => __cpuid_count(self.leaf, 0).ebx,
                Register::Ecx => __cpuid_count(self.leaf, 0).ecx,
            };
            let os_ready = !self.wide || __cpuid_count(1, 0).ecx & OS_SAVES_WIDE_REGISTERS != 0;
            register & (1 << self.bit) != 0 && os_ready
        }
    }
}
