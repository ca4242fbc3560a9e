//! The binary is built for x86-64-v3 (`.cargo/config.toml`): the four-lane contact kernel needs 256-bit
//! registers to pay. On an older x86-64 CPU, say so and stop before any of that code runs, instead of
//! dying with SIGILL. The check exists only in a build that assumes those instructions (`target_feature
//! = "avx2"`): a build for the baseline (`RUSTFLAGS="-C target-cpu=x86-64"`, the README's advice for an
//! older CPU) runs anywhere and checks nothing. `is_x86_feature_detected!` cannot be used here: in a build for x86-64-v3 it answers
//! "yes" at compile time. So the check reads CPUID itself, and it only calls into the standard library,
//! which is built for the baseline; `tests/cli.rs` checks that its compiled body has no AVX instruction.

/// Exits with code 1 and a message on a CPU below x86-64-v3.
#[inline(never)]
pub fn require_x86_64_v3() {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    if !has_x86_64_v3() {
        use std::io::Write;
        let _ = std::io::stderr().write_all(
            b"error: this build of repose needs an x86-64-v3 CPU (AVX2, FMA, BMI1/2, LZCNT, MOVBE, F16C: \
              Intel since 2013, AMD since 2015); rebuild it for this machine with \
              RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release\n",
        );
        std::process::exit(1);
    }
}

/// Whether the CPU and the operating system support x86-64-v3: the CPUID feature bits (Intel SDM vol. 2A,
/// CPUID) and the operating system's saving of the YMM registers.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[inline(never)]
fn has_x86_64_v3() -> bool {
    use std::arch::x86_64::{__cpuid, __cpuid_count};
    let bit = |word: u32, b: u32| word & (1 << b) != 0;
    // Leaves beyond the maxima are not read.
    let (max_leaf, max_ext) = (__cpuid(0).eax, __cpuid(0x8000_0000).eax);
    if max_leaf < 7 || max_ext < 0x8000_0001 {
        return false;
    }
    let (l1, l7, ext) = (__cpuid(1), __cpuid_count(7, 0), __cpuid(0x8000_0001));
    let cpu = bit(l1.ecx, 12) // FMA
        && bit(l1.ecx, 22) // MOVBE
        && bit(l1.ecx, 28) // AVX
        && bit(l1.ecx, 29) // F16C
        && bit(l7.ebx, 3) // BMI1
        && bit(l7.ebx, 5) // AVX2
        && bit(l7.ebx, 8) // BMI2
        && bit(ext.ecx, 5); // LZCNT
    // The OS must save the YMM registers (XCR0 bit 2). XGETBV would need unsafe code; CPUID leaf 0xD
    // tells the same: with OSXSAVE, EBX of sub-leaf 0 is the save area the features enabled in XCR0 need,
    // which reaches past the AVX state's end (offset 576 + 256 bytes) only when YMM state is enabled.
    cpu && bit(l1.ecx, 27) && max_leaf >= 0xD && __cpuid_count(0xD, 0).ebx >= 832
}
