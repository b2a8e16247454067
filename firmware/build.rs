//! On the AVR target: relax the link (short calls and jumps), and link avr-libc's and
//! libgcc's hand-written assembly for 32-bit division,
//! `memcpy` and `memset` instead of compiler-builtins' generic Rust versions (1.1 KB for the
//! division alone, against libgcc's 82 bytes). compiler-builtins defines these symbols weak,
//! so the objects given here on the command line take their place.
use std::path::Path;
use std::process::Command;

fn run(cmd: &str, args: &[&str], dir: &Path) -> String {
    let out = Command::new(cmd)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd} (install gcc-avr and avr-libc): {e}"));
    assert!(
        out.status.success(),
        "{cmd} {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var("CARGO_CFG_TARGET_ARCH").as_deref() != Ok("avr") {
        return;
    }
    let mcu = if std::env::var_os("CARGO_FEATURE_ATMEGA16").is_some() {
        "atmega16"
    } else {
        "atmega328p"
    };
    // Linker relaxation (avr-gcc's -mrelax): a `call` or `jmp` whose target is in reach
    // becomes an `rcall` or `rjmp`, two bytes instead of four (measured: the atmega16 chaser
    // 96 B smaller). The report's end-to-end run and differential test check the images.
    println!("cargo:rustc-link-arg=-Wl,--relax");
    // The chaser's program brings its own vector table and start-up code (`src/main.rs`: the
    // table ends at the last vector it uses), in place of avr-libc's `crt<mcu>.o`.
    println!("cargo:rustc-link-arg-bin=teachbots-robot=-nostartfiles");
    let out = std::env::var("OUT_DIR").expect("OUT_DIR");
    let dir = Path::new(&out);
    // Its start-up copies no `.data` (it has none: 22 B of libgcc's copy loop saved), so its
    // link fails if any appears (an implicit linker script with only this assertion).
    let guard = dir.join("no-data.ld");
    std::fs::write(
        &guard,
        "ASSERT(SIZEOF(.data) == 0, \"teachbots-robot: .data is not empty, but its start-up code (src/main.rs) copies none\");\n",
    )
    .expect("write no-data.ld");
    println!(
        "cargo:rustc-link-arg-bin=teachbots-robot={}",
        guard.display()
    );
    let mmcu = format!("-mmcu={mcu}");
    let libgcc = run("avr-gcc", &[&mmcu, "-print-libgcc-file-name"], dir);
    let libc = run("avr-gcc", &[&mmcu, "-print-file-name=libc.a"], dir);
    let pieces: [(&str, &[&str]); 2] = [
        (
            &libgcc,
            &[
                "_udivmodsi4.o",
                "_divmodsi4.o",
                "_negsi2.o",
                "_udivmodhi4.o",
                "_divmodhi4.o",
            ],
        ),
        (&libc, &["memcpy.o", "memset.o", "memmove.o"]),
    ];
    for (lib, members) in pieces {
        let mut args = vec!["x", lib];
        args.extend_from_slice(members);
        run("avr-ar", &args, dir);
        for m in members {
            println!("cargo:rustc-link-arg={}", dir.join(m).display());
        }
    }
}
