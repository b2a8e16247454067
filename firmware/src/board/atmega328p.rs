//! ATmega328P at 16 MHz: an Arduino Uno or Nano. The six lights and the two direction pins
//! are on a 74HC595 shift register (the Uno has too few pins for them and the buttons).
//!
//! The pins: [`teachbots_onboard::pins::ATMEGA328P`] (firmware/README.md shows it); the
//! port masks below come from it, and each pin the code reads or writes by its bit is
//! checked against it at compile time.

use teachbots_brain::{Lights, MotorCommand};
use teachbots_onboard::inputs::{Readings, button};
use teachbots_onboard::pins::{self, Role};
use teachbots_onboard::{cal, store};

use crate::shared::{RX, TX};

/// The pin map.
const MAP: &pins::Map = &pins::ATMEGA328P;

/// CPU clock.
const F_CPU: u32 = MAP.f_cpu;

/// Each port's outputs (its DDR value) and pulled-up inputs (its PORT value at set-up), A to
/// D, and the receiver pair's ADC channels, from the pin map (constants: the map's functions
/// run at compile time only).
const OUTPUTS: [u8; 4] = MAP.outputs_by_port();
const PULL_UPS: [u8; 4] = MAP.pull_ups_by_port();
const RECEIVERS: [u8; 2] = MAP.receivers();

super::peripherals!(atmega328p: ADC, CPU, EEPROM, PORTB, PORTD, TC0, TC1, TC2, USART0);

super::board!(Atmega328p, MAP);

/// Set up ports, timers, ADC and UART (interrupts still disabled); the IR carrier of robot
/// `id`.
fn init(id: u8) {
    let p = dp();
    // Port C: the analog inputs only (no pull-ups, inputs after reset).
    const _: () = assert!(MAP.outputs(b'C') == 0 && MAP.pull_ups(b'C') == 0);
    p.PORTB.ddrb().write(|w| unsafe { w.bits(OUTPUTS[1]) });
    p.PORTB.portb().write(|w| unsafe { w.bits(PULL_UPS[1]) });
    p.PORTD.ddrd().write(|w| unsafe { w.bits(OUTPUTS[3]) });
    p.PORTD.portd().write(|w| unsafe { w.bits(PULL_UPS[3]) });
    // Timer 0: the IR carrier, CTC toggling OC0A, clk/8.
    let ocr0 = (F_CPU / 16 / cal::carrier_hz(id)).saturating_sub(1);
    p.TC0
        .ocr0a()
        .write(|w| unsafe { w.bits(ocr0.min(255) as u8) });
    p.TC0.tccr0a().write(|w| unsafe { w.bits(0x42) });
    p.TC0.tccr0b().write(|w| unsafe { w.bits(0x02) });
    // Timer 1: 8-bit fast PWM on OC1A/OC1B, clk/64 (977 Hz).
    p.TC1.tccr1a().write(|w| unsafe { w.bits(0xA1) });
    p.TC1.tccr1b().write(|w| unsafe { w.bits(0x0B) });
    // Timer 2: CTC, clk/1024, 250 counts = 16.000 ms; two interrupts make a control tick.
    p.TC2.ocr2a().write(|w| unsafe { w.bits(249) });
    p.TC2.tccr2a().write(|w| unsafe { w.bits(0x02) });
    p.TC2.tccr2b().write(|w| unsafe { w.bits(0x07) });
    p.TC2.timsk2().write(|w| unsafe { w.bits(0x02) });
    // UART: 9600 8N1, receive interrupt.
    let ubrr = F_CPU / 16 / cal::BAUD - 1;
    p.USART0.ubrr0().write(|w| unsafe { w.bits(ubrr as u16) });
    p.USART0.ucsr0c().write(|w| unsafe { w.bits(0x06) });
    p.USART0.ucsr0b().write(|w| unsafe { w.bits(0x98) });
    // Sleep mode idle, sleep enabled.
    p.CPU.smcr().write(|w| unsafe { w.bits(0x01) });
    shift_out(0);
}

/// One ADC conversion (AVCC reference): 10 bits at clk/128 = 125 kHz, or the top 8 if `top` at
/// clk/64 = 250 kHz (the datasheet allows a clock above 200 kHz when fewer than 10 bits are
/// needed; the distance sensors' 8-bit readings then take half the time, 52 µs each).
fn adc(ch: u8, top: bool) -> u16 {
    let p = dp();
    let (adlar, adcsra) = if top { (0x20, 0xC6) } else { (0, 0xC7) };
    p.ADC
        .admux()
        .write(|w| unsafe { w.bits(0x40 | adlar | ch) });
    p.ADC.adcsra().write(|w| unsafe { w.bits(adcsra) });
    while p.ADC.adcsra().read().bits() & 0x40 != 0 {}
    let v = p.ADC.adc().read().bits();
    if top { v >> 8 } else { v }
}

/// Read the sensors, tone detectors and buttons into `r` (in place: a `Readings` returned
/// by value is staged on the stack and copied, which costs flash on an 8-bit chip).
fn read(r: &mut Readings) {
    let p = dp();
    for (ch, d) in (0..4).zip(r.distance.iter_mut()) {
        *d = adc(ch, true) as u8;
    }
    const _: () =
        assert!(MAP.adc(Role::DistanceFrontLeft) == 0 && MAP.adc(Role::DistanceFrontRight) == 1);
    const _: () = assert!(MAP.adc(Role::DistanceLeft) == 2 && MAP.adc(Role::DistanceRight) == 3);
    r.magnitude = [adc(RECEIVERS[0], false), adc(RECEIVERS[1], false)];
    if cfg!(feature = "tones") {
        // Active-low detector outputs through the ADC (A6 and A7 have no digital input).
        let fired = |ch: u8| adc(ch, false) < 512;
        const L: u8 = MAP.adc(Role::ToneLeft);
        const M: u8 = MAP.adc(Role::ToneMiddle);
        const R: u8 = MAP.adc(Role::ToneRight);
        r.tones = u8::from(fired(L)) | u8::from(fired(M)) << 1 | u8::from(fired(R)) << 2;
    }
    // Active low: a pressed button reads 0. D2-D5 right, left, forward, stop (bits 0-3);
    // D7 learn (4); B0 test (5).
    let (b, d) = (!p.PORTB.pinb().read().bits(), !p.PORTD.pind().read().bits());
    const _: () = assert!(button::RIGHT == 1 && button::LEFT == 2 && button::FORWARD == 4);
    const _: () = assert!(button::STOP == 8 && button::LEARN == 16 && button::TEST == 32);
    const _: () = assert!(MAP.is(Role::ButtonRight, b'D', 2) && MAP.is(Role::ButtonLeft, b'D', 3));
    const _: () =
        assert!(MAP.is(Role::ButtonForward, b'D', 4) && MAP.is(Role::ButtonStop, b'D', 5));
    const _: () = assert!(MAP.is(Role::ButtonLearn, b'D', 7) && MAP.is(Role::ButtonTest, b'B', 0));
    r.buttons = (d >> 2) & 0x0F | (d >> 3) & 0x10 | (b << 5) & 0x20;
}

/// Clock a byte into the 74HC595 (Q7 first) and latch it.
fn shift_out(v: u8) {
    const _: () = assert!(MAP.is(Role::ShiftData, b'B', 3) && MAP.is(Role::ShiftLatch, b'B', 4));
    const _: () = assert!(MAP.is(Role::ShiftClock, b'B', 5));
    let p = dp();
    let port = |data: bool, latch: bool, clock: bool| {
        let keep = p.PORTB.portb().read().bits() & !0x38;
        let bits = u8::from(data) << 3 | u8::from(latch) << 4 | u8::from(clock) << 5;
        p.PORTB.portb().write(|w| unsafe { w.bits(keep | bits) });
    };
    for i in (0..8).rev() {
        let bit = v & (1 << i) != 0;
        port(bit, false, false);
        port(bit, false, true);
    }
    port(false, true, false);
    port(false, false, false);
}

/// Drive the wheels and lights.
fn output(m: MotorCommand, l: Lights) {
    let p = dp();
    let ((ld, lb), (rd, rb)) = super::wheels(m);
    p.TC1.ocr1a().write(|w| unsafe { w.bits(u16::from(ld)) });
    p.TC1.ocr1b().write(|w| unsafe { w.bits(u16::from(rd)) });
    // Q0–Q5 the lights in the order of their bits in `Lights`, Q6 and Q7 the directions.
    const _: () = {
        let mut i = 0;
        while i < 6 {
            assert!(MAP.is_shift(Role::LIGHTS[i], i as u8));
            i += 1;
        }
        assert!(MAP.is_shift(Role::DirectionLeft, 6) && MAP.is_shift(Role::DirectionRight, 7));
    };
    shift_out((l.0 & 0x3F) | u8::from(lb) << 6 | u8::from(rb) << 7);
}

/// Start sending the transmit buffer (the data-register-empty interrupt sends each byte).
fn start_tx() {
    let p = dp();
    let b = p.USART0.ucsr0b().read().bits();
    p.USART0.ucsr0b().write(|w| unsafe { w.bits(b | 0x20) });
}

/// Non-zero in the second 16 ms half of a tick (used by the interrupt only).
static HALF: crate::shared::Shared = crate::shared::Shared::new(0);

#[avr_device::interrupt(atmega328p)]
fn TIMER2_COMPA() {
    let half = HALF.get() != 0;
    HALF.set(u8::from(!half));
    if half {
        crate::shared::tick();
    }
}

#[avr_device::interrupt(atmega328p)]
fn USART_RX() {
    RX.push(dp().USART0.udr0().read().bits());
}

#[avr_device::interrupt(atmega328p)]
fn USART_UDRE() {
    let p = dp();
    match TX.next() {
        Some(b) => {
            p.USART0.udr0().write(|w| unsafe { w.bits(b) });
        }
        None => {
            let b = p.USART0.ucsr0b().read().bits();
            p.USART0.ucsr0b().write(|w| unsafe { w.bits(b & !0x20) });
        }
    }
}

/// The EEPROM (1 KiB; the two table records take the first 185 bytes).
pub struct Eeprom;

const _: () = assert!(store::EEPROM_BYTES <= 1024);

impl store::Eeprom for Eeprom {
    fn read(&mut self, addr: u16) -> u8 {
        let p = dp();
        while p.EEPROM.eecr().read().bits() & 0x02 != 0 {}
        p.EEPROM.eear().write(|w| unsafe { w.bits(addr) });
        p.EEPROM.eecr().write(|w| unsafe { w.bits(0x01) });
        p.EEPROM.eedr().read().bits()
    }

    fn ready(&mut self) -> bool {
        dp().EEPROM.eecr().read().bits() & 0x02 == 0
    }

    fn write(&mut self, addr: u16, value: u8) {
        let p = dp();
        avr_device::interrupt::free(|_| {
            p.EEPROM.eear().write(|w| unsafe { w.bits(addr) });
            p.EEPROM.eedr().write(|w| unsafe { w.bits(value) });
            // EEMPE, then EEPE within four cycles.
            p.EEPROM.eecr().write(|w| unsafe { w.bits(0x04) });
            p.EEPROM.eecr().write(|w| unsafe { w.bits(0x06) });
        });
    }
}
