//! The harness refuses what does not fit, with an error or a count, never a panic or
//! simavr's abort() (issue 20, item 5). Needs `scripts/firmware build` first (the images in
//! firmware/target/).

use std::path::PathBuf;

use teachbots_simavr::Sim;
use teachbots_simavr::pil::AvrChip;

fn image(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../target")
        .join(name);
    assert!(
        p.exists(),
        "{} is missing: run scripts/firmware build",
        p.display()
    );
    p
}

#[test]
fn a_uart_flood_is_dropped_and_counted() {
    let mut sim = Sim::load("atmega16", &image("atmega16.elf"), 8_000_000).unwrap();
    let flood = vec![0x55_u8; 10_000];
    let queued = sim.uart_send(&flood);
    assert_eq!(queued, 4096, "the queue holds 4,096 bytes");
    assert_eq!(sim.uart_dropped(), 10_000 - 4096);
    assert_eq!(sim.uart_send(&[1, 2, 3]), 0, "still full");
    assert_eq!(sim.uart_dropped(), 10_000 - 4096 + 3);
    // The program runs on through the bytes it is given (the firmware's own ring drops what
    // it cannot take, as a UART overrun does).
    sim.run(8_000_000 / 10).unwrap();
}

#[test]
fn peek_and_poke_stay_inside_the_chips_data_space() {
    let mut sim = Sim::load("atmega16", &image("atmega16.elf"), 8_000_000).unwrap();
    let end = sim.ramend();
    assert_eq!(
        end, 0x45F,
        "ATmega16: 1 KiB of SRAM after 0x60 bytes of registers and I/O"
    );
    assert_eq!(
        sim.peek(end - 1, 10).len(),
        2,
        "only the bytes up to RAMEND"
    );
    assert!(sim.peek(end + 1, 4).is_empty());
    assert!(sim.peek(u16::MAX, 4).is_empty());
    assert_eq!(sim.poke(end - 1, &[7; 10]), 2);
    assert_eq!(sim.peek(end - 1, 2), [7, 7]);
    assert_eq!(sim.poke(end + 1, &[1, 2]), 0);
    assert_eq!(sim.poke(u16::MAX, &[1; 300]), 0);
}

#[test]
fn an_image_too_large_for_the_core_is_refused() {
    // The chaser's atmega16 image is larger than an ATmega8's 8 KiB of flash: simavr would
    // abort() the whole process; the harness says why.
    let e = Sim::load("atmega8", &image("atmega16.elf"), 8_000_000).unwrap_err();
    let msg = format!("{e:#}");
    assert!(msg.contains("more than core atmega8's 8192"), "{msg}");
}

#[test]
fn what_is_not_an_avr_elf_is_refused() {
    // This test program itself: an ELF, but not for the AVR.
    let me = std::env::current_exe().unwrap();
    let msg = format!("{:#}", Sim::load("atmega16", &me, 8_000_000).unwrap_err());
    assert!(msg.contains("is not an AVR image"), "{msg}");
    let not_elf = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
    let msg = format!(
        "{:#}",
        Sim::load("atmega16", &not_elf, 8_000_000).unwrap_err()
    );
    assert!(msg.contains("is not an ELF file"), "{msg}");
    let msg = format!(
        "{:#}",
        Sim::load("atmega16", &not_elf.with_extension("nothing"), 8_000_000).unwrap_err()
    );
    assert!(msg.contains("cannot read"), "{msg}");
    let msg = format!(
        "{:#}",
        Sim::load("atmega9999", &image("atmega16.elf"), 8_000_000).unwrap_err()
    );
    assert!(msg.contains("no core atmega9999"), "{msg}");
}

#[test]
fn the_target_image_is_refused_in_the_chasers_slot() {
    for board in ["atmega16", "atmega328p"] {
        let e = AvrChip::load(&image(&format!("{board}-target.elf")), None).unwrap_err();
        let msg = format!("{e:#}");
        assert!(msg.contains("the target's program (robot ID 4)"), "{msg}");
        assert!(
            msg.contains("cannot take a chaser's controller slot"),
            "{msg}"
        );
        // The chaser's own images load.
        AvrChip::load(&image(&format!("{board}.elf")), None).unwrap();
        AvrChip::load(&image(&format!("{board}-teach.elf")), None).unwrap();
    }
}
