//! # teachbots-simavr — AVR firmware on simavr, from Rust
//!
//! A thin, safe binding of the libsimavr calls a firmware test needs ([`Sim`]): load an ELF
//! on a named core, run a number of cycles or until a byte in SRAM takes a value, peek and
//! poke SRAM, bytes in and out of UART0, analog inputs (millivolts), input pins, the EEPROM,
//! reset, and the cycle counter. [`elf`] reads symbols and section sizes with the AVR
//! binutils. The `firmware-report` binary builds on both.

pub mod arm;
pub mod elf;
pub mod pil;

use anyhow::bail;
use std::ffi::{CString, c_char};
use std::path::Path;

#[repr(C)]
struct TbSim {
    _opaque: [u8; 0],
}

unsafe extern "C" {
    fn tb_new(
        mcu: *const c_char,
        elf: *const c_char,
        freq: u32,
        why: *mut i32,
        sizes: *mut u32,
    ) -> *mut TbSim;
    fn tb_free(s: *mut TbSim);
    fn tb_run(s: *mut TbSim, cycles: u64, addr: u16, value: u8) -> i32;
    fn tb_cycle(s: *mut TbSim) -> u64;
    fn tb_ramend(s: *mut TbSim) -> u16;
    fn tb_min_sp(s: *mut TbSim, pc: *mut u32) -> u16;
    fn tb_sp(s: *mut TbSim) -> u16;
    fn tb_pc(s: *mut TbSim) -> u32;
    fn tb_peek(s: *mut TbSim, addr: u16, buf: *mut u8, len: u16) -> u16;
    fn tb_poke(s: *mut TbSim, addr: u16, buf: *const u8, len: u16) -> u16;
    fn tb_uart_send(s: *mut TbSim, buf: *const u8, len: u32) -> u32;
    fn tb_uart_pending(s: *mut TbSim) -> u32;
    fn tb_uart_baud(s: *mut TbSim, baud: u32);
    fn tb_uart_take(s: *mut TbSim, buf: *mut u8, cap: u32) -> u32;
    fn tb_adc(s: *mut TbSim, channel: u8, millivolts: u32);
    fn tb_pin(s: *mut TbSim, port: c_char, bit: u8, level: u8);
    fn tb_eeprom(s: *mut TbSim, write: i32, offset: u16, buf: *mut u8, len: u32) -> i32;
    fn tb_reset(s: *mut TbSim);
    fn tb_profile(s: *mut TbSim, on: i32);
    fn tb_profile_clear(s: *mut TbSim);
    fn tb_time(s: *mut TbSim, pc: u32);
    fn tb_timed(s: *mut TbSim, n: *mut u64, sum: *mut u64, max: *mut u64);
    fn tb_time_tick(s: *mut TbSim, pc: u32, step: u16);
    fn tb_ticked(s: *mut TbSim, n: *mut u64, sum: *mut u64, max: *mut u64);
    fn tb_profile_take(s: *mut TbSim, buf: *mut u64, words: u32) -> u32;
    fn tb_watch_595(s: *mut TbSim, port: c_char, data: u8, latch: u8, clock: u8);
    fn tb_595(s: *mut TbSim) -> u8;
    fn tb_lean(s: *mut TbSim, on: i32);
    fn tb_io_write(s: *mut TbSim, addr: u16, v: u8);
    fn tb_level_poll(s: *mut TbSim, on: i32);
}

/// Why a run stopped early.
#[derive(Debug, PartialEq, Eq)]
pub enum Stop {
    /// The core stopped or crashed (the program counter where).
    Crashed(u32),
    /// The byte did not take the value within the cycles given.
    Timeout,
}

/// One simulated AVR.
pub struct Sim {
    raw: *mut TbSim,
    /// Bytes for UART0 that did not fit its input queue, dropped.
    dropped: u64,
}

// SAFETY: a simavr instance belongs to no thread (no thread-local state, no callbacks into
// other threads); `&Sim` only reads its memory, and anything that runs it takes `&mut`.
unsafe impl Send for Sim {}
unsafe impl Sync for Sim {}

impl std::fmt::Debug for Sim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Sim {{ cycle: {}, pc: {:#x} }}", self.cycle(), self.pc())
    }
}

impl Sim {
    /// `elf` on a new `mcu` (a simavr core name: `atmega16`, `atmega328p`, …) at `freq` Hz.
    ///
    /// A file that is not an AVR ELF, an unknown core and an image larger than the core's
    /// flash are refused with an error (simavr itself would abort the process on the last).
    pub fn load(mcu: &str, elf: &Path, freq: u32) -> anyhow::Result<Self> {
        elf::check_avr(elf)?;
        let m = CString::new(mcu)?;
        let e = CString::new(elf.to_string_lossy().as_bytes())?;
        let (mut why, mut sizes) = (0, [0_u32; 2]);
        // SAFETY: both strings and the out-parameters live for the call; a null result is
        // handled.
        let raw = unsafe { tb_new(m.as_ptr(), e.as_ptr(), freq, &mut why, sizes.as_mut_ptr()) };
        if raw.is_null() {
            let path = elf.display();
            match why {
                2 => bail!("simavr has no core {mcu}"),
                3 => bail!(
                    "{path}: the image takes {} bytes of flash, more than core {mcu}'s {}",
                    sizes[0],
                    sizes[1]
                ),
                _ => bail!("simavr cannot read {path} as an ELF image"),
            }
        }
        Ok(Self { raw, dropped: 0 })
    }

    /// Run `cycles` cycles.
    pub fn run(&mut self, cycles: u64) -> Result<(), Stop> {
        self.code(unsafe { tb_run(self.raw, cycles, 0, 0) })
    }

    /// Run until the byte at `addr` equals `value` (checked after every instruction), for at
    /// most `cycles` cycles.
    pub fn run_until(&mut self, addr: u16, value: u8, cycles: u64) -> Result<(), Stop> {
        self.code(unsafe { tb_run(self.raw, cycles, addr, value) })
    }

    fn code(&self, c: i32) -> Result<(), Stop> {
        match c {
            0 => Ok(()),
            1 => Err(Stop::Crashed(self.pc())),
            _ => Err(Stop::Timeout),
        }
    }

    /// Cycles since power-on (sleeping counts, as on the chip).
    pub fn cycle(&self) -> u64 {
        unsafe { tb_cycle(self.raw) }
    }

    /// The last SRAM address.
    pub fn ramend(&self) -> u16 {
        unsafe { tb_ramend(self.raw) }
    }

    /// The lowest stack pointer seen while running, and the program counter (bytes) then.
    pub fn min_sp(&self) -> (u16, u32) {
        let mut pc = 0;
        let sp = unsafe { tb_min_sp(self.raw, &mut pc) };
        (sp, pc)
    }

    /// The stack pointer.
    pub fn sp(&self) -> u16 {
        unsafe { tb_sp(self.raw) }
    }

    /// The program counter (bytes).
    pub fn pc(&self) -> u32 {
        unsafe { tb_pc(self.raw) }
    }

    /// Bytes of the data space (registers, I/O, SRAM) from `addr`: `len` of them, or fewer
    /// where the chip's data space ends (none past it).
    pub fn peek(&self, addr: u16, len: u16) -> Vec<u8> {
        let mut v = vec![0; usize::from(len)];
        // SAFETY: the buffer holds `len` bytes; the shim reads only inside the data space.
        let n = unsafe { tb_peek(self.raw, addr, v.as_mut_ptr(), len) };
        v.truncate(usize::from(n));
        v
    }

    /// Write bytes into the data space at `addr`; how many were written (none past the
    /// chip's data space).
    pub fn poke(&mut self, addr: u16, bytes: &[u8]) -> usize {
        let len = u16::try_from(bytes.len()).unwrap_or(u16::MAX);
        // SAFETY: `len` bytes of `bytes` are read; the shim writes only inside the data space.
        usize::from(unsafe { tb_poke(self.raw, addr, bytes.as_ptr(), len) })
    }

    /// Queue bytes for UART0's receiver (delivered at the baud rate the firmware set); how
    /// many were queued. Bytes that do not fit the queue (4,096 bytes) are dropped, as a
    /// UART overrun drops them, and counted ([`uart_dropped`](Self::uart_dropped)).
    pub fn uart_send(&mut self, bytes: &[u8]) -> usize {
        let len = u32::try_from(bytes.len()).unwrap_or(u32::MAX);
        // SAFETY: `len` bytes of `bytes` are read.
        let n = unsafe { tb_uart_send(self.raw, bytes.as_ptr(), len) } as usize;
        self.dropped += (bytes.len() - n) as u64;
        n
    }

    /// Bytes for UART0 dropped so far because its input queue was full.
    pub fn uart_dropped(&self) -> u64 {
        self.dropped
    }

    /// The line's rate for bytes into UART0 (8N1; 9600 baud unless set).
    pub fn uart_baud(&mut self, baud: u32) {
        unsafe { tb_uart_baud(self.raw, baud) }
    }

    /// Bytes queued for UART0 and not yet delivered.
    pub fn uart_pending(&self) -> u32 {
        unsafe { tb_uart_pending(self.raw) }
    }

    /// The bytes UART0 sent since the last call.
    pub fn uart_take(&mut self) -> Vec<u8> {
        let mut v = vec![0; 4096];
        let n = unsafe { tb_uart_take(self.raw, v.as_mut_ptr(), 4096) };
        v.truncate(n as usize);
        v
    }

    /// An analog input in millivolts (AVCC = AREF = 5000 mV).
    pub fn adc(&mut self, channel: u8, millivolts: u32) {
        unsafe { tb_adc(self.raw, channel, millivolts) }
    }

    /// Drive input pin `bit` of `port` ('A'..='D') to `high`.
    pub fn pin(&mut self, port: char, bit: u8, high: bool) {
        unsafe { tb_pin(self.raw, port as c_char, bit, u8::from(high)) }
    }

    /// Read the EEPROM.
    pub fn eeprom(&self, offset: u16, len: u32) -> Vec<u8> {
        let mut v = vec![0; len as usize];
        unsafe { tb_eeprom(self.raw, 0, offset, v.as_mut_ptr(), len) };
        v
    }

    /// Write the EEPROM.
    pub fn set_eeprom(&mut self, offset: u16, bytes: &[u8]) {
        let mut v = bytes.to_vec();
        unsafe { tb_eeprom(self.raw, 1, offset, v.as_mut_ptr(), v.len() as u32) };
    }

    /// Time every call of the function at byte address `pc` from now on (its first
    /// instruction to its return; interrupts taken meanwhile count).
    pub fn time_function(&mut self, pc: u32) {
        unsafe { tb_time(self.raw, pc) }
    }

    /// The calls timed: how many, the mean and the most cycles.
    pub fn timed(&self) -> (u64, u64, u64) {
        let (mut n, mut sum, mut max) = (0, 0, 0);
        unsafe { tb_timed(self.raw, &mut n, &mut sum, &mut max) };
        (n, sum.checked_div(n).unwrap_or(0), max)
    }

    /// Time every control step from now on: from the first instruction of the interrupt
    /// vector at byte address `pc` (the control tick's) to the next `sleep` instruction (the
    /// interrupt, the main loop's work and any interrupt taken meanwhile). Only intervals in
    /// which the SRAM byte at `step` (the step counter's low byte) changed count: a timer
    /// interrupt that runs no step is not timed as one.
    pub fn time_tick(&mut self, pc: u32, step: u16) {
        unsafe { tb_time_tick(self.raw, pc, step) }
    }

    /// The control steps timed: how many, the mean and the most cycles.
    pub fn ticked(&self) -> (u64, u64, u64) {
        let (mut n, mut sum, mut max) = (0, 0, 0);
        unsafe { tb_ticked(self.raw, &mut n, &mut sum, &mut max) };
        (n, sum.checked_div(n).unwrap_or(0), max)
    }

    /// Turn profiling on or off: while on, each instruction's cycles are counted at its
    /// address.
    pub fn profile(&mut self, on: bool) {
        unsafe { tb_profile(self.raw, i32::from(on)) }
    }

    /// Forget the profile's counts so far.
    pub fn profile_clear(&mut self) {
        unsafe { tb_profile_clear(self.raw) }
    }

    /// The cycles counted at each flash word (byte address / 2) while profiling was on.
    pub fn profile_counts(&self) -> Vec<u64> {
        let mut v = vec![0; 1 << 15];
        let n = unsafe { tb_profile_take(self.raw, v.as_mut_ptr(), v.len() as u32) };
        v.truncate(n as usize);
        v
    }

    /// Emulate a 74HC595 shift register on `port`'s pins `data`, `latch` and `clock`
    /// (rising clock shifts, rising latch copies to the outputs).
    pub fn watch_595(&mut self, port: char, data: u8, latch: u8, clock: u8) {
        unsafe { tb_watch_595(self.raw, port as c_char, data, latch, clock) }
    }

    /// The 74HC595's latched outputs (Q0 = bit 0).
    pub fn shift_register(&self) -> u8 {
        unsafe { tb_595(self.raw) }
    }

    /// Lean runs (`true`): the runs no longer watch the stack's depth after each instruction
    /// ([`Sim::min_sp`] keeps the deepest seen before), unless a function is timed or the
    /// profile is on. The instructions and cycles run are the same.
    pub fn lean(&mut self, on: bool) {
        unsafe { tb_lean(self.raw, i32::from(on)) }
    }

    /// Write an I/O register (a data address, `0x20..`) as the CPU's `out` or `sts` would:
    /// the peripheral that owns it sees the write (other addresses are ignored).
    /// [`Sim::poke`] writes memory only.
    pub fn io_write(&mut self, addr: u16, value: u8) {
        unsafe { tb_io_write(self.raw, addr, value) }
    }

    /// Whether a low level on the INT0/INT1 pins is polled every cycle (`true`, simavr's
    /// default), so that a level-triggered external interrupt fires again and again while the
    /// pin is held low; `false`: simavr watches the pin's falling edge only. Polling makes
    /// each cycle a timer event while such a pin is low, so a button held there makes the
    /// simulation crawl. The choice holds over [`Sim::reset`].
    pub fn level_poll(&mut self, on: bool) {
        unsafe { tb_level_poll(self.raw, i32::from(on)) }
    }

    /// Reset the core (SRAM and EEPROM keep their contents).
    pub fn reset(&mut self) {
        unsafe { tb_reset(self.raw) }
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        unsafe { tb_free(self.raw) }
    }
}
