//! ATmega16 at 8 MHz (crystal), pin-compatible with the paper's ATmega8535.
//!
//! | pins | use |
//! |---|---|
//! | PA0–PA3 (ADC0–3) | distance sensors front-left, front-right, left, right |
//! | PA4, PA5 (ADC4, 5) | receiver pair left, right magnitude; tone model: PA4 = averaged magnitude |
//! | PA6, PA7 | buttons forward, stop (active low, pull-ups) |
//! | PB0–PB2 | tone detectors left, middle, right (active low, e.g. LM567) |
//! | PB3 (OC0) | IR transmitter: the robot's carrier |
//! | PB5–PB7 | ISP (MOSI, MISO, SCK) |
//! | PC0–PC5 | lights: target, left, right, too close, too far, capture (active high) |
//! | PC6, PC7 | buttons learn, test |
//! | PD0, PD1 | UART RXD, TXD: the link (RF serial module) |
//! | PD2, PD3 | buttons right, left |
//! | PD4 (OC1B), PD5 (OC1A) | PWM right, left wheel |
//! | PD6, PD7 | direction left, right wheel (high = backwards) |

use avr_device::atmega16::Peripherals;
use teachbots_brain::{Lights, MotorCommand};
use teachbots_firmware::inputs::{Readings, button};
use teachbots_firmware::{cal, store};

use crate::shared::{RX, TX};

/// CPU clock.
pub const F_CPU: u32 = 8_000_000;

fn dp() -> Peripherals {
    // SAFETY: single-core; each register is used by one context (main loop or one interrupt).
    unsafe { Peripherals::steal() }
}

/// Set up ports, timers, ADC and UART (interrupts still disabled); the IR carrier of robot
/// `id`.
pub fn init(id: u8) {
    let p = dp();
    // JTAG off (it owns PC2–PC5 on a new ATmega16): JTD written twice within four cycles.
    let m = p.CPU.mcucsr().read().bits() | 0x80;
    p.CPU.mcucsr().write(|w| unsafe { w.bits(m) });
    p.CPU.mcucsr().write(|w| unsafe { w.bits(m) });
    // Ports: outputs, and pull-ups on the inputs.
    p.PORTA.porta().write(|w| unsafe { w.bits(0xC0) });
    p.PORTB.ddrb().write(|w| unsafe { w.bits(0x08) });
    p.PORTB.portb().write(|w| unsafe { w.bits(0x07) });
    p.PORTC.ddrc().write(|w| unsafe { w.bits(0x3F) });
    p.PORTC.portc().write(|w| unsafe { w.bits(0xC0) });
    p.PORTD.ddrd().write(|w| unsafe { w.bits(0xF2) });
    p.PORTD.portd().write(|w| unsafe { w.bits(0x0C) });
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
pub fn read(r: &mut Readings) {
    let p = dp();
    for (ch, d) in (0..4).zip(r.distance.iter_mut()) {
        *d = adc(ch, true) as u8;
    }
    r.magnitude = [adc(4, false), adc(5, false)];
    // Active low: a pressed button or a firing detector reads 0.
    let (a, b, c, d) = (
        !p.PORTA.pina().read().bits(),
        !p.PORTB.pinb().read().bits(),
        !p.PORTC.pinc().read().bits(),
        !p.PORTD.pind().read().bits(),
    );
    r.tones = b & 0x07;
    // PD2, PD3 right, left (bits 0, 1); PA6, PA7 forward, stop (2, 3); PC6, PC7 learn,
    // test (4, 5).
    const _: () = assert!(button::RIGHT == 1 && button::LEFT == 2 && button::FORWARD == 4);
    const _: () = assert!(button::STOP == 8 && button::LEARN == 16 && button::TEST == 32);
    r.buttons = (d >> 2) & 0x03 | (a >> 4) & 0x0C | (c >> 2) & 0x30;
}

/// Drive the wheels and lights.
pub fn output(m: MotorCommand, l: Lights) {
    let p = dp();
    let ((ld, lb), (rd, rb)) = super::wheels(m);
    p.TC1.ocr1a().write(|w| unsafe { w.bits(u16::from(ld)) });
    p.TC1.ocr1b().write(|w| unsafe { w.bits(u16::from(rd)) });
    let dirs = if lb { 0x40 } else { 0 } | if rb { 0x80 } else { 0 };
    let d = p.PORTD.portd().read().bits() & 0x3F;
    p.PORTD.portd().write(|w| unsafe { w.bits(d | dirs) });
    let c = p.PORTC.portc().read().bits() & 0xC0;
    p.PORTC
        .portc()
        .write(|w| unsafe { w.bits(c | (l.0 & 0x3F)) });
}

/// Start sending the transmit buffer (the data-register-empty interrupt sends each byte).
pub fn start_tx() {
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

impl Eeprom {
    /// The one EEPROM.
    pub fn take() -> Self {
        Self
    }
}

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
