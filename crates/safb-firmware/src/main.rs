//! The firmware check on the Cortex-M4F (QEMU mps2-an386): figure 2, the
//! figure-8 and the figure-8 on the rigid-body Crazyflie as whole loops, each value printed as raw bits; then the
//! instruction counts per tick (SysTick under `-icount shift=0`), whole
//! loop and controller only; then the hardware square root against libm's.
//! Exits with the semihosting status: 0 if everything ran.
#![no_std]
#![no_main]

use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::{syst::SystClkSource, SCB, SYST};
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::{debug, hio};
use safb_firmware::{
    crazyflie8, crazyflie8_controller, figure2, figure2_initial, figure8, figure8_initial, run_rigid, Line, Sink,
    CONTROLLER_TICKS, CRAZYFLIE8_TICKS,
};

/// Semihosting stdout.
struct Host(hio::HostStream);

impl Sink for Host {
    fn write(&mut self, bytes: &[u8]) {
        let _ = self.0.write_all(bytes);
    }
}

/// SysTick wraps since the last reset.
static WRAPS: AtomicU32 = AtomicU32::new(0);
const RELOAD: u32 = 0x00FF_FFFF;

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// SysTick counts since the last [`restart`], wraps included.
fn counts() -> u64 {
    loop {
        let before = WRAPS.load(Ordering::SeqCst);
        let current = SYST::get_current();
        let pending = SCB::is_pendst_pending();
        let after = WRAPS.load(Ordering::SeqCst);
        if before == after && !pending {
            return u64::from(before) * u64::from(RELOAD + 1) + u64::from(RELOAD - current);
        }
    }
}

/// Restarts the count at 0.
fn restart(syst: &mut SYST) {
    syst.clear_current(); // the next count reloads
    WRAPS.store(0, Ordering::SeqCst);
    while SYST::get_current() == 0 {}
    let _ = syst.has_wrapped(); // clears COUNTFLAG
    WRAPS.store(0, Ordering::SeqCst);
}

/// A known instruction count: `subs` + `bne`, `n` times.
#[inline(never)]
fn spin(n: u32) {
    unsafe {
        core::arch::asm!("1:", "subs {0}, {0}, #1", "bne 1b", inout(reg) n => _, options(nomem, nostack));
    }
}

/// `T <name> <ticks> <systick counts>`.
fn timing(out: &mut Host, name: &str, ticks: u32, counts: u64) {
    Line::new().text("T ").text(name).text(" ").dec(u64::from(ticks)).text(" ").dec(counts).send(out);
}

fn fail(out: &mut Host, what: &str) -> ! {
    Line::new().text("E ").text(what).send(out);
    loop {
        debug::exit(debug::EXIT_FAILURE);
    }
}

/// The i-th of `n` sweep inputs: even in the bit pattern over [0, 10⁶] (subnormals to
/// 10⁶, log-uniform) for i < n/2, then even in value over [0, 10⁶].
#[cfg(feature = "fpu-sqrt")]
#[inline(always)]
fn sweep_input(i: u32, n: u32) -> f32 {
    let half = n / 2;
    if i < half {
        f32::from_bits(((1.0e6f32.to_bits() as u64 * i as u64) / half as u64) as u32)
    } else {
        (i - half) as f32 * (1.0e6 / half as f32)
    }
}

/// `S sqrt <inputs> <mismatches>`, then the cost of each root (`T sqrt-fpu`, `T sqrt-libm`).
#[cfg(feature = "fpu-sqrt")]
fn sqrt_sweep(out: &mut Host, syst: &mut SYST) {
    const N: u32 = 2_000_000;
    let mut mismatches = 0u64;
    for i in 0..=N {
        let x = sweep_input(i, N);
        mismatches += u64::from(safb_fpu_sqrt::sqrt_f32(x).to_bits() != libm::sqrtf(x).to_bits());
    }
    Line::new().text("S sqrt ").dec(u64::from(N) + 1).text(" ").dec(mismatches).send(out);
    // The costs, as loops over 10⁵ inputs 10·i (the loop itself counts too: see `T sqrt-none`).
    const M: u32 = 100_000;
    restart(syst);
    for i in 0..M {
        core::hint::black_box(core::hint::black_box(i as f32 * 10.0));
    }
    timing(out, "sqrt-none", M, counts());
    restart(syst);
    for i in 0..M {
        core::hint::black_box(safb_fpu_sqrt::sqrt_f32(core::hint::black_box(i as f32 * 10.0)));
    }
    timing(out, "sqrt-fpu", M, counts());
    restart(syst);
    for i in 0..M {
        core::hint::black_box(libm::sqrtf(core::hint::black_box(i as f32 * 10.0)));
    }
    timing(out, "sqrt-libm", M, counts());
}

extern "C" {
    /// The end of .bss (cortex-m-rt's linker script): the stack grows down towards it.
    static mut __ebss: u32;
    /// The initial stack pointer, the top of RAM.
    static _stack_start: u32;
}

const PAINT: u32 = 0x5AFB_5AFB;

/// Fills the free RAM between .bss and the current stack (less a margin) with [`PAINT`].
fn paint_stack() {
    let bottom = core::ptr::addr_of_mut!(__ebss);
    let sp = cortex_m::register::msp::read() as usize - 64;
    let mut p = bottom;
    while (p as usize) < sp {
        unsafe {
            p.write_volatile(PAINT);
            p = p.add(1);
        }
    }
}

/// The deepest the stack has been since [`paint_stack`] [bytes].
fn stack_used() -> usize {
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let mut p = core::ptr::addr_of_mut!(__ebss) as *const u32;
    while (p as usize) < top && unsafe { p.read_volatile() } == PAINT {
        p = unsafe { p.add(1) };
    }
    top - p as usize
}

#[entry]
fn main() -> ! {
    paint_stack();
    let Ok(stdout) = hio::hstdout() else {
        loop {
            debug::exit(debug::EXIT_FAILURE);
        }
    };
    let mut out = Host(stdout);
    let Some(mut cp) = cortex_m::Peripherals::take() else { fail(&mut out, "peripherals") };
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(RELOAD);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();
    let syst = &mut cp.SYST;

    // 1. The values, compared bit for bit with the host by scripts/firmware.sh.
    if let Err(what) = safb_firmware::run_scenarios(&mut out) {
        fail(&mut out, what);
    }

    // 2. Instructions per SysTick count: two spins whose difference is 2·10⁶ instructions.
    let mut calib = [0u64; 2];
    for (c, n) in calib.iter_mut().zip([1_000_000u32, 2_000_000]) {
        restart(syst);
        spin(n);
        *c = counts();
    }
    timing(&mut out, "calibration", 2_000_000, calib[1] - calib[0]);

    // 3. Whole loops (sensors, controller, mixer, plant) and the controller alone.
    let Ok(mut fig2) = figure2() else { fail(&mut out, "figure2 set-up") };
    restart(syst);
    if fig2.run(safb_firmware::FIGURE2_TICKS).is_err() {
        fail(&mut out, "figure2 timing");
    }
    timing(&mut out, "paper", safb_firmware::FIGURE2_TICKS, counts());

    let Ok(mut f8) = figure8() else { fail(&mut out, "figure8 set-up") };
    restart(syst);
    if f8.run(safb_firmware::FIGURE8_TICKS).is_err() {
        fail(&mut out, "figure8 timing");
    }
    timing(&mut out, "tracking", safb_firmware::FIGURE8_TICKS, counts());

    let Ok(mut cf) = crazyflie8() else { fail(&mut out, "crazyflie8 set-up") };
    restart(syst);
    if run_rigid(&mut cf, CRAZYFLIE8_TICKS).is_err() {
        fail(&mut out, "crazyflie8 timing");
    }
    timing(&mut out, "rigid", CRAZYFLIE8_TICKS, counts());

    let Ok(mut fig2) = figure2() else { fail(&mut out, "figure2 set-up") };
    let sensed = figure2_initial();
    restart(syst);
    if fig2.run_controller(CONTROLLER_TICKS, &sensed).is_err() {
        fail(&mut out, "controller-only timing");
    }
    timing(&mut out, "controller-only", CONTROLLER_TICKS, counts());

    let Ok(mut f8) = figure8() else { fail(&mut out, "figure8 set-up") };
    let sensed = figure8_initial();
    restart(syst);
    if f8.run_controller(CONTROLLER_TICKS, &sensed).is_err() {
        fail(&mut out, "tracking controller-only timing");
    }
    timing(&mut out, "tracking-controller-only", CONTROLLER_TICKS, counts());

    let Ok((mut fc, measured)) = crazyflie8_controller() else { fail(&mut out, "crazyflie8 set-up") };
    restart(syst);
    if fc.run_controller(CONTROLLER_TICKS, &measured).is_err() {
        fail(&mut out, "rigid controller-only timing");
    }
    timing(&mut out, "rigid-controller-only", CONTROLLER_TICKS, counts());

    // 4. The FPU's square root against libm's, bit for bit.
    #[cfg(feature = "fpu-sqrt")]
    sqrt_sweep(&mut out, syst);

    Line::new().text("M stack ").dec(stack_used() as u64).send(&mut out);
    Line::new().text("D done").send(&mut out);
    loop {
        debug::exit(debug::EXIT_SUCCESS);
    }
}
