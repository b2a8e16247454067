//! COBS (Consistent Overhead Byte Stuffing): the framing of `PROTOCOL.md` §2.
//!
//! Copying and in-place forms. The in-place ones let a firmware encode a reply straight into
//! the buffer it sends from and decode a request inside the buffer it received it in, so
//! neither direction needs a second frame-sized buffer on an 8-bit chip's small stack.

use super::DecodeError;

/// COBS-encode `src` into `dst`; the length written, or None if `dst` is too small.
///
/// The output contains no zero byte. It is at most `src.len() + 1 + src.len() / 254` bytes.
pub fn cobs_encode(src: &[u8], dst: &mut [u8]) -> Option<usize> {
    let mut code_at = 0_usize;
    let mut out = 1_usize;
    let mut code = 1_u8;
    for &b in src {
        if b == 0 {
            *dst.get_mut(code_at)? = code;
            code_at = out;
            out = out.checked_add(1)?;
            code = 1;
        } else {
            *dst.get_mut(out)? = b;
            out = out.checked_add(1)?;
            code = code.checked_add(1)?;
            if code == 0xFF {
                *dst.get_mut(code_at)? = code;
                code_at = out;
                out = out.checked_add(1)?;
                code = 1;
            }
        }
    }
    *dst.get_mut(code_at)? = code;
    Some(out)
}

/// COBS-decode `src` (no delimiters) into `dst`; the length written.
pub fn cobs_decode(src: &[u8], dst: &mut [u8]) -> Result<usize, DecodeError> {
    let cobs = |i: usize| DecodeError::Cobs {
        offset: u8::try_from(i).unwrap_or(u8::MAX),
    };
    let mut out = 0_usize;
    let mut bytes = src.iter().copied().enumerate();
    while let Some((at, code)) = bytes.next() {
        if code == 0 {
            return Err(cobs(at));
        }
        for _ in 1..code {
            let (i, b) = bytes.next().ok_or(cobs(src.len()))?;
            if b == 0 {
                return Err(cobs(i));
            }
            *dst.get_mut(out).ok_or(DecodeError::Oversized)? = b;
            out = out.saturating_add(1);
        }
        if code != 0xFF && bytes.len() > 0 {
            *dst.get_mut(out).ok_or(DecodeError::Oversized)? = 0;
            out = out.saturating_add(1);
        }
    }
    Ok(out)
}

/// COBS-encode in place: the data in `buf[1..=n]` becomes its encoding in `buf[..=n]`
/// (`n + 1` bytes, no zero among them); None if `buf` is shorter than `n + 1` or `n ≥ 254`.
///
/// Byte `j` of the data sits at `buf[1 + j]`, and while no block reaches 254 bytes (so for
/// `n < 254`) the encoder writes it exactly there, after reading it; code bytes go to
/// places already read. So nothing is overwritten before it is read.
pub fn cobs_encode_in_place(buf: &mut [u8], n: usize) -> Option<usize> {
    if n >= 254 || buf.len() <= n {
        return None;
    }
    let mut code_at = 0_usize;
    let mut code = 1_u8;
    for at in 1..=n {
        if *buf.get(at)? == 0 {
            *buf.get_mut(code_at)? = code;
            code_at = at;
            code = 1;
        } else {
            // The byte stays where it is; n < 254 keeps the code below 0xFF.
            code = code.checked_add(1)?;
        }
    }
    *buf.get_mut(code_at)? = code;
    n.checked_add(1)
}

/// COBS-decode `buf` (no delimiters) in place; the decoded length (the decoded bytes are
/// `buf[..len]`). The same checks and errors as [`cobs_decode`].
pub fn cobs_decode_in_place(buf: &mut [u8]) -> Result<usize, DecodeError> {
    let cobs = |i: usize| DecodeError::Cobs {
        offset: u8::try_from(i).unwrap_or(u8::MAX),
    };
    let len = buf.len();
    let (mut at, mut out) = (0_usize, 0_usize);
    // The write position never passes the read position: each code byte read yields at most
    // the one zero it stands for.
    while at < len {
        let code = *buf.get(at).ok_or(cobs(at))?;
        if code == 0 {
            return Err(cobs(at));
        }
        at = at.saturating_add(1);
        for _ in 1..code {
            let b = *buf.get(at).ok_or(cobs(len))?;
            if b == 0 {
                return Err(cobs(at));
            }
            *buf.get_mut(out).ok_or(DecodeError::Oversized)? = b;
            out = out.saturating_add(1);
            at = at.saturating_add(1);
        }
        if code != 0xFF && at < len {
            *buf.get_mut(out).ok_or(DecodeError::Oversized)? = 0;
            out = out.saturating_add(1);
        }
    }
    Ok(out)
}
