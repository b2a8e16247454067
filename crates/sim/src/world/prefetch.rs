//! Warming a world's memory before it steps: for batches of small worlds stepped one after
//! another (the Python `VecWorld`), where each world's data has left the caches since its last
//! step.
//!
//! Why: a `multi-target` world's own state that a step touches is about 6 kB (its robots,
//! 3.5 kB, the world itself, the noise streams, positions, payloads and its robot grid; the
//! static shapes, their grids and the parameters are shared by the worlds of a batch, and the
//! sense phase's buffers belong to the thread). A world stepped once in turn among 256 finds
//! all of it gone from L1 and most of it from L2 (cachegrind, 32 KiB L1, 1 MiB LL: 11.5 L1 and
//! 9.8 LL data misses per robot-step on one thread). Asking for the next world's lines while
//! the current one steps starts those loads early. Nothing here changes a result: a prefetch
//! is only a hint to the CPU.

use super::World;

/// Ask the CPU to bring the cache lines of `v` in (a hint; it reads nothing into the
/// program and cannot fault, whatever the address).
#[inline]
pub(crate) fn lines<T>(v: &[T]) {
    let bytes = std::mem::size_of_val(v);
    let p = v.as_ptr().cast::<u8>();
    let mut off = 0;
    while off < bytes {
        line(p.wrapping_add(off));
        off += 64;
    }
}

/// One cache line (see [`lines`]).
#[inline]
fn line(p: *const u8) {
    #[cfg(target_arch = "x86_64")]
    #[allow(unsafe_code)]
    // SAFETY: `prefetcht0` is a hint: it never faults and reads nothing into the program,
    // whatever the address; SSE, which it needs, is in every x86_64 CPU.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p.cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

impl World {
    /// Hint the CPU to bring this world's own working memory into the cache (the world
    /// itself, its robots, noise streams, positions, payloads, collision candidates and robot
    /// grid; not the fixed parts, which its siblings share and keep warm), e.g. for the next
    /// world of a batch while the current one steps. Changes nothing.
    pub fn prefetch(&self) {
        lines(std::slice::from_ref(self));
        lines(&self.robots);
        lines(&self.noise);
        lines(&self.pos);
        lines(&self.tx);
        lines(&self.near_pairs);
        lines(&self.near_static);
        self.ir_grid.prefetch();
    }
}
