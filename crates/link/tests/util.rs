//! Helpers shared by the test modules.

use teachbots_link::wire::TableImage;

/// Bytes from a hex dump such as `"00 07 01"` (whitespace ignored).
pub fn hex(s: &str) -> Vec<u8> {
    let digits: Vec<char> = s.chars().filter(|c| !c.is_whitespace()).collect();
    assert!(digits.len() % 2 == 0, "odd hex dump: {s}");
    digits
        .chunks(2)
        .map(|p| u8::from_str_radix(&p.iter().collect::<String>(), 16).unwrap())
        .collect()
}

/// The fixture image: avoid = 0, 1, …, 47; follow = 240, 239, …, 205.
pub fn pattern_image() -> TableImage {
    let mut i = TableImage {
        avoid: [[0; 3]; 16],
        follow: [[0; 4]; 9],
    };
    for (n, v) in i.avoid.iter_mut().flatten().enumerate() {
        *v = n as u8;
    }
    for (n, v) in i.follow.iter_mut().flatten().enumerate() {
        *v = 240 - n as u8;
    }
    i
}
