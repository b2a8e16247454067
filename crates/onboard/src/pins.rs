//! The pin map of each board, in one place: a const table of (role, port, bit) with the data
//! addresses of the registers that processor in the loop reads and writes, and the [`Board`]
//! interface that each board's code implements.
//!
//! The board code (`src/board/`) takes its port masks from the table and checks its
//! bit-twiddling against it at compile time; the harness (`harness/src/pil.rs`) sets the
//! chip's input pins and reads its output pins and registers from the same table; the wiring
//! tables of `firmware/README.md` are checked against it (`readme_shows_the_pin_maps`).

use teachbots_brain::{Lights, MotorCommand};

use crate::inputs::Readings;
use crate::store;

/// What a pin does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Role {
    /// Distance sensor front-left (analog).
    DistanceFrontLeft,
    /// Distance sensor front-right (analog).
    DistanceFrontRight,
    /// Distance sensor left (analog).
    DistanceLeft,
    /// Distance sensor right (analog).
    DistanceRight,
    /// Receiver pair, left magnitude (analog); in the tone model the averaged magnitude.
    ReceiverLeft,
    /// Receiver pair, right magnitude (analog; the receiver-pair model only).
    ReceiverRight,
    /// Tone detector left (active low).
    ToneLeft,
    /// Tone detector middle (active low).
    ToneMiddle,
    /// Tone detector right (active low).
    ToneRight,
    /// Button right (active low, pull-up).
    ButtonRight,
    /// Button left.
    ButtonLeft,
    /// Button forward.
    ButtonForward,
    /// Button stop.
    ButtonStop,
    /// Button learn.
    ButtonLearn,
    /// Button test.
    ButtonTest,
    /// Light: target seen (active high).
    LightTarget,
    /// Light: target to the left.
    LightLeft,
    /// Light: target to the right.
    LightRight,
    /// Light: too close.
    LightTooClose,
    /// Light: too far.
    LightTooFar,
    /// Light: capture.
    LightCapture,
    /// Left wheel's direction (high = backwards).
    DirectionLeft,
    /// Right wheel's direction (high = backwards).
    DirectionRight,
    /// Left wheel's PWM (Timer 1's OC1A).
    PwmLeft,
    /// Right wheel's PWM (Timer 1's OC1B).
    PwmRight,
    /// IR transmitter: the robot's carrier (Timer 0's compare output).
    IrCarrier,
    /// UART receive: the link.
    Rxd,
    /// UART transmit: the link.
    Txd,
    /// 74HC595 serial data.
    ShiftData,
    /// 74HC595 latch.
    ShiftLatch,
    /// 74HC595 shift clock.
    ShiftClock,
}

impl Role {
    /// The six buttons in [`crate::inputs::button`]'s bit order.
    pub const BUTTONS: [Role; 6] = [
        Role::ButtonRight,
        Role::ButtonLeft,
        Role::ButtonForward,
        Role::ButtonStop,
        Role::ButtonLearn,
        Role::ButtonTest,
    ];
    /// The six lights in [`Lights`]' bit order.
    pub const LIGHTS: [Role; 6] = [
        Role::LightTarget,
        Role::LightLeft,
        Role::LightRight,
        Role::LightTooClose,
        Role::LightTooFar,
        Role::LightCapture,
    ];
    /// The tone detectors left, middle, right ([`Readings::tones`]' bit order).
    pub const TONES: [Role; 3] = [Role::ToneLeft, Role::ToneMiddle, Role::ToneRight];
    /// The distance sensors in [`Readings::distance`]' order.
    pub const DISTANCE: [Role; 4] = [
        Role::DistanceFrontLeft,
        Role::DistanceFrontRight,
        Role::DistanceLeft,
        Role::DistanceRight,
    ];

    /// An output the program drives (its port's data-direction bit set).
    pub const fn is_output(self) -> bool {
        matches!(
            self,
            Role::LightTarget
                | Role::LightLeft
                | Role::LightRight
                | Role::LightTooClose
                | Role::LightTooFar
                | Role::LightCapture
                | Role::DirectionLeft
                | Role::DirectionRight
                | Role::PwmLeft
                | Role::PwmRight
                | Role::IrCarrier
                | Role::Txd
                | Role::ShiftData
                | Role::ShiftLatch
                | Role::ShiftClock
        )
    }

    /// A digital input with the pull-up on (the buttons and the tone detectors' open
    /// outputs).
    pub const fn pulled_up(self) -> bool {
        matches!(
            self,
            Role::ButtonRight
                | Role::ButtonLeft
                | Role::ButtonForward
                | Role::ButtonStop
                | Role::ButtonLearn
                | Role::ButtonTest
                | Role::ToneLeft
                | Role::ToneMiddle
                | Role::ToneRight
        )
    }

    /// What it is, as the README's tables say it.
    pub const fn describe(self) -> &'static str {
        match self {
            Role::DistanceFrontLeft => "distance sensor front-left (analog, higher = nearer)",
            Role::DistanceFrontRight => "distance sensor front-right",
            Role::DistanceLeft => "distance sensor left",
            Role::DistanceRight => "distance sensor right",
            Role::ReceiverLeft => "receiver pair left; tone model: averaged magnitude",
            Role::ReceiverRight => "receiver pair right",
            Role::ToneLeft => "tone detector left (active low, e.g. LM567)",
            Role::ToneMiddle => "tone detector middle",
            Role::ToneRight => "tone detector right",
            Role::ButtonRight => "button right (to GND, internal pull-up)",
            Role::ButtonLeft => "button left",
            Role::ButtonForward => "button forward",
            Role::ButtonStop => "button stop",
            Role::ButtonLearn => "button learn",
            Role::ButtonTest => "button test",
            Role::LightTarget => "light: target seen (active high)",
            Role::LightLeft => "light: target left",
            Role::LightRight => "light: target right",
            Role::LightTooClose => "light: too close",
            Role::LightTooFar => "light: too far",
            Role::LightCapture => "light: capture",
            Role::DirectionLeft => "direction left wheel (high = backwards)",
            Role::DirectionRight => "direction right wheel (high = backwards)",
            Role::PwmLeft => "PWM left wheel (Timer 1, to the motor driver)",
            Role::PwmRight => "PWM right wheel",
            Role::IrCarrier => {
                "IR transmitter: the robot's carrier (`cal::carrier_hz`, 55.6 kHz for ID 0)"
            }
            Role::Rxd => "UART receive: the link (RF serial module)",
            Role::Txd => "UART transmit: the link",
            Role::ShiftData => "74HC595 data",
            Role::ShiftLatch => "74HC595 latch",
            Role::ShiftClock => "74HC595 clock",
        }
    }
}

/// Where a pin is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum At {
    /// Port `port` (`b'A'`…`b'D'`), bit `bit`; `adc` its ADC channel where it is read as
    /// analog.
    Port {
        /// The port's letter.
        port: u8,
        /// The bit.
        bit: u8,
        /// The ADC channel, where the pin is read through the ADC.
        adc: Option<u8>,
    },
    /// An analog-only input (no port bit): this ADC channel.
    Adc(u8),
    /// An output of the 74HC595 shift register, Q0…Q7.
    Shift(u8),
}

/// One pin of a board.
#[derive(Clone, Copy, Debug)]
pub struct Pin {
    /// What it does.
    pub role: Role,
    /// Where it is.
    pub at: At,
    /// Its name on the board's header ("PA0 (ADC0)", "A0 (PC0)", "Q0").
    pub label: &'static str,
}

/// Data addresses (the data space, I/O registers at `0x20 +` their I/O address) of the
/// registers that processor in the loop reads and writes.
#[derive(Clone, Copy, Debug)]
pub struct Registers {
    /// PORTA…PORTD (0 where the chip has no such port).
    pub port: [u16; 4],
    /// UCSRB / UCSR0B: the UART's enables.
    pub ucsrb: u16,
    /// OCR1AL: the left wheel's duty.
    pub ocr1al: u16,
    /// OCR1BL: the right wheel's duty.
    pub ocr1bl: u16,
    /// The IR carrier timer's register with its clock select in bits 0–2 (TCCR0 / TCCR0B).
    pub carrier_clock: u16,
}

/// A board's pin map.
#[derive(Clone, Copy, Debug)]
pub struct Map {
    /// Its name (simavr's core, the images' file-name prefix).
    pub name: &'static str,
    /// CPU clock, Hz.
    pub f_cpu: u32,
    /// Every pin the program uses.
    pub pins: &'static [Pin],
    /// The registers processor in the loop touches.
    pub regs: Registers,
}

const fn port(port: u8, bit: u8, label: &'static str, role: Role) -> Pin {
    Pin {
        role,
        at: At::Port {
            port,
            bit,
            adc: None,
        },
        label,
    }
}

const fn analog(port: u8, bit: u8, adc: u8, label: &'static str, role: Role) -> Pin {
    Pin {
        role,
        at: At::Port {
            port,
            bit,
            adc: Some(adc),
        },
        label,
    }
}

/// The ATmega16 at 8 MHz (crystal), pin-compatible with the paper's ATmega8535 (40-pin DIP).
/// The program switches JTAG off at start (it owns PC2–PC5 on a new chip).
pub const ATMEGA16: Map = Map {
    name: "atmega16",
    f_cpu: 8_000_000,
    pins: &[
        analog(b'A', 0, 0, "PA0 (ADC0)", Role::DistanceFrontLeft),
        analog(b'A', 1, 1, "PA1 (ADC1)", Role::DistanceFrontRight),
        analog(b'A', 2, 2, "PA2 (ADC2)", Role::DistanceLeft),
        analog(b'A', 3, 3, "PA3 (ADC3)", Role::DistanceRight),
        analog(b'A', 4, 4, "PA4 (ADC4)", Role::ReceiverLeft),
        analog(b'A', 5, 5, "PA5 (ADC5)", Role::ReceiverRight),
        port(b'A', 6, "PA6", Role::ButtonForward),
        port(b'A', 7, "PA7", Role::ButtonStop),
        port(b'B', 0, "PB0", Role::ToneLeft),
        port(b'B', 1, "PB1", Role::ToneMiddle),
        port(b'B', 2, "PB2", Role::ToneRight),
        port(b'B', 3, "PB3 (OC0)", Role::IrCarrier),
        port(b'C', 0, "PC0", Role::LightTarget),
        port(b'C', 1, "PC1", Role::LightLeft),
        port(b'C', 2, "PC2", Role::LightRight),
        port(b'C', 3, "PC3", Role::LightTooClose),
        port(b'C', 4, "PC4", Role::LightTooFar),
        port(b'C', 5, "PC5", Role::LightCapture),
        port(b'C', 6, "PC6", Role::ButtonLearn),
        port(b'C', 7, "PC7", Role::ButtonTest),
        port(b'D', 0, "PD0 (RXD)", Role::Rxd),
        port(b'D', 1, "PD1 (TXD)", Role::Txd),
        port(b'D', 2, "PD2", Role::ButtonRight),
        port(b'D', 3, "PD3", Role::ButtonLeft),
        port(b'D', 4, "PD4 (OC1B)", Role::PwmRight),
        port(b'D', 5, "PD5 (OC1A)", Role::PwmLeft),
        port(b'D', 6, "PD6", Role::DirectionLeft),
        port(b'D', 7, "PD7", Role::DirectionRight),
    ],
    regs: Registers {
        port: [0x3B, 0x38, 0x35, 0x32],
        ucsrb: 0x2A,
        ocr1al: 0x4A,
        ocr1bl: 0x48,
        carrier_clock: 0x53,
    },
};

/// The ATmega328P at 16 MHz: an Arduino Uno or Nano. The six lights and the two direction
/// pins are on a 74HC595 (the Uno has too few pins for them, the buttons and the sensors);
/// in the tone model A5 is the left tone detector, read through the ADC as A6 and A7 (the
/// Nano's analog-only pins) are.
pub const ATMEGA328P: Map = Map {
    name: "atmega328p",
    f_cpu: 16_000_000,
    pins: &[
        analog(b'C', 0, 0, "A0 (PC0)", Role::DistanceFrontLeft),
        analog(b'C', 1, 1, "A1 (PC1)", Role::DistanceFrontRight),
        analog(b'C', 2, 2, "A2 (PC2)", Role::DistanceLeft),
        analog(b'C', 3, 3, "A3 (PC3)", Role::DistanceRight),
        analog(b'C', 4, 4, "A4 (PC4)", Role::ReceiverLeft),
        analog(b'C', 5, 5, "A5 (PC5)", Role::ReceiverRight),
        analog(b'C', 5, 5, "A5 (PC5)", Role::ToneLeft),
        Pin {
            role: Role::ToneMiddle,
            at: At::Adc(6),
            label: "A6 (Nano)",
        },
        Pin {
            role: Role::ToneRight,
            at: At::Adc(7),
            label: "A7 (Nano)",
        },
        port(b'D', 0, "D0 (PD0, RXD)", Role::Rxd),
        port(b'D', 1, "D1 (PD1, TXD)", Role::Txd),
        port(b'D', 2, "D2 (PD2)", Role::ButtonRight),
        port(b'D', 3, "D3 (PD3)", Role::ButtonLeft),
        port(b'D', 4, "D4 (PD4)", Role::ButtonForward),
        port(b'D', 5, "D5 (PD5)", Role::ButtonStop),
        port(b'D', 6, "D6 (PD6, OC0A)", Role::IrCarrier),
        port(b'D', 7, "D7 (PD7)", Role::ButtonLearn),
        port(b'B', 0, "D8 (PB0)", Role::ButtonTest),
        port(b'B', 1, "D9 (PB1, OC1A)", Role::PwmLeft),
        port(b'B', 2, "D10 (PB2, OC1B)", Role::PwmRight),
        port(b'B', 3, "D11 (PB3)", Role::ShiftData),
        port(b'B', 4, "D12 (PB4)", Role::ShiftLatch),
        port(b'B', 5, "D13 (PB5)", Role::ShiftClock),
        shift(0, Role::LightTarget),
        shift(1, Role::LightLeft),
        shift(2, Role::LightRight),
        shift(3, Role::LightTooClose),
        shift(4, Role::LightTooFar),
        shift(5, Role::LightCapture),
        shift(6, Role::DirectionLeft),
        shift(7, Role::DirectionRight),
    ],
    regs: Registers {
        port: [0, 0x25, 0x28, 0x2B],
        ucsrb: 0xC1,
        ocr1al: 0x88,
        ocr1bl: 0x8A,
        carrier_clock: 0x45,
    },
};

const fn shift(q: u8, role: Role) -> Pin {
    const Q: [&str; 8] = [
        "595 Q0", "595 Q1", "595 Q2", "595 Q3", "595 Q4", "595 Q5", "595 Q6", "595 Q7",
    ];
    Pin {
        role,
        at: At::Shift(q),
        label: Q[q as usize],
    }
}

impl Map {
    /// Where the (first) pin of `role` is; None if the board has none. In a const context a
    /// missing role is a compile-time error through [`Map::port_bit`] and friends.
    pub const fn at(&self, role: Role) -> Option<At> {
        let mut i = 0;
        while i < self.pins.len() {
            if self.pins[i].role as u8 == role as u8 {
                return Some(self.pins[i].at);
            }
            i += 1;
        }
        None
    }

    /// The port letter and bit of `role`'s pin (it must be a port pin).
    pub const fn port_bit(&self, role: Role) -> (u8, u8) {
        match self.at(role) {
            Some(At::Port { port, bit, .. }) => (port, bit),
            _ => panic!("no port pin of this role on this board"),
        }
    }

    /// Whether `role` is on port `port`, bit `bit`.
    pub const fn is(&self, role: Role, port: u8, bit: u8) -> bool {
        matches!(self.at(role), Some(At::Port { port: p, bit: b, .. }) if p == port && b == bit)
    }

    /// Whether `role` is on the 74HC595's output `q`.
    pub const fn is_shift(&self, role: Role, q: u8) -> bool {
        matches!(self.at(role), Some(At::Shift(s)) if s == q)
    }

    /// The ADC channel `role` is read on.
    pub const fn adc(&self, role: Role) -> u8 {
        match self.at(role) {
            Some(At::Port { adc: Some(c), .. }) | Some(At::Adc(c)) => c,
            _ => panic!("no analog pin of this role on this board"),
        }
    }

    /// The bit mask of `role`'s pin in its port.
    pub const fn mask(&self, role: Role) -> u8 {
        1 << self.port_bit(role).1
    }

    /// The port pins of `port` that are outputs (its DDR value).
    pub const fn outputs(&self, port: u8) -> u8 {
        self.port_mask(port, true)
    }

    /// The port pins of `port` that are pulled-up inputs (its PORT value at set-up).
    pub const fn pull_ups(&self, port: u8) -> u8 {
        self.port_mask(port, false)
    }

    /// [`Map::outputs`] of the ports A to D.
    pub const fn outputs_by_port(&self) -> [u8; 4] {
        [
            self.outputs(b'A'),
            self.outputs(b'B'),
            self.outputs(b'C'),
            self.outputs(b'D'),
        ]
    }

    /// [`Map::pull_ups`] of the ports A to D.
    pub const fn pull_ups_by_port(&self) -> [u8; 4] {
        [
            self.pull_ups(b'A'),
            self.pull_ups(b'B'),
            self.pull_ups(b'C'),
            self.pull_ups(b'D'),
        ]
    }

    /// The ADC channels of the receiver pair's left and right magnitudes.
    pub const fn receivers(&self) -> [u8; 2] {
        [self.adc(Role::ReceiverLeft), self.adc(Role::ReceiverRight)]
    }

    const fn port_mask(&self, port: u8, outputs: bool) -> u8 {
        let mut m = 0;
        let mut i = 0;
        while i < self.pins.len() {
            let p = self.pins[i];
            let wanted = if outputs {
                p.role.is_output()
            } else {
                p.role.pulled_up()
            };
            if let At::Port {
                port: q,
                bit,
                adc: None,
            } = p.at
                && q == port
                && wanted
            {
                m |= 1 << bit;
            }
            i += 1;
        }
        m
    }

    /// The data address of PORTx for port letter `port` (None where the chip has no such
    /// port).
    pub fn port_register(&self, port: u8) -> Option<u16> {
        let i = usize::from(port.checked_sub(b'A')?);
        self.regs.port.get(i).copied().filter(|&a| a != 0)
    }
}

/// What each board's code gives the robot program (`src/board/`): one implementation per
/// board, chosen by the board feature. Its interrupts (the tick, the UART) are its own.
pub trait Board {
    /// The board's pin map.
    const PINS: &'static Map;
    /// The EEPROM.
    type Eeprom: store::Eeprom;
    /// Set up ports, timers, ADC and UART (interrupts still disabled); the IR carrier of
    /// robot `id`.
    fn init(id: u8);
    /// Read the sensors, tone detectors and buttons into `r` (in place: a `Readings`
    /// returned by value is staged on the stack and copied, which costs flash on an 8-bit
    /// chip).
    fn read(r: &mut Readings);
    /// Drive the wheels and lights.
    fn output(m: MotorCommand, l: Lights);
    /// Start sending the transmit buffer (the data-register-empty interrupt sends each
    /// byte).
    fn start_tx();
    /// The one EEPROM.
    fn eeprom() -> Self::Eeprom;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Markdown table of a board's pins, as firmware/README.md shows it.
    fn table(m: &Map) -> String {
        let mut s = String::from("| pin | use |\n|---|---|\n");
        for p in m.pins {
            s += &format!("| {} | {} |\n", p.label, p.role.describe());
        }
        s
    }

    #[test]
    fn readme_shows_the_pin_maps() {
        let readme = include_str!("../../../firmware/README.md");
        let missing: Vec<String> = [&ATMEGA16, &ATMEGA328P]
            .into_iter()
            .map(|m| (m.name, table(m)))
            .filter(|(_, t)| !readme.contains(t))
            .map(|(name, t)| format!("{name}:\n{t}"))
            .collect();
        assert!(
            missing.is_empty(),
            "firmware/README.md must show these pin maps as made from src/pins.rs:\n{}",
            missing.join("\n")
        );
    }

    #[test]
    fn no_two_roles_share_a_pin_but_the_tone_models() {
        for m in [&ATMEGA16, &ATMEGA328P] {
            for (i, a) in m.pins.iter().enumerate() {
                assert_eq!(m.at(a.role), Some(a.at), "{}: {:?} twice", m.name, a.role);
                for b in &m.pins[i + 1..] {
                    let shared = (a.role, b.role) == (Role::ReceiverRight, Role::ToneLeft);
                    assert!(
                        a.at != b.at || shared,
                        "{}: {:?} and {:?} on one pin",
                        m.name,
                        a.role,
                        b.role
                    );
                }
            }
        }
    }

    #[test]
    fn every_board_has_every_input_and_output_of_the_program() {
        let all = Role::BUTTONS
            .iter()
            .chain(&Role::LIGHTS)
            .chain(&Role::TONES)
            .chain(&Role::DISTANCE)
            .chain(&[
                Role::ReceiverLeft,
                Role::ReceiverRight,
                Role::DirectionLeft,
                Role::DirectionRight,
                Role::PwmLeft,
                Role::PwmRight,
                Role::IrCarrier,
                Role::Rxd,
                Role::Txd,
            ]);
        for r in all {
            for m in [&ATMEGA16, &ATMEGA328P] {
                assert!(m.at(*r).is_some(), "{}: no {r:?}", m.name);
            }
        }
    }

    #[test]
    fn masks_are_what_the_boards_set_up() {
        // The ATmega16's DDR and pull-up values as its set-up wrote them before the table.
        let m = &ATMEGA16;
        assert_eq!(b"ABCD".map(|p| m.outputs(p)), [0x00, 0x08, 0x3F, 0xF2]);
        assert_eq!(b"ABCD".map(|p| m.pull_ups(p)), [0xC0, 0x07, 0xC0, 0x0C]);
        let m = &ATMEGA328P;
        assert_eq!(b"BD".map(|p| m.outputs(p)), [0x3E, 0x42]);
        assert_eq!(b"BD".map(|p| m.pull_ups(p)), [0x01, 0xBC]);
        assert_eq!(m.port_register(b'A'), None);
        assert_eq!(ATMEGA16.port_register(b'C'), Some(0x35));
    }
}
