//! `sqrt_f32`: the FPU's square root on hard-float Arm (`vsqrt.f32`), libm's
//! `sqrtf` elsewhere.
//!
//! Without `std`, Rust has no stable way to reach the FPU's square root: `f32::sqrt`
//! is a `std` method (core's is unstable, `core_float_math`), `core::intrinsics::sqrtf32`
//! is unstable, `core::arch::arm` has no stable `vsqrt`, and the `libm` crate's `arch`
//! module covers x86, aarch64 and wasm32 but not 32-bit Arm. So without this crate a
//! Cortex-M4F build of safb-core computes √ in software (libm's `sqrtf`), on every tick.
//! This crate is the one place with the inline assembly, so that safb-core keeps
//! `#![forbid(unsafe_code)]`.
//!
//! Both are IEEE 754 square roots, correctly rounded in round-to-nearest, so they give
//! the same bits for every non-NaN input (NaN payloads may differ: `vsqrt` of a
//! negative number gives the default NaN). `scripts/firmware.sh` sweeps 2·10⁶ inputs
//! on the emulated Cortex-M4F against libm.
#![no_std]

/// √x, correctly rounded (IEEE 754).
///
/// The value goes in and out through core registers: rustc (1.95) refuses the
/// FPU register classes (`sreg`, `s15`) as asm operands unless the unstable
/// `vfp2` target feature is on, which thumbv7em-none-eabihf does not report;
/// an FPU register as a clobber is accepted. So: `vmov` in, `vsqrt.f32`,
/// `vmov` out, s15 clobbered (five instructions with the compiler's moves,
/// against ≈ 60–100 for libm's `sqrtf`).
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
#[inline(always)]
pub fn sqrt_f32(x: f32) -> f32 {
    let bits: u32;
    // SAFETY: register-only FPU instructions: no memory, no stack, flags untouched,
    // s15 declared clobbered. Hard-float Arm targets (eabihf) have a VFP unit, and
    // every VFP unit has vsqrt.f32.
    unsafe {
        core::arch::asm!(
            "vmov s15, {0}",
            "vsqrt.f32 s15, s15",
            "vmov {0}, s15",
            inout(reg) x.to_bits() => bits,
            out("s15") _,
            options(pure, nomem, nostack, preserves_flags),
        );
    }
    f32::from_bits(bits)
}

/// √x, correctly rounded (IEEE 754): libm's `sqrtf` on targets without the Arm FPU path.
#[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
#[inline(always)]
pub fn sqrt_f32(x: f32) -> f32 {
    libm::sqrtf(x)
}
