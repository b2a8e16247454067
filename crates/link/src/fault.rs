//! A fault-injecting transport, like smoltcp's `FaultInjector`: wraps any `Read + Write` and
//! damages the bytes it reads (`rx`) and writes (`tx`) with set probabilities.
//!
//! Deterministic for a seed (xorshift32), so a failing run can be repeated.

use std::io::{self, Read, Write};

use teachbots_brain::XorShift32;

/// Per-byte fault probabilities, in 1/65536.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultRates {
    /// Flip one bit of the byte.
    pub flip: u16,
    /// Drop the byte.
    pub drop: u16,
    /// Deliver the byte twice.
    pub duplicate: u16,
    /// Insert a random byte before it.
    pub garbage: u16,
}

/// What was injected.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultCounts {
    /// Bytes passed through (damaged or not).
    pub bytes: u64,
    /// Bits flipped.
    pub flipped: u64,
    /// Bytes dropped.
    pub dropped: u64,
    /// Bytes duplicated.
    pub duplicated: u64,
    /// Random bytes inserted.
    pub inserted: u64,
}

impl FaultCounts {
    /// All faults injected.
    pub fn total(&self) -> u64 {
        self.flipped + self.dropped + self.duplicated + self.inserted
    }
}

/// The wrapper.
#[derive(Debug)]
pub struct FaultInjector<T> {
    inner: T,
    rng: XorShift32,
    /// The rates for bytes read (may be changed between calls).
    pub rx: FaultRates,
    /// The rates for bytes written.
    pub tx: FaultRates,
    counts: FaultCounts,
    held: Vec<u8>,
}

impl<T> FaultInjector<T> {
    /// Wrap a transport.
    pub fn new(inner: T, rx: FaultRates, tx: FaultRates, seed: u32) -> Self {
        Self {
            inner,
            rng: XorShift32::new(seed),
            rx,
            tx,
            counts: FaultCounts::default(),
            held: Vec::new(),
        }
    }

    /// What was injected so far.
    pub fn counts(&self) -> FaultCounts {
        self.counts
    }

    /// The wrapped transport.
    pub fn inner_mut(&mut self) -> &mut T {
        &mut self.inner
    }

    fn hit(&mut self, rate: u16) -> bool {
        rate > 0 && self.rng.next_u16() < rate
    }

    /// Damage `bytes` with `rates`, appending what arrives to `out`.
    pub fn damage(&mut self, rates: FaultRates, bytes: &[u8], out: &mut Vec<u8>) {
        for &b in bytes {
            self.counts.bytes += 1;
            if self.hit(rates.garbage) {
                out.push(self.rng.next_u32() as u8);
                self.counts.inserted += 1;
            }
            if self.hit(rates.drop) {
                self.counts.dropped += 1;
                continue;
            }
            let mut b = b;
            if self.hit(rates.flip) {
                b ^= 1 << self.rng.below(8);
                self.counts.flipped += 1;
            }
            out.push(b);
            if self.hit(rates.duplicate) {
                out.push(b);
                self.counts.duplicated += 1;
            }
        }
    }
}

impl<T: Read> Read for FaultInjector<T> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.held.is_empty() {
            let mut tmp = vec![0_u8; buf.len().max(1)];
            let n = self.inner.read(&mut tmp)?;
            let mut out = Vec::with_capacity(n + 4);
            self.damage(self.rx, tmp.get(..n).unwrap_or(&[]), &mut out);
            self.held = out;
            if self.held.is_empty() {
                // Everything read was dropped: look like a quiet line, not an end of file.
                return Err(io::Error::new(
                    io::ErrorKind::WouldBlock,
                    "all bytes dropped",
                ));
            }
        }
        let n = buf.len().min(self.held.len());
        buf.get_mut(..n)
            .unwrap_or(&mut [])
            .copy_from_slice(self.held.get(..n).unwrap_or(&[]));
        self.held.drain(..n);
        Ok(n)
    }
}

impl<T: Write> Write for FaultInjector<T> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let mut out = Vec::with_capacity(buf.len() + 4);
        self.damage(self.tx, buf, &mut out);
        self.inner.write_all(&out)?;
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}
