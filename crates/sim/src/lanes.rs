//! Two compiled copies of the hottest loops: one for every processor of the target (on
//! x86-64: SSE2, two `f64` lanes), one for x86-64-v3 processors (AVX2: four lanes, and
//! three-operand instructions that spare the copies between registers), picked at run time.
//!
//! Why both give the same bits: each copy does the same IEEE operations on the same values in
//! the same order; only the instructions differ. (Rust never fuses a multiply and an add into
//! one rounding unless asked with `mul_add`, which the step never does, so the FMA unit that
//! comes with v3 changes nothing.) Tests step worlds with each copy and compare.
//!
//! Why not one build for x86-64-v3: such a binary stops with an illegal instruction on
//! processors without AVX2, and the project's binaries must run everywhere.

use std::sync::atomic::{AtomicU8, Ordering};

/// 0 unknown, 1 no, 2 yes; 3 and 4: forced off and on (tests).
static V3: AtomicU8 = AtomicU8::new(0);

/// Whether this process runs the x86-64-v3 copies (decided once): where the processor has
/// them, unless the environment variable `TEACHBOTS_LANES` is `baseline` (`auto`, or unset:
/// the processor decides; any other value is reported on stderr and taken as `auto`).
#[inline]
pub(crate) fn v3() -> bool {
    match V3.load(Ordering::Relaxed) {
        0 => {
            let yes = detect() && !baseline_asked();
            V3.store(if yes { 2 } else { 1 }, Ordering::Relaxed);
            yes
        }
        2 | 4 => true,
        _ => false,
    }
}

/// Whether `TEACHBOTS_LANES` asks for the baseline copies.
fn baseline_asked() -> bool {
    match std::env::var_os("TEACHBOTS_LANES") {
        None => false,
        Some(v) if v == "baseline" => true,
        Some(v) if v == "auto" => false,
        Some(v) => {
            eprintln!(
                "teachbots: TEACHBOTS_LANES={} is neither `baseline` nor `auto`: taken as `auto`",
                v.to_string_lossy()
            );
            false
        }
    }
}

fn detect() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
            && std::arch::is_x86_feature_detected!("bmi1")
            && std::arch::is_x86_feature_detected!("bmi2")
            && std::arch::is_x86_feature_detected!("lzcnt")
            && std::arch::is_x86_feature_detected!("popcnt")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether this processor could run the x86-64-v3 copies (whatever [`force`] says).
pub fn available() -> bool {
    detect()
}

/// Use the x86-64-v3 copies (`true`, where [`available`]) or the baseline ones, whatever
/// the processor: for tests that compare the two. Every world of the process is affected.
pub fn force(v3: bool) {
    let v = if v3 && detect() { 4 } else { 3 };
    V3.store(v, Ordering::Relaxed);
}

/// Which copies run now: `"x86-64-v3"` or `"baseline"`.
pub fn in_use() -> &'static str {
    if v3() { "x86-64-v3" } else { "baseline" }
}

/// `fn name(args) body` twice: the body inlined into a baseline function and into one compiled
/// for x86-64-v3, and `name` calling the one this processor runs ([`v3`]). The body must
/// return `()`, and what it calls must be inlined into it to be compiled for v3 too.
macro_rules! two_copies {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $body:block) => {
        $(#[$m])*
        #[allow(unsafe_code)]
        $vis fn $name($($arg: $ty),*) {
            #[inline(always)]
            fn body($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
            fn v3($($arg: $ty),*) {
                body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            if $crate::lanes::v3() {
                // SAFETY: the processor has every feature `v3` is compiled for (checked by
                // `lanes::v3`).
                unsafe { v3($($arg),*) };
                return;
            }
            body($($arg),*)
        }
    };
}
pub(crate) use two_copies;
