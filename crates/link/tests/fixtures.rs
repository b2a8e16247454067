//! Byte fixtures, smoltcp `wire` style: each message's exact bytes on the wire (the examples of
//! PROTOCOL.md, which must be kept the same), encoded from the struct and decoded back.

use teachbots_brain::{Behaviour, FollowAction, Lights, Mode, MotorCommand};
use teachbots_link::wire::{
    self, DecodeError, ErrorCode, Frame, MAX_COBS, MAX_WIRE, Message, Receiver, RobotInfo,
    StateReport, TableSource, cobs_decode, cobs_decode_in_place, cobs_encode, cobs_encode_in_place,
};

use crate::util::{hex, pattern_image};

const LEARN: Mode = Mode {
    learn_avoid: false,
    learn_follow: true,
};

const TABLE_BYTES: &str = "00 01 02 03 04 05 06 07 08 09 0a 0b 0c 0d 0e 0f 10 11 12 13 14 15 16 17
    18 19 1a 1b 1c 1d 1e 1f 20 21 22 23 24 25 26 27 28 29 2a 2b 2c 2d 2e 2f
    f0 ef ee ed ec eb ea e9 e8 e7 e6 e5 e4 e3 e2 e1 e0 df de dd dc db da d9 d8 d7 d6 d5 d4 d3 d2 d1 d0
    cf ce cd";

/// (frame, raw bytes before COBS, bytes on the wire)
fn fixtures() -> Vec<(Frame, Vec<u8>, Vec<u8>)> {
    let table_raw =
        |ty: &str, seq: &str, crc: &str| hex(&format!("{ty} {seq} 54 {TABLE_BYTES} {crc}"));
    // The table payload starts with a zero (avoid[0][0]), so COBS codes it: 04 ty seq 54, then
    // 56 and the 85 bytes that follow up to the end (0x56 = 86 = 85 + 1).
    let table_wire = |ty: &str, seq: &str, crc: &str| {
        let rest = TABLE_BYTES.trim_start_matches("00");
        hex(&format!("00 04 {ty} {seq} 54 56 {rest} {crc} 00"))
    };
    vec![
        (
            Frame::new(1, Message::Hello { version: 1 }),
            hex("01 01 01 01 e6 54"),
            hex("00 07 01 01 01 01 e6 54 00"),
        ),
        (
            Frame::new(
                1,
                Message::HelloReply(RobotInfo {
                    version: 1,
                    robot_id: 0,
                    mode: Mode::TEST,
                    tables: TableSource::Blank,
                }),
            ),
            hex("81 01 07 01 00 00 10 09 f0 01 78 c4"),
            hex("00 05 81 01 07 01 01 07 10 09 f0 01 78 c4 00"),
        ),
        (
            Frame::new(2, Message::SetMode(LEARN)),
            hex("02 02 01 02 14 bb"),
            hex("00 07 02 02 01 02 14 bb 00"),
        ),
        (
            Frame::new(2, Message::Ack { of: 2, step: 1000 }),
            hex("80 02 05 02 00 00 03 e8 82 ab"),
            hex("00 05 80 02 05 02 01 05 03 e8 82 ab 00"),
        ),
        (
            Frame::new(
                3,
                Message::Advise {
                    action: Some(FollowAction::Forward),
                    hold_ms: 0,
                },
            ),
            hex("03 03 03 02 00 00 db 9e"),
            hex("00 05 03 03 03 02 01 03 db 9e 00"),
        ),
        (
            Frame::new(
                4,
                Message::Advise {
                    action: None,
                    hold_ms: 500,
                },
            ),
            hex("03 04 03 ff 01 f4 81 e3"),
            hex("00 09 03 04 03 ff 01 f4 81 e3 00"),
        ),
        (
            Frame::new(5, Message::GetState),
            hex("04 05 00 ef a9"),
            hex("00 03 04 05 03 ef a9 00"),
        ),
        (
            Frame::new(
                5,
                Message::State(StateReport {
                    step: 1001,
                    mode: LEARN,
                    behaviour: Behaviour::Follow,
                    state: 4,
                    action: 2,
                    advised: true,
                    reward: Some(2),
                    captured: None,
                    lights: Lights(Lights::TARGET),
                    motor: MotorCommand {
                        left: 100,
                        right: 100,
                    },
                }),
            ),
            hex("84 05 0e 00 00 03 e9 02 01 04 02 03 02 ff 01 64 64 f2 f2"),
            hex("00 04 84 05 0e 01 0f 03 e9 02 01 04 02 03 02 ff 01 64 64 f2 f2 00"),
        ),
        (
            Frame::new(6, Message::ReadTables),
            hex("05 06 00 8d ca"),
            hex("00 03 05 06 03 8d ca 00"),
        ),
        (
            Frame::new(9, Message::Jumped),
            hex("07 09 00 f3 94"),
            hex("00 03 07 09 03 f3 94 00"),
        ),
        (
            Frame::new(6, Message::Tables(pattern_image())),
            table_raw("85", "06", "b2 72"),
            table_wire("85", "06", "b2 72"),
        ),
        (
            Frame::new(7, Message::WriteTables(pattern_image())),
            table_raw("06", "07", "55 0c"),
            table_wire("06", "07", "55 0c"),
        ),
        (
            Frame::new(
                8,
                Message::Error {
                    code: ErrorCode::BadValue,
                    detail: 0,
                },
            ),
            hex("ff 08 02 03 00 f5 53"),
            hex("00 05 ff 08 02 03 03 f5 53 00"),
        ),
    ]
}

#[test]
fn every_message_type_has_a_fixture() {
    let mut types: Vec<u8> = fixtures().iter().map(|(f, _, _)| f.msg.ty()).collect();
    types.sort_unstable();
    types.dedup();
    assert_eq!(
        types,
        [
            0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x80, 0x81, 0x84, 0x85, 0xff
        ]
    );
}

#[test]
fn encode_gives_the_fixture_bytes() {
    for (frame, raw, on_wire) in fixtures() {
        let mut buf = [0_u8; wire::MAX_RAW];
        let n = frame.to_raw(&mut buf);
        assert_eq!(&buf[..n], &raw[..], "raw bytes of {frame:?}");
        assert_eq!(
            frame.encode().as_bytes(),
            &on_wire[..],
            "wire bytes of {frame:?}"
        );
        assert!(on_wire.len() <= MAX_WIRE);
        // Encoding into a buffer that held another frame gives the same bytes.
        let mut e = Frame::new(9, Message::Tables(pattern_image())).encode();
        frame.encode_into(&mut e);
        assert_eq!(e.as_bytes(), &on_wire[..], "encode_into of {frame:?}");
    }
}

#[test]
fn a_hello_reply_names_where_the_tables_came_from() {
    for t in 0..4 {
        let src = TableSource::from_u8(t).unwrap();
        let f = Frame::new(
            1,
            Message::HelloReply(RobotInfo {
                version: 1,
                robot_id: 3,
                mode: Mode::TEST,
                tables: src,
            }),
        );
        let e = f.encode();
        let b = e.as_bytes();
        assert_eq!(Frame::decode(&b[1..b.len() - 1]), Ok(f));
        assert_eq!(src.fell_back(), t == 1 || t == 2);
    }
    // Source byte 4 is out of range: a bad value at payload offset 6.
    let mut raw = hex("81 01 07 01 00 00 10 09 f0 04");
    let crc = wire::crc16(&raw).to_be_bytes();
    raw.extend_from_slice(&crc);
    assert_eq!(
        Frame::from_raw(&raw),
        Err(DecodeError::Value {
            ty: 0x81,
            offset: 6,
            value: 4
        })
    );
}

#[test]
fn in_place_cobs_equals_the_copying_cobs() {
    let mut state = 0x1234_5678_u32;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state
    };
    for _ in 0..20_000 {
        let n = (next() % 120) as usize;
        // Mostly non-zero bytes, with zeros often enough to make short blocks.
        let data: Vec<u8> = (0..n)
            .map(|_| match next() % 5 {
                0 => 0,
                _ => next() as u8,
            })
            .collect();
        let mut copied = [0_u8; 256];
        let m = cobs_encode(&data, &mut copied).unwrap();
        let mut buf = vec![0_u8; n + 1];
        buf[1..].copy_from_slice(&data);
        assert_eq!(cobs_encode_in_place(&mut buf, n), Some(m));
        assert_eq!(&buf[..m], &copied[..m], "encode {data:?}");
        // And back: decoding in place gives the data; any damage the same error as copying.
        assert_eq!(cobs_decode_in_place(&mut buf), Ok(n));
        assert_eq!(&buf[..n], &data[..]);
        let mut damaged = copied[..m].to_vec();
        if m > 0 {
            let at = (next() as usize) % m;
            damaged[at] = next() as u8;
        }
        let mut out = [0_u8; 256];
        let want = cobs_decode(&damaged, &mut out).map(|k| out[..k].to_vec());
        let got = cobs_decode_in_place(&mut damaged).map(|k| damaged[..k].to_vec());
        assert_eq!(got, want);
    }
    let mut long = [1_u8; 300];
    assert_eq!(cobs_encode_in_place(&mut long, 254), None);
}

#[test]
fn fixture_bytes_decode_to_the_frame() {
    for (frame, raw, on_wire) in fixtures() {
        assert_eq!(Frame::from_raw(&raw), Ok(frame));
        let inner = &on_wire[1..on_wire.len() - 1];
        assert_eq!(Frame::decode(inner), Ok(frame));
        let mut rx = Receiver::new();
        let out: Vec<_> = on_wire.iter().filter_map(|&b| rx.push(b)).collect();
        assert_eq!(out, vec![Ok(frame)]);
    }
}

#[test]
fn all_fixtures_back_to_back_decode_in_order() {
    let all = fixtures();
    let stream: Vec<u8> = all.iter().flat_map(|(_, _, w)| w.clone()).collect();
    let mut rx = Receiver::new();
    let got: Vec<Frame> = stream
        .iter()
        .filter_map(|&b| rx.push(b))
        .map(|r| r.unwrap())
        .collect();
    let want: Vec<Frame> = all.iter().map(|(f, _, _)| *f).collect();
    assert_eq!(got, want);
}

#[test]
fn crc_is_ccitt_false() {
    // The catalogue's check value of CRC-16/IBM-3740 (CCITT-FALSE).
    assert_eq!(wire::crc16(b"123456789"), 0x29b1);
    // And the crc crate's implementation of it, on every length up to a frame and more.
    let reference = crc::Crc::<u16>::new(&crc::CRC_16_IBM_3740);
    let mut x = 0x7eac_4b07_u32;
    for len in 0..300 {
        let bytes: Vec<u8> = (0..len)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                x as u8
            })
            .collect();
        assert_eq!(
            wire::crc16(&bytes),
            reference.checksum(&bytes),
            "{bytes:02x?}"
        );
        let running = bytes
            .iter()
            .fold(wire::CRC16_INIT, |c, &b| wire::crc16_update(c, b));
        assert_eq!(running, wire::crc16(&bytes));
    }
}

#[test]
fn cobs_reference_vectors() {
    let cases: &[(&str, &str)] = &[
        ("00", "01 01"),
        ("00 00", "01 01 01"),
        ("11 22 00 33", "03 11 22 02 33"),
        ("11 22 33 44", "05 11 22 33 44"),
        ("11 00 00 00", "02 11 01 01 01"),
    ];
    for (plain, coded) in cases {
        let (plain, coded) = (hex(plain), hex(coded));
        let mut buf = [0_u8; 16];
        let n = cobs_encode(&plain, &mut buf).unwrap();
        assert_eq!(&buf[..n], &coded[..]);
        let n = cobs_decode(&coded, &mut buf).unwrap();
        assert_eq!(&buf[..n], &plain[..]);
    }
    // 254 non-zero bytes: one full block (code FF) and an empty final block.
    let plain: Vec<u8> = (1..=254).collect();
    let mut buf = [0_u8; 300];
    let n = cobs_encode(&plain, &mut buf).unwrap();
    assert_eq!(n, 256);
    assert_eq!((buf[0], buf[255]), (0xff, 0x01));
    let mut back = [0_u8; 300];
    let m = cobs_decode(&buf[..n], &mut back).unwrap();
    assert_eq!(&back[..m], &plain[..]);
}

/// Decode a hex frame (with its delimiters) through a receiver.
fn decode_wire(s: &str) -> Result<Frame, DecodeError> {
    let mut rx = Receiver::new();
    let mut out: Vec<_> = hex(s).into_iter().filter_map(|b| rx.push(b)).collect();
    assert_eq!(out.len(), 1, "one frame in {s}");
    out.pop().unwrap()
}

#[test]
fn bad_frames_give_the_documented_errors() {
    // PROTOCOL.md "Errors, with examples": keep in step.
    // The hello fixture with its CRC's last byte changed.
    assert_eq!(
        decode_wire("00 07 01 01 01 01 e6 55 00"),
        Err(DecodeError::Crc {
            computed: 0xe654,
            received: 0xe655
        })
    );
    // A COBS code pointing past the end of the frame.
    assert_eq!(
        decode_wire("00 09 01 01 01 01 e6 54 00"),
        Err(DecodeError::Cobs { offset: 7 })
    );
    // Too short for a header and a CRC.
    assert_eq!(
        decode_wire("00 03 01 01 00"),
        Err(DecodeError::Short { len: 2 })
    );
    // Length byte 2, one payload byte.
    assert_eq!(
        decode_wire("00 07 01 01 02 01 e6 54 00"),
        Err(DecodeError::LengthField {
            declared: 2,
            actual: 1
        })
    );
    // Type 0x42 (good CRC): unknown.
    let mut raw = [0_u8; wire::MAX_RAW];
    let mut f = |ty: u8, payload: &[u8]| -> Vec<u8> {
        raw[..3].copy_from_slice(&[ty, 9, payload.len() as u8]);
        raw[3..3 + payload.len()].copy_from_slice(payload);
        let n = 3 + payload.len();
        let crc = wire::crc16(&raw[..n]).to_be_bytes();
        raw[n..n + 2].copy_from_slice(&crc);
        let mut coded = vec![0_u8; 100];
        let m = cobs_encode(&raw[..n + 2], &mut coded).unwrap();
        coded.truncate(m);
        coded
    };
    assert_eq!(
        Frame::decode(&f(0x42, &[])),
        Err(DecodeError::UnknownType { ty: 0x42 })
    );
    assert_eq!(
        Frame::decode(&f(0x04, &[1])),
        Err(DecodeError::PayloadLength {
            ty: 0x04,
            expected: 0,
            found: 1
        })
    );
    // Advice action 4 does not exist; mode bit 2 does not exist; a Q-value of 241.
    assert_eq!(
        Frame::decode(&f(0x03, &[4, 0, 0])),
        Err(DecodeError::Value {
            ty: 3,
            offset: 0,
            value: 4
        })
    );
    assert_eq!(
        Frame::decode(&f(0x02, &[4])),
        Err(DecodeError::Value {
            ty: 2,
            offset: 0,
            value: 4
        })
    );
    let mut tables = [0_u8; 84];
    tables[50] = 241;
    assert_eq!(
        Frame::decode(&f(0x06, &tables)),
        Err(DecodeError::Value {
            ty: 6,
            offset: 50,
            value: 241
        })
    );
    // An unknown error code, a wheel speed of 101, a reward with its flag clear.
    assert_eq!(
        Frame::decode(&f(0xff, &[9, 0])),
        Err(DecodeError::Value {
            ty: 0xff,
            offset: 0,
            value: 9
        })
    );
    let mut state = hex("00 00 03 e9 02 01 04 02 03 02 ff 01 64 64");
    state[12] = 101;
    assert!(matches!(
        Frame::decode(&f(0x84, &state)),
        Err(DecodeError::Value { offset: 12, .. })
    ));
    let mut state = hex("00 00 03 e9 02 01 04 02 03 02 ff 01 64 64");
    state[8] = 0x01; // advised, no reward; reward byte still 2
    assert!(matches!(
        Frame::decode(&f(0x84, &state)),
        Err(DecodeError::Value { offset: 9, .. })
    ));
}

#[test]
fn an_oversized_run_is_reported_once_and_the_next_frame_decodes() {
    let mut rx = Receiver::new();
    let mut out = Vec::new();
    for _ in 0..MAX_COBS + 50 {
        out.extend(rx.push(0x55));
    }
    assert!(out.is_empty(), "nothing before the delimiter");
    out.extend(rx.push(0));
    assert_eq!(out, vec![Err(DecodeError::Oversized)]);
    let good = Frame::new(5, Message::GetState);
    let got: Vec<_> = good
        .encode()
        .as_bytes()
        .iter()
        .filter_map(|&b| rx.push(b))
        .collect();
    assert_eq!(got, vec![Ok(good)]);
}

#[test]
fn errors_name_the_byte_and_field() {
    let e = DecodeError::Value {
        ty: 6,
        offset: 50,
        value: 241,
    };
    assert_eq!(
        e.to_string(),
        "write-tables field at payload offset 50 has bad value 0xf1"
    );
    let e = DecodeError::Crc {
        computed: 0xe654,
        received: 0xe655,
    };
    assert_eq!(
        e.to_string(),
        "CRC mismatch: frame says 0xe655, bytes give 0xe654"
    );
}

#[test]
fn a_receiver_and_a_frame_fit_a_small_firmware() {
    // PROTOCOL.md section 9: one receiver per port in RAM, one encoded frame to send from.
    assert_eq!(std::mem::size_of::<Receiver>(), 94);
    assert!(std::mem::size_of::<wire::Encoded>() <= MAX_WIRE + 1);
    assert_eq!((wire::MAX_RAW, MAX_COBS, MAX_WIRE), (89, 90, 92));
}

#[test]
fn a_reply_encoded_in_the_receivers_buffer_is_the_fixture() {
    let mut rx = Receiver::new();
    for (frame, _, on_wire) in fixtures() {
        let cobs = rx.encode_reply(&frame).to_vec();
        assert_eq!(cobs, &on_wire[1..on_wire.len() - 1], "{frame:?}");
        // The receiver is empty again and decodes the next frame.
        let mut got = None;
        for &b in &on_wire {
            if let Some(r) = rx.push(b) {
                got = Some(r);
            }
        }
        assert_eq!(got, Some(Ok(frame)));
    }
}
