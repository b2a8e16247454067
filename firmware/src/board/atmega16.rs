//! ATmega16 at 8 MHz (crystal), pin-compatible with the paper's ATmega8535.
//!
//! The pins: [`teachbots_onboard::pins::ATMEGA16`] (firmware/README.md shows it); the port
//! masks below come from it, and each pin the code reads or writes by its bit is checked
//! against it at compile time.

use teachbots_brain::{Lights, MotorCommand};
use teachbots_onboard::inputs::{Readings, button};
use teachbots_onboard::pins::{self, Role};
use teachbots_onboard::{cal, store};

use crate::shared::{RX, TX};

/// The pin map.
const MAP: &pins::Map = &pins::ATMEGA16;

/// CPU clock.
const F_CPU: u32 = MAP.f_cpu;

/// Each port's outputs (its DDR value) and pulled-up inputs (its PORT value at set-up), A to
/// D, and the receiver pair's ADC channels, from the pin map (constants: the map's functions
/// run at compile time only).
const OUTPUTS: [u8; 4] = MAP.outputs_by_port();
const PULL_UPS: [u8; 4] = MAP.pull_ups_by_port();
const RECEIVERS: [u8; 2] = MAP.receivers();

super::peripherals!(atmega16: ADC, CPU, EEPROM, PORTA, PORTB, PORTC, PORTD, TC0, TC1, TC2, USART);

super::board!(Atmega16, MAP);

/// Set up ports, timers, ADC and UART (interrupts still disabled); the IR carrier of robot
/// `id`.
fn init(id: u8) {
    let p = dp();
    // JTAG off (it owns PC2–PC5 on a new ATmega16): JTD written twice within four cycles.
    let m = p.CPU.mcucsr().read().bits() | 0x80;
    p.CPU.mcucsr().write(|w| unsafe { w.bits(m) });
    p.CPU.mcucsr().write(|w| unsafe { w.bits(m) });
    // Ports: outputs, and pull-ups on the inputs.
    const _: () = assert!(MAP.outputs(b'A') == 0);
    p.PORTA.porta().write(|w| unsafe { w.bits(PULL_UPS[0]) });
    p.PORTB.ddrb().write(|w| unsafe { w.bits(OUTPUTS[1]) });
    p.PORTB.portb().write(|w| unsafe { w.bits(PULL_UPS[1]) });
    p.PORTC.ddrc().write(|w| unsafe { w.bits(OUTPUTS[2]) });
    p.PORTC.portc().write(|w| unsafe { w.bits(PULL_UPS[2]) });
    p.PORTD.ddrd().write(|w| unsafe { w.bits(OUTPUTS[3]) });
    p.PORTD.portd().write(|w| unsafe { w.bits(PULL_UPS[3]) });
    // Timer 0: the IR carrier, CTC toggling OC0, clk/8.
    let ocr0 = (F_CPU / 16 / cal::carrier_hz(id)).saturating_sub(1);
    p.TC0
        .ocr0()
        .write(|w| unsafe { w.bits(ocr0.min(255) as u8) });
    p.TC0.tccr0().write(|w| unsafe { w.bits(0x1A) });
    // Timer 1: 8-bit fast PWM on OC1A/OC1B, clk/64 (488 Hz).
    p.TC1.tccr1a().write(|w| unsafe { w.bits(0xA1) });
    p.TC1.tccr1b().write(|w| unsafe { w.bits(0x0B) });
    // Timer 2: the control tick, CTC, clk/1024, 250 counts = 32.000 ms; compare interrupt.
    p.TC2.ocr2().write(|w| unsafe { w.bits(249) });
    p.TC2.tccr2().write(|w| unsafe { w.bits(0x0F) });
    p.TC2.timsk().write(|w| unsafe { w.bits(0x80) });
    // UART: 9600 baud, receive interrupt. UCSRC's reset value is already 8N1; it shares its
    // address with UBRRH, which a write with URSEL (bit 7) clear sets.
    let ubrr = F_CPU / 16 / cal::BAUD - 1;
    p.USART
        .ubrrh()
        .write(|w| unsafe { w.bits((ubrr >> 8) as u8 & 0x0F) });
    p.USART.ubrrl().write(|w| unsafe { w.bits(ubrr as u8) });
    p.USART.ucsrb().write(|w| unsafe { w.bits(0x98) });
    // Sleep mode idle, sleep enabled.
    p.CPU.mcucr().write(|w| unsafe { w.bits(0x40) });
}

/// One ADC conversion (AVCC reference): 10 bits at clk/64 = 125 kHz, or the top 8 if `top` at
/// clk/32 = 250 kHz (the datasheet allows a clock above 200 kHz when fewer than 10 bits are
/// needed; the distance sensors' 8-bit readings then take half the time, 52 µs each).
fn adc(ch: u8, top: bool) -> u16 {
    let p = dp();
    let (adlar, adcsra) = if top { (0x20, 0xC5) } else { (0, 0xC6) };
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
    // Active low: a pressed button or a firing detector reads 0.
    let (a, b, c, d) = (
        !p.PORTA.pina().read().bits(),
        !p.PORTB.pinb().read().bits(),
        !p.PORTC.pinc().read().bits(),
        !p.PORTD.pind().read().bits(),
    );
    const _: () = assert!(
        MAP.is(Role::ToneLeft, b'B', 0)
            && MAP.is(Role::ToneMiddle, b'B', 1)
            && MAP.is(Role::ToneRight, b'B', 2)
    );
    r.tones = b & 0x07;
    // PD2, PD3 right, left (bits 0, 1); PA6, PA7 forward, stop (2, 3); PC6, PC7 learn,
    // test (4, 5).
    const _: () = assert!(button::RIGHT == 1 && button::LEFT == 2 && button::FORWARD == 4);
    const _: () = assert!(button::STOP == 8 && button::LEARN == 16 && button::TEST == 32);
    const _: () = assert!(MAP.is(Role::ButtonRight, b'D', 2) && MAP.is(Role::ButtonLeft, b'D', 3));
    const _: () =
        assert!(MAP.is(Role::ButtonForward, b'A', 6) && MAP.is(Role::ButtonStop, b'A', 7));
    const _: () = assert!(MAP.is(Role::ButtonLearn, b'C', 6) && MAP.is(Role::ButtonTest, b'C', 7));
    r.buttons = (d >> 2) & 0x03 | (a >> 4) & 0x0C | (c >> 2) & 0x30;
}

/// Drive the wheels and lights.
fn output(m: MotorCommand, l: Lights) {
    let p = dp();
    let ((ld, lb), (rd, rb)) = super::wheels(m);
    p.TC1.ocr1a().write(|w| unsafe { w.bits(u16::from(ld)) });
    p.TC1.ocr1b().write(|w| unsafe { w.bits(u16::from(rd)) });
    const _: () = assert!(
        MAP.port_bit(Role::DirectionLeft).0 == b'D' && MAP.port_bit(Role::DirectionRight).0 == b'D'
    );
    const LEFT_BACK: u8 = MAP.mask(Role::DirectionLeft);
    const RIGHT_BACK: u8 = MAP.mask(Role::DirectionRight);
    let dirs = if lb { LEFT_BACK } else { 0 } | if rb { RIGHT_BACK } else { 0 };
    let d = p.PORTD.portd().read().bits() & !(LEFT_BACK | RIGHT_BACK);
    p.PORTD.portd().write(|w| unsafe { w.bits(d | dirs) });
    // The lights on PC0–PC5 in the order of their bits in `Lights`.
    const _: () = {
        let mut i = 0;
        while i < 6 {
            assert!(MAP.is(Role::LIGHTS[i], b'C', i as u8));
            i += 1;
        }
    };
    let c = p.PORTC.portc().read().bits() & 0xC0;
    p.PORTC
        .portc()
        .write(|w| unsafe { w.bits(c | (l.0 & 0x3F)) });
}

/// Start sending the transmit buffer (the data-register-empty interrupt sends each byte).
fn start_tx() {
    let p = dp();
    let b = p.USART.ucsrb().read().bits();
    p.USART.ucsrb().write(|w| unsafe { w.bits(b | 0x20) });
}

#[avr_device::interrupt(atmega16)]
fn TIMER2_COMP() {
    crate::shared::tick();
}

#[avr_device::interrupt(atmega16)]
fn USART_RXC() {
    RX.push(dp().USART.udr().read().bits());
}

#[avr_device::interrupt(atmega16)]
fn USART_UDRE() {
    let p = dp();
    match TX.next() {
        Some(b) => {
            p.USART.udr().write(|w| unsafe { w.bits(b) });
        }
        None => {
            let b = p.USART.ucsrb().read().bits();
            p.USART.ucsrb().write(|w| unsafe { w.bits(b & !0x20) });
        }
    }
}

/// The EEPROM (512 bytes; the two table records take the first 185).
pub struct Eeprom;

const _: () = assert!(store::EEPROM_BYTES <= 512);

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
            // EEMWE, then EEWE within four cycles.
            p.EEPROM.eecr().write(|w| unsafe { w.bits(0x04) });
            p.EEPROM.eecr().write(|w| unsafe { w.bits(0x06) });
        });
    }
}
