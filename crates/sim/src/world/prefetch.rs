//! Warming a world's memory before it steps: for batches of small worlds stepped one after
//! another (the Python `VecWorld`), where each world's data has left the caches since its last
//! step.
//!
//! Why: a `multi-target` world touches about 11 kB per step (robots, scratch buffers, grids,
//! statics, trail ends); 256 of them do not fit in a core's 1 MiB L2, so stepping each world
//! once in turn missed the cache about 22 times per robot-step (cachegrind, 1 MiB LL) and took
//! 2.5 times the CPU time of one world stepped alone. Asking for the next world's lines while
//! the current one steps hides those misses behind its work. Nothing here changes a result:
//! a prefetch is only a hint to the CPU.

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
    /// Hint the CPU to bring this world's working memory into the cache (the world itself,
    /// its robots, scratch buffers, grids, static shapes and the ends of the trails), e.g.
    /// for the next world of a batch while the current one steps. Changes nothing.
    pub fn prefetch(&self) {
        lines(std::slice::from_ref(self));
        lines(&self.robots);
        lines(&self.noise);
        lines(&self.pos);
        lines(&self.tx);
        lines(&self.statics);
        lines(&self.reach_boxes);
        lines(&self.obstacles);
        lines(&self.near_pairs);
        lines(&self.near_static);
        for g in [&self.ir_grid, &self.static_near, &self.obst_grid] {
            g.prefetch();
        }
    }
}
