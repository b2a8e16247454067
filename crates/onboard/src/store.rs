//! The Q-tables in EEPROM: two alternating, versioned, CRC-checked records, so a reset (or a
//! power cut in the middle of a save) never loses the last complete save.
//!
//! Record layout (89 bytes; record A at address 0, record B at [`SLOT_B`]):
//!
//! | offset | bytes | field |
//! |---|---|---|
//! | 0 | 1 | magic `0x54` ('T') |
//! | 1 | 1 | record version, [`VERSION`] |
//! | 2 | 1 | sequence number: the record with the later one (mod 256) is the newer |
//! | 3 | 84 | the table image, as `PROTOCOL.md` §4 lays it out (avoid 16×3, follow 9×4) |
//! | 87 | 2 | CRC-16/IBM-3740 of bytes 0..87, big-endian (the link's CRC) |
//!
//! Loading takes the newer of the intact records (magic, version, CRC and every value ≤ 240).
//! With none intact the defaults are used and the hello-reply says why: both records erased
//! (all `0xFF`) is *blank*, anything else *corrupt*.
//!
//! Saving writes the older record's place, one byte per call, skipping bytes that already
//! hold the value (EEPROM wear), and the CRC of the bytes as written last: a save cut short
//! leaves that record with a bad CRC and the other, older one intact.

use teachbots_brain::Q_MAX;
use teachbots_link::wire::{CRC16_INIT, TABLE_IMAGE_LEN, TableImage, TableSource};

use crate::link::crc16_update;

/// The record's magic byte.
pub const MAGIC: u8 = 0x54;
/// The record layout's version.
pub const VERSION: u8 = 1;
/// Bytes of one record.
pub const RECORD_LEN: u16 = 3 + TABLE_IMAGE_LEN as u16 + 2;
/// Address of record B (record A is at 0).
pub const SLOT_B: u16 = 96;
/// EEPROM bytes the two records take.
pub const EEPROM_BYTES: u16 = SLOT_B + RECORD_LEN;

/// The board's EEPROM.
pub trait Eeprom {
    /// The byte at `addr`.
    fn read(&mut self, addr: u16) -> u8;
    /// Whether a write may start now (the previous one has finished).
    fn ready(&mut self) -> bool;
    /// Start writing `value` at `addr` (only when [`ready`](Self::ready)).
    fn write(&mut self, addr: u16, value: u8);
}

/// The byte at `i` of a table image, in wire order.
pub fn image_byte(img: &TableImage, i: usize) -> u8 {
    let (a, f) = (img.avoid.as_flattened(), img.follow.as_flattened());
    match i.checked_sub(a.len()) {
        None => a.get(i).copied().unwrap_or(0),
        Some(j) => f.get(j).copied().unwrap_or(0),
    }
}

fn set_image_byte(img: &mut TableImage, i: usize, v: u8) {
    let len = img.avoid.as_flattened().len();
    let slot = match i.checked_sub(len) {
        None => img.avoid.as_flattened_mut().get_mut(i),
        Some(j) => img.follow.as_flattened_mut().get_mut(j),
    };
    if let Some(s) = slot {
        *s = v;
    }
}

/// What a record's place holds.
pub enum Slot {
    /// An intact record, with its sequence number.
    Intact {
        /// The record's sequence number.
        seq: u8,
    },
    /// All `0xFF`.
    Erased,
    /// Anything else.
    Bad,
}

/// Bytes of a record before its CRC.
const BODY: u8 = RECORD_LEN as u8 - 2;

fn check(e: &mut impl Eeprom, base: u16) -> Slot {
    let mut crc = CRC16_INIT;
    let (mut erased, mut ok, mut seq) = (true, true, 0_u8);
    // One pass over the record's bytes, each checked for what its place must hold. The CRC
    // runs over the stored CRC too: the result is 0 exactly when the stored CRC is the
    // body's (this CRC has no final XOR).
    for i in 0..RECORD_LEN as u8 {
        let b = e.read(base.wrapping_add(u16::from(i)));
        erased &= b == 0xFF;
        crc = crc16_update(crc, b);
        match i {
            0 => ok &= b == MAGIC,
            1 => ok &= b == VERSION,
            2 => seq = b,
            BODY.. => {}
            _ => ok &= b <= Q_MAX,
        }
    }
    if erased {
        Slot::Erased
    } else if ok && crc == 0 {
        Slot::Intact { seq }
    } else {
        Slot::Bad
    }
}

/// The tables stored, if a record is intact, and what the robot reports about them; with
/// none intact, `defaults` and why. Also the sequence number of the record loaded (the next
/// save writes the other place with the next number).
pub fn load(
    e: &mut impl Eeprom,
    defaults: &TableImage,
) -> (TableImage, TableSource, Option<(u16, u8)>) {
    let mut img = *defaults;
    let (src, loaded) = find(e);
    if let Some((base, _)) = loaded {
        for i in 0..TABLE_IMAGE_LEN {
            set_image_byte(&mut img, i, stored_byte(e, base, i));
        }
    }
    (img, src, loaded)
}

/// Which record to load (its place and sequence number), if one is intact, and what the
/// robot reports about its tables: [`TableSource::Restored`], or why it keeps its defaults.
/// The tables themselves are read with [`stored_byte`], straight into where they go.
pub fn find(e: &mut impl Eeprom) -> (TableSource, Option<(u16, u8)>) {
    let a = check(e, 0);
    let b = check(e, SLOT_B);
    choose(a, b)
}

/// [`find`] from what the two places hold (record A's and record B's).
pub fn choose(a: Slot, b: Slot) -> (TableSource, Option<(u16, u8)>) {
    let newest = match (&a, &b) {
        (Slot::Intact { seq: x }, Slot::Intact { seq: y }) => {
            // The later of two sequence numbers, mod 256.
            if y.wrapping_sub(*x) as i8 > 0 {
                Some((SLOT_B, *y))
            } else {
                Some((0, *x))
            }
        }
        (Slot::Intact { seq }, _) => Some((0, *seq)),
        (_, Slot::Intact { seq }) => Some((SLOT_B, *seq)),
        _ => None,
    };
    match newest {
        Some(at) => (TableSource::Restored, Some(at)),
        None if matches!((a, b), (Slot::Erased, Slot::Erased)) => (TableSource::Blank, None),
        None => (TableSource::Corrupt, None),
    }
}

/// Read the record at `base` into `buf` (its first [`RECORD_LEN`] bytes, the layout's
/// offsets: the table image then starts at 3, where the link reads a frame's payload) and
/// judge it as [`find`] does. The robot program checks its records this way, in the link's
/// buffer at power-on, with the link's CRC and value check: no code of its own for them.
pub fn read_record(e: &mut impl Eeprom, base: u16, buf: &mut [u8]) -> Slot {
    let rec = buf.get_mut(..usize::from(RECORD_LEN)).unwrap_or(&mut []);
    for (i, b) in (0..RECORD_LEN).zip(rec.iter_mut()) {
        *b = e.read(base.wrapping_add(i));
    }
    judge(rec)
}

/// What a record's bytes hold, as [`find`] judges a place.
pub fn judge(rec: &[u8]) -> Slot {
    if rec.iter().all(|&b| b == 0xFF) {
        return Slot::Erased;
    }
    match rec {
        [MAGIC, VERSION, seq, rest @ ..]
            if rec.len() == usize::from(RECORD_LEN)
                && crate::link::first_above_q_max(rest.get(..TABLE_IMAGE_LEN).unwrap_or(rest))
                    .is_none()
                && crate::link::crc(rec) == 0 =>
        {
            Slot::Intact { seq: *seq }
        }
        _ => Slot::Bad,
    }
}

/// Byte `i` of the table image in the record at `base` (wire order).
pub fn stored_byte(e: &mut impl Eeprom, base: u16, i: usize) -> u8 {
    e.read(base.wrapping_add(3).wrapping_add(i as u16))
}

/// A save in progress: which place, which byte next, the CRC so far. (Flat fields rather
/// than an `Option` of a job: smaller code on an 8-bit chip.)
#[derive(Clone, Debug)]
pub struct Saver {
    /// The place of the last complete (or loaded) record, if any (`last_base` is 0 or
    /// [`SLOT_B`], which fits a byte); the next save goes to the other.
    has_last: bool,
    last_base: u8,
    last_seq: u8,
    /// A save is in progress.
    busy: bool,
    base: u8,
    seq: u8,
    /// The next byte of the record to write.
    next: u8,
    /// The CRC of the bytes written so far (final once the body is written).
    crc: u16,
}

const _: () = assert!(SLOT_B < 256 && RECORD_LEN < 256);

impl Saver {
    /// A saver that knows which record was loaded (None: none was intact).
    pub const fn new(loaded: Option<(u16, u8)>) -> Self {
        // All zero but what `loaded` says (the CRC is set when a save starts).
        let mut s = Self {
            has_last: false,
            last_base: 0,
            last_seq: 0,
            busy: false,
            base: 0,
            seq: 0,
            next: 0,
            crc: 0,
        };
        s.set_loaded(loaded);
        s
    }

    /// Note which record was loaded, on a saver that has neither saved nor loaded (as
    /// `Saver::new(None)`, all zero): at power-on, `Saver::new(loaded)`, writing only what
    /// `loaded` sets.
    pub const fn set_loaded(&mut self, loaded: Option<(u16, u8)>) {
        if let Some((base, seq)) = loaded {
            (self.has_last, self.last_base, self.last_seq) = (true, base as u8, seq);
        }
    }

    /// Start saving (a save already running starts over with the current tables).
    pub fn start(&mut self) {
        // Starting over keeps the same place: the other record stays intact meanwhile.
        if !self.busy {
            (self.base, self.seq) = match (self.has_last, self.last_base) {
                (true, 0) => (SLOT_B as u8, self.last_seq.wrapping_add(1)),
                (true, _) => (0, self.last_seq.wrapping_add(1)),
                (false, _) => (0, 0),
            };
        }
        self.busy = true;
        self.next = 0;
        self.crc = CRC16_INIT;
    }

    /// Whether a save is in progress.
    pub const fn busy(&self) -> bool {
        self.busy
    }

    /// Do the next piece of the save: skip the bytes that already hold their value and start
    /// at most one write. `tables` is read as it is now; the CRC covers the bytes as written,
    /// so a record is always self-consistent. True when the save is complete.
    pub fn work(&mut self, e: &mut impl Eeprom, tables: impl Fn(usize) -> u8) -> bool {
        if !self.busy {
            return false;
        }
        while self.next < RECORD_LEN as u8 {
            if !e.ready() {
                return false;
            }
            let i = self.next;
            let [hi, lo] = self.crc.to_be_bytes();
            let v = match i {
                0 => MAGIC,
                1 => VERSION,
                2 => self.seq,
                BODY => hi,
                _ if i > BODY => lo,
                _ => tables(usize::from(i.wrapping_sub(3))),
            };
            if i < BODY {
                self.crc = crc16_update(self.crc, v);
            }
            self.next = i.wrapping_add(1);
            let addr = u16::from(self.base).wrapping_add(u16::from(i));
            if e.read(addr) != v {
                e.write(addr, v);
                return false;
            }
        }
        (self.has_last, self.last_base, self.last_seq) = (true, self.base, self.seq);
        self.busy = false;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An EEPROM in memory that takes `busy` calls to finish each write.
    struct Mem {
        bytes: Vec<u8>,
        busy: u8,
        writes: usize,
    }

    impl Mem {
        fn erased() -> Self {
            Self {
                bytes: vec![0xFF; 512],
                busy: 0,
                writes: 0,
            }
        }
    }

    impl Eeprom for Mem {
        fn read(&mut self, addr: u16) -> u8 {
            self.bytes[usize::from(addr)]
        }
        fn ready(&mut self) -> bool {
            if self.busy > 0 {
                self.busy -= 1;
                false
            } else {
                true
            }
        }
        fn write(&mut self, addr: u16, value: u8) {
            assert!(self.ready(), "write while busy");
            self.bytes[usize::from(addr)] = value;
            self.busy = 2;
            self.writes += 1;
        }
    }

    fn image(k: u8) -> TableImage {
        let mut img = TableImage {
            avoid: [[0; 3]; 16],
            follow: [[0; 4]; 9],
        };
        for i in 0..TABLE_IMAGE_LEN {
            set_image_byte(
                &mut img,
                i,
                ((i as u8).wrapping_mul(7).wrapping_add(k)) % 241,
            );
        }
        img
    }

    fn save(e: &mut Mem, s: &mut Saver, img: &TableImage) {
        s.start();
        for _ in 0..10_000 {
            if s.work(e, |i| image_byte(img, i)) {
                return;
            }
        }
        panic!("save did not finish");
    }

    #[test]
    fn the_crc_runs_like_the_links() {
        let img = image(3);
        let mut e = Mem::erased();
        let mut s = Saver::new(None);
        save(&mut e, &mut s, &img);
        let body = &e.bytes[..usize::from(RECORD_LEN - 2)];
        let crc = teachbots_link::wire::crc16(body).to_be_bytes();
        assert_eq!(
            &e.bytes[usize::from(RECORD_LEN - 2)..usize::from(RECORD_LEN)],
            &crc
        );
    }

    #[test]
    fn blank_saved_restored_and_alternating() {
        let defaults = image(0);
        let mut e = Mem::erased();
        let (img, src, last) = load(&mut e, &defaults);
        assert_eq!((img, src, last), (defaults, TableSource::Blank, None));
        let mut s = Saver::new(last);
        for k in 1..6 {
            save(&mut e, &mut s, &image(k));
            let (img, src, _) = load(&mut e, &defaults);
            assert_eq!((img, src), (image(k), TableSource::Restored), "save {k}");
        }
        // Saves alternate between the two places.
        assert_eq!(e.bytes[2], 4);
        assert_eq!(e.bytes[usize::from(SLOT_B) + 2], 3);
        // Saving the same tables again rewrites only the header and CRC bytes.
        let before = e.writes;
        save(&mut e, &mut s, &image(5));
        save(&mut e, &mut s, &image(5));
        assert!(e.writes - before <= 6 + 84, "{}", e.writes - before);
    }

    #[test]
    fn a_save_cut_short_keeps_the_previous_record() {
        let defaults = image(0);
        let mut e = Mem::erased();
        let mut s = Saver::new(None);
        save(&mut e, &mut s, &image(1));
        s.start();
        for _ in 0..100 {
            s.work(&mut e, |i| image_byte(&image(2), i));
        }
        assert!(s.busy());
        // Power lost here: the half-written record fails its CRC, the first one loads.
        let (img, src, _) = load(&mut e, &defaults);
        assert_eq!((img, src), (image(1), TableSource::Restored));
    }

    #[test]
    fn damage_and_other_versions_fall_back_to_the_defaults() {
        let defaults = image(0);
        for (at, v) in [(0, 0x55), (1, 2), (10, 0xF1), (50, 0x00)] {
            let mut e = Mem::erased();
            let mut s = Saver::new(None);
            save(&mut e, &mut s, &image(1));
            e.bytes[at] = if e.bytes[at] == v { v ^ 1 } else { v };
            let (img, src, last) = load(&mut e, &defaults);
            assert_eq!(
                (img, src, last),
                (defaults, TableSource::Corrupt, None),
                "byte {at}"
            );
        }
    }
}
