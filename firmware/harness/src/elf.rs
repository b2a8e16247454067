//! Symbols and sizes of an AVR ELF, through the AVR binutils (`avr-nm`, `avr-size`).

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use anyhow::{Context, bail};

fn tool(name: &str, args: &[&str]) -> anyhow::Result<String> {
    let out = Command::new(name)
        .args(args)
        .output()
        .with_context(|| format!("cannot run {name} (install gcc-avr / binutils-avr)"))?;
    if !out.status.success() {
        bail!("{name} {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Refuse a file that is not a 32-bit little-endian ELF for the AVR (`e_machine` 83), with
/// a message naming it.
pub fn check_avr(elf: &Path) -> anyhow::Result<()> {
    use std::io::Read as _;
    let mut head = Vec::with_capacity(20);
    std::fs::File::open(elf)
        .and_then(|f| f.take(20).read_to_end(&mut head))
        .with_context(|| format!("cannot read {}", elf.display()))?;
    if head.len() < 20 || head[..4] != *b"\x7fELF" {
        bail!("{} is not an ELF file", elf.display());
    }
    let machine = u16::from_le_bytes([head[18], head[19]]);
    if head[4] != 1 || head[5] != 1 || machine != 83 {
        bail!(
            "{} is not an AVR image (ELF class {}, byte order {}, machine {machine}; an AVR image is 1, 1, 83)",
            elf.display(),
            head[4],
            head[5]
        );
    }
    Ok(())
}

/// Data-space addresses of the ELF's symbols (SRAM symbols have the 0x800000 offset
/// removed), by name.
pub fn symbols(elf: &Path) -> anyhow::Result<BTreeMap<String, (u32, u32)>> {
    let path = elf.to_string_lossy();
    let text = tool("avr-nm", &["-S", &path])?;
    let mut m = BTreeMap::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        if let [addr, size, _, name] = f[..] {
            let a = u32::from_str_radix(addr, 16)?;
            let s = u32::from_str_radix(size, 16)?;
            m.insert(name.to_string(), (a & 0xFFFF, s));
        } else if let [addr, _, name] = f[..] {
            let a = u32::from_str_radix(addr, 16)?;
            m.entry(name.to_string()).or_insert((a & 0xFFFF, 0));
        }
    }
    Ok(m)
}

/// A symbol's SRAM address.
pub fn address(syms: &BTreeMap<String, (u32, u32)>, name: &str) -> anyhow::Result<u16> {
    let (a, _) = syms
        .get(name)
        .with_context(|| format!("symbol {name} not in the ELF"))?;
    Ok(*a as u16)
}

/// Section sizes: (.text, .data, .bss).
pub fn sizes(elf: &Path) -> anyhow::Result<(u32, u32, u32)> {
    let text = tool("avr-size", &["-A", &elf.to_string_lossy()])?;
    let get = |sec: &str| -> u32 {
        text.lines()
            .find_map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                (f.first() == Some(&sec)).then(|| f.get(1).and_then(|s| s.parse().ok()))
            })
            .flatten()
            .unwrap_or(0)
    };
    Ok((get(".text"), get(".data"), get(".bss")))
}

/// The largest symbols (`avr-nm --size-sort`), largest first: (bytes, type, demangled name).
pub fn largest(elf: &Path, n: usize) -> anyhow::Result<Vec<(u32, String, String)>> {
    let text = tool("avr-nm", &["--size-sort", "-S", &elf.to_string_lossy()])?;
    let mut v: Vec<(u32, String, String)> = text
        .lines()
        .filter_map(|l| {
            let mut f = l.splitn(4, ' ');
            let (_, size, ty, name) = (f.next()?, f.next()?, f.next()?, f.next()?);
            Some((
                u32::from_str_radix(size, 16).ok()?,
                ty.to_string(),
                demangle(name),
            ))
        })
        .collect();
    v.sort_by_key(|e| std::cmp::Reverse(e.0));
    v.truncate(n);
    Ok(v)
}

/// A symbol's name as Rust writes it, without the crates' hashes.
pub fn demangle(name: &str) -> String {
    format!("{:#}", rustc_demangle::demangle(name))
}

/// The functions of the program (`avr-nm -n`): start address, demangled name, in address
/// order.
pub fn functions(elf: &Path) -> anyhow::Result<Vec<(u32, String)>> {
    let text = tool("avr-nm", &["-n", &elf.to_string_lossy()])?;
    Ok(text
        .lines()
        .filter_map(|l| {
            let mut f = l.splitn(3, ' ');
            let (addr, ty, name) = (f.next()?, f.next()?, f.next()?);
            matches!(ty, "t" | "T" | "W" | "w")
                .then(|| Some((u32::from_str_radix(addr, 16).ok()?, demangle(name))))
                .flatten()
        })
        .collect())
}

/// Cycles per function from per-word counts ([`crate::Sim::profile_counts`]), most first.
pub fn profile(funcs: &[(u32, String)], counts: &[u64]) -> Vec<(u64, String)> {
    let mut by: BTreeMap<&str, u64> = BTreeMap::new();
    for (w, &c) in counts.iter().enumerate().filter(|(_, c)| **c > 0) {
        let pc = w as u32 * 2;
        let i = funcs.partition_point(|(a, _)| *a <= pc);
        let name = i.checked_sub(1).map_or("?", |i| funcs[i].1.as_str());
        *by.entry(name).or_default() += c;
    }
    let mut v: Vec<(u64, String)> = by.into_iter().map(|(n, c)| (c, n.to_string())).collect();
    v.sort_by_key(|e| std::cmp::Reverse(e.0));
    v
}
