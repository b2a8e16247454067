//! What the main loop shares with the interrupts: the tick count, the receive ring and the
//! transmit buffer. Single producer, single consumer each; on a one-core AVR a byte-sized
//! load or store is one instruction, so no locks are needed.
//!
//! The shared bytes are [`Shared`] cells (volatile accesses between compiler fences), not
//! `AtomicU8`: the AVR backend brackets every atomic load and store with `cli` and a save and
//! restore of `SREG` (8 bytes of code instead of one instruction, about 200 B over the
//! program), which a single byte never needs. The fences keep the compiler from moving the
//! ring's and the reply's other memory accesses across them, as the atomics' `SeqCst` did.

use core::cell::UnsafeCell;
use core::ptr::{addr_of, addr_of_mut, read_volatile, write_volatile};
use core::sync::atomic::{Ordering, compiler_fence};

use teachbots_brain::Payload;
use teachbots_onboard::{ir, report};

/// A byte shared between the main loop and an interrupt (one writer each).
pub struct Shared(UnsafeCell<u8>);

// SAFETY: a byte is read and written by single instructions on a one-core AVR; each cell
// has one writer (see its uses).
unsafe impl Sync for Shared {}

impl Shared {
    /// A cell holding `v`.
    pub const fn new(v: u8) -> Self {
        Self(UnsafeCell::new(v))
    }

    /// The byte now.
    #[inline(always)]
    pub fn get(&self) -> u8 {
        compiler_fence(Ordering::SeqCst);
        // SAFETY: a volatile read of a byte that lives as long as the cell.
        let v = unsafe { read_volatile(self.0.get()) };
        compiler_fence(Ordering::SeqCst);
        v
    }

    /// Store a byte (by the cell's one writer).
    #[inline(always)]
    pub fn set(&self, v: u8) {
        compiler_fence(Ordering::SeqCst);
        // SAFETY: as in `get`; only the cell's writer calls this.
        unsafe { write_volatile(self.0.get(), v) };
        compiler_fence(Ordering::SeqCst);
    }
}

/// Timer ticks (32 ms each) since reset, mod 256: written by the timer interrupt.
static TICKS: Shared = Shared::new(0);

/// The latest control step (for a simulator or debugger to read); `u32::MAX` until the first
/// step has run. Zero at reset (in `.bss`) and set to `u32::MAX` by the program's first
/// instructions ([`no_step_yet`]), so that the chaser's program has no `.data` to copy from
/// flash at reset (`src/main.rs`).
#[unsafe(no_mangle)]
static mut TEACHBOTS_STEP: u32 = 0;

/// The IR payload mailbox (`teachbots_onboard::ir`: what to transmit, what was heard), for
/// a transmitter driver, a receiver driver or a simulator to read and write. All zero at
/// reset (in `.bss`): the program publishes its payload before its set-up, and the heard
/// bytes count only once a receiver has set the flag.
#[unsafe(no_mangle)]
static mut TEACHBOTS_IR: [u8; ir::LEN] = [0; ir::LEN];

/// The step report mailbox (`teachbots_onboard::report`: mode, report, where the tables
/// are), for a debugger or a simulator to read.
#[unsafe(no_mangle)]
static mut TEACHBOTS_REPORT: [u8; report::LEN] = [0; report::LEN];

/// Publish byte `i` of the latest step's report (each as it is made: no array built and
/// copied).
#[inline(always)]
pub fn publish_report(i: usize, b: u8) {
    let p = addr_of_mut!(TEACHBOTS_REPORT);
    if i < report::LEN {
        // SAFETY: in bounds; written by the main loop only, read from outside the program.
        unsafe { write_volatile(addr_of_mut!((*p)[i]), b) }
    }
}

/// Take the payload heard since the last control step, if any (interrupts off while the
/// three bytes are read and the flag cleared).
pub fn ir_heard() -> Option<Payload> {
    avr_device::interrupt::free(|_| {
        let p = addr_of_mut!(TEACHBOTS_IR);
        // SAFETY: volatile accesses to the mailbox, with interrupts off.
        unsafe {
            let rx = [
                read_volatile(addr_of!((*p)[ir::RX_FLAG])),
                read_volatile(addr_of!((*p)[ir::RX_FROM])),
                read_volatile(addr_of!((*p)[ir::RX_CAPTIVE])),
            ];
            if rx[0] != 0 {
                write_volatile(addr_of_mut!((*p)[ir::RX_FLAG]), 0);
            }
            ir::heard(rx)
        }
    })
}

/// Publish the payload to transmit.
pub fn ir_publish(payload: Payload) {
    let p = addr_of_mut!(TEACHBOTS_IR);
    let [from, captive] = ir::tx(payload);
    // SAFETY: written by the main loop only; read from outside the program.
    unsafe {
        write_volatile(addr_of_mut!((*p)[ir::TX_FROM]), from);
        write_volatile(addr_of_mut!((*p)[ir::TX_CAPTIVE]), captive);
    }
}

/// The tick count.
pub fn ticks() -> u8 {
    TICKS.get()
}

/// Mark that no control step has run yet (`TEACHBOTS_STEP` = `u32::MAX`): the program's
/// first instructions.
#[inline(always)]
pub fn no_step_yet() {
    mark_step(u32::MAX);
}

/// Called by the timer interrupt once per 32 ms.
pub fn tick() {
    TICKS.set(TICKS.get().wrapping_add(1));
}

/// Publish the latest control step.
pub fn mark_step(step: u32) {
    // SAFETY: written by the main loop only; read from outside the program.
    unsafe { write_volatile(addr_of_mut!(TEACHBOTS_STEP), step) }
}

/// Bytes of the receive ring: 9600 baud is a byte per 1.04 ms, and the main loop empties the
/// ring after each control step, which takes about 1.5 ms at the most (the six ADC
/// conversions and the brain's step); while a reply is being sent nothing arrives (the host
/// has one request outstanding).
const RING: usize = 8;

/// The receive ring: the UART interrupt pushes, the main loop pops.
pub struct Ring {
    buf: UnsafeCell<[u8; RING]>,
    head: Shared,
    tail: Shared,
}

// SAFETY: one producer (the interrupt) writes only `buf[head]` and `head`; one consumer (the
// main loop) reads `buf[tail]` and writes `tail`.
unsafe impl Sync for Ring {}

/// The one receive ring.
pub static RX: Ring = Ring {
    buf: UnsafeCell::new([0; RING]),
    head: Shared::new(0),
    tail: Shared::new(0),
};

impl Ring {
    /// From the interrupt: store a byte (dropped when the ring is full; the frame it belonged
    /// to then fails its CRC and the host retries).
    pub fn push(&self, b: u8) {
        let h = self.head.get();
        let next = (h + 1) % RING as u8;
        if next == self.tail.get() {
            return;
        }
        // SAFETY: only the producer writes this slot, and the consumer does not read it
        // before `head` moves past it.
        unsafe { (*self.buf.get())[usize::from(h) % RING] = b };
        self.head.set(next);
    }

    /// From the main loop: the oldest byte.
    pub fn pop(&self) -> Option<u8> {
        let t = self.tail.get();
        if t == self.head.get() {
            return None;
        }
        // SAFETY: the slot was written before `head` moved past it.
        let b = unsafe { (*self.buf.get())[usize::from(t) % RING] };
        self.tail.set((t + 1) % RING as u8);
        Some(b)
    }

    /// Whether no byte waits.
    pub fn is_empty(&self) -> bool {
        self.tail.get() == self.head.get()
    }
}

/// The reply being sent: `00`, the COBS bytes (in the protocol receiver's buffer, which the
/// main loop leaves alone while this is busy), `00`.
pub struct Tx {
    bytes: UnsafeCell<(*const u8, u8)>,
    pos: Shared,
    /// Non-zero while a reply is being sent.
    busy: Shared,
}

// SAFETY: the main loop sets `bytes` only while not busy; the interrupt reads it only while
// busy.
unsafe impl Sync for Tx {}

/// The one reply in flight.
pub static TX: Tx = Tx {
    bytes: UnsafeCell::new((core::ptr::null(), 0)),
    pos: Shared::new(0),
    busy: Shared::new(0),
};

impl Tx {
    /// Whether a reply is being sent.
    pub fn busy(&self) -> bool {
        self.busy.get() != 0
    }

    /// From the main loop, while idle: send these COBS bytes between two delimiters. They
    /// must stay untouched until [`busy`](Self::busy) is false again.
    pub fn start(&self, cobs: &[u8]) {
        // SAFETY: not busy, so the interrupt does not read it.
        unsafe { *self.bytes.get() = (cobs.as_ptr(), cobs.len().min(255) as u8) };
        self.pos.set(0);
        self.busy.set(1);
    }

    /// From the interrupt: the next byte to send, or None when done (then idle again).
    pub fn next(&self) -> Option<u8> {
        if !self.busy() {
            return None;
        }
        // SAFETY: busy, so the main loop leaves `bytes` and the buffer it points to alone.
        let (ptr, len) = unsafe { *self.bytes.get() };
        let p = self.pos.get();
        let b = match p {
            0 => Some(0),
            _ if p <= len => Some(unsafe { *ptr.add(usize::from(p - 1)) }),
            _ if p == len + 1 => Some(0),
            _ => None,
        };
        match b {
            Some(_) => self.pos.set(p.wrapping_add(1)),
            None => self.busy.set(0),
        }
        b
    }
}
