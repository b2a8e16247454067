//! The processor-in-the-loop module's tests (split from `pil.rs`).

use super::*;

#[test]
fn wheel_speeds_invert_the_firmwares_duty() {
    // The firmware's own function (crates/onboard/src/wheels.rs, what board/ writes to the PWM
    // compare registers and direction pins), not a copy of its formula.
    for v in -100_i8..=100 {
        let (duty, backwards) = teachbots_onboard::wheels::wheel(v);
        assert_eq!(wheel_speed(duty, backwards), v, "{v}");
    }
}

#[test]
fn pair_strengths_scale_to_adc_counts() {
    let q = Quantiser {
        world_k: 1 << 26,
        tones: None,
    };
    let mut raw = Raw::default();
    let s = (1_u32 << 26) / 36; // 6 cm
    raw.ir
        .push(teachbots_brain::IrChannel {
            carrier: cal::TARGET_CARRIER,
            strength: [s, s / 4, 0],
            payload: None,
        })
        .unwrap();
    let (r, _) = q.readings(&raw);
    assert_eq!(r.magnitude, [900, 225]);
}

/// The tone model as the chip hears it: each detector fires at the world's detect level
/// (not below), the mean strength reads so that the world's too-close level is the
/// chip's, other carriers are not heard, and the payload on the target's carrier is.
#[test]
fn tone_strengths_become_detector_bits_and_the_chips_magnitude() {
    let (detect, close) = (40_u32, 3_000_u32);
    let q = Quantiser {
        world_k: 1,
        tones: Some((detect, close)),
    };
    assert!(q.tones());
    let chip_close = u32::from(cal::TONES.close.enter as u16);
    let heard = |strength: [u32; 3], carrier: u8| {
        let mut raw = Raw::default();
        raw.ir
            .push(teachbots_brain::IrChannel {
                carrier,
                strength,
                payload: Some(Payload::plain(carrier)),
            })
            .unwrap();
        q.readings(&raw)
    };
    let (r, p) = heard([detect, detect - 1, close * 3], cal::TARGET_CARRIER);
    assert_eq!(
        r.tones, 0b101,
        "left at the level, middle under it, right over it"
    );
    let avg = (2 * detect - 1 + close * 3) / 3;
    assert_eq!(
        u32::from(r.magnitude[0]),
        (avg * chip_close + close / 2) / close
    );
    assert_eq!(p, Some(Payload::plain(cal::TARGET_CARRIER)));
    let (r, _) = heard([close; 3], cal::TARGET_CARRIER);
    assert_eq!(
        (r.tones, u32::from(r.magnitude[0])),
        (0b111, chip_close),
        "the world's too-close level is the chip's"
    );
    let (r, _) = heard([close * 1000; 3], cal::TARGET_CARRIER);
    assert_eq!(r.magnitude[0], 1023, "a 10-bit ADC saturates");
    let (r, p) = heard([close; 3], cal::TARGET_CARRIER + 1);
    assert_eq!(
        (r.tones, r.magnitude, p),
        (0, [0, 0], None),
        "another carrier"
    );
}
