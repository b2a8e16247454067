//! A static of an AVR image rendered from the chip's memory as Rust's `{:?}` renders the same
//! value on the host, from the image's DWARF (`avr-objdump --dwarf=info`): so that the host
//! build's `Robot`, printed with its derived `Debug`, and the chip's `ROBOT`, read from SRAM,
//! compare field for field, every field (the layouts of the two builds differ, the values must
//! not).
//!
//! What it renders: structs (named and tuple fields, in declaration order, which is DWARF's
//! order), Rust enums (C-like ones by their enumerators; those with data by their variant
//! part's discriminant, niche or tag), arrays, and the integer and `bool` base types, all
//! little-endian. Anything else (pointers, floats, unions) is an error: the robot's state holds
//! none.

use std::collections::HashMap;
use std::path::Path;

struct Die {
    tag: String,
    attrs: HashMap<String, String>,
    children: Vec<usize>,
}

/// The DIEs of one image.
pub struct Dwarf {
    dies: Vec<Die>,
    at: HashMap<u64, usize>,
}

fn number(v: &str) -> Option<i64> {
    let t = v.split_whitespace().next()?;
    match t.strip_prefix("0x") {
        Some(h) => i64::from_str_radix(h, 16).ok(),
        None => t.parse().ok(),
    }
}

impl Dwarf {
    /// Read the image's debugging information.
    pub fn of(elf: &Path) -> Result<Self, String> {
        let out = std::process::Command::new("avr-objdump")
            .arg("--dwarf=info")
            .arg(elf)
            .output()
            .map_err(|e| format!("avr-objdump: {e}"))?;
        if !out.status.success() {
            return Err(format!("avr-objdump failed on {}", elf.display()));
        }
        Ok(Self::parse(&String::from_utf8_lossy(&out.stdout)))
    }

    fn parse(text: &str) -> Self {
        let mut dies: Vec<Die> = Vec::new();
        let mut at = HashMap::new();
        // The DIE open at each depth.
        let mut open: Vec<usize> = Vec::new();
        for line in text.lines() {
            let l = line.trim_start();
            if let Some(rest) = l.strip_prefix('<')
                && let Some((depth, rest)) = rest.split_once("><")
                && let Some((off, rest)) = rest.split_once(">: Abbrev Number: ")
            {
                let (Ok(depth), Ok(off)) = (depth.parse::<usize>(), u64::from_str_radix(off, 16))
                else {
                    continue;
                };
                let Some(tag) = rest.split_once('(').and_then(|(_, t)| t.strip_suffix(')')) else {
                    // A null entry: the end of a DIE's children.
                    continue;
                };
                let i = dies.len();
                dies.push(Die {
                    tag: tag.to_string(),
                    attrs: HashMap::new(),
                    children: Vec::new(),
                });
                at.insert(off, i);
                open.truncate(depth);
                if let Some(&p) = open.last() {
                    dies[p].children.push(i);
                }
                open.push(i);
            } else if l.starts_with('<')
                && let Some((_, rest)) = l.split_once("DW_AT_")
                && let Some((key, value)) = rest.split_once(':')
                && let Some(d) = dies.last_mut()
            {
                let mut v = value.trim();
                // `(indirect string, offset: 0x…): name`
                if v.starts_with('(')
                    && let Some((_, s)) = v.split_once("): ")
                {
                    v = s;
                }
                d.attrs
                    .insert(format!("DW_AT_{}", key.trim()), v.to_string());
            }
        }
        Self { dies, at }
    }

    fn die(&self, i: usize) -> &Die {
        &self.dies[i]
    }

    fn attr(&self, i: usize, key: &str) -> Option<&str> {
        self.die(i).attrs.get(key).map(String::as_str)
    }

    fn num(&self, i: usize, key: &str) -> Option<i64> {
        self.attr(i, key).and_then(number)
    }

    /// The DIE a `DW_AT_type`-like reference (`<0x45c5>`) names.
    fn referenced(&self, i: usize, key: &str) -> Result<usize, String> {
        let r = self
            .attr(i, key)
            .and_then(|v| {
                v.trim_start_matches('<')
                    .trim_end_matches('>')
                    .strip_prefix("0x")
            })
            .and_then(|h| u64::from_str_radix(h, 16).ok())
            .ok_or_else(|| format!("DIE {} has no {key}", self.die(i).tag))?;
        self.at
            .get(&r)
            .copied()
            .ok_or_else(|| format!("no DIE at {r:#x}"))
    }

    /// The static named `name`: its data address and its type's DIE.
    pub fn variable(&self, name: &str) -> Result<(u16, usize), String> {
        let i = (0..self.dies.len())
            .find(|&i| {
                self.die(i).tag == "DW_TAG_variable"
                    && self.attr(i, "DW_AT_name") == Some(name)
                    && self.attr(i, "DW_AT_location").is_some()
            })
            .ok_or_else(|| format!("no static {name} in the DWARF"))?;
        let loc = self.attr(i, "DW_AT_location").unwrap_or_default();
        let addr = loc
            .split_once("DW_OP_addr: ")
            .and_then(|(_, h)| u64::from_str_radix(h.trim_end_matches(')').trim(), 16).ok())
            .ok_or_else(|| format!("{name}: location {loc}"))?;
        Ok(((addr & 0xFFFF) as u16, self.referenced(i, "DW_AT_type")?))
    }

    /// Bytes of a value of type `t`.
    pub fn size(&self, t: usize) -> Result<usize, String> {
        if let Some(n) = self.num(t, "DW_AT_byte_size") {
            return Ok(n as usize);
        }
        match self.die(t).tag.as_str() {
            "DW_TAG_array_type" => {
                let mut n = self.size(self.referenced(t, "DW_AT_type")?)?;
                for c in self.counts(t) {
                    n *= c;
                }
                Ok(n)
            }
            "DW_TAG_typedef" | "DW_TAG_const_type" | "DW_TAG_volatile_type" => {
                self.size(self.referenced(t, "DW_AT_type")?)
            }
            tag => Err(format!("no size for {tag}")),
        }
    }

    fn counts(&self, t: usize) -> Vec<usize> {
        self.die(t)
            .children
            .iter()
            .filter(|&&c| self.die(c).tag == "DW_TAG_subrange_type")
            .map(|&c| match self.num(c, "DW_AT_count") {
                Some(n) => n as usize,
                None => self
                    .num(c, "DW_AT_upper_bound")
                    .map_or(0, |u| u as usize + 1),
            })
            .collect()
    }

    fn unsigned(bytes: &[u8]) -> u64 {
        bytes.iter().rev().fold(0, |v, &b| (v << 8) | u64::from(b))
    }

    /// The value of type `t` in `mem` as `{:?}` renders it.
    pub fn render(&self, t: usize, mem: &[u8]) -> Result<String, String> {
        let mut s = String::new();
        self.render_into(t, mem, &mut s)?;
        Ok(s)
    }

    fn render_into(&self, t: usize, mem: &[u8], out: &mut String) -> Result<(), String> {
        let d = self.die(t);
        match d.tag.as_str() {
            "DW_TAG_typedef" | "DW_TAG_const_type" | "DW_TAG_volatile_type" => {
                self.render_into(self.referenced(t, "DW_AT_type")?, mem, out)
            }
            "DW_TAG_base_type" => {
                let n = self.size(t)?;
                let b = mem.get(..n).ok_or("out of the value")?;
                let v = Self::unsigned(b);
                let enc = self.num(t, "DW_AT_encoding").unwrap_or(0);
                match enc {
                    // DW_ATE_boolean
                    2 => out.push_str(if v != 0 { "true" } else { "false" }),
                    // DW_ATE_signed, DW_ATE_signed_char
                    5 | 6 => {
                        let shift = 64 - 8 * n as u32;
                        out.push_str(&(((v << shift) as i64) >> shift).to_string());
                    }
                    // DW_ATE_unsigned, DW_ATE_unsigned_char
                    7 | 8 => out.push_str(&v.to_string()),
                    e => return Err(format!("base type encoding {e}")),
                }
                Ok(())
            }
            "DW_TAG_enumeration_type" => {
                let n = self.size(t)?;
                let v = Self::unsigned(mem.get(..n).ok_or("out of the value")?);
                let name = d
                    .children
                    .iter()
                    .find(|&&c| self.num(c, "DW_AT_const_value").map(|x| x as u64) == Some(v))
                    .and_then(|&c| self.attr(c, "DW_AT_name"))
                    .ok_or_else(|| format!("no enumerator {v}"))?;
                out.push_str(name);
                Ok(())
            }
            "DW_TAG_array_type" => {
                let e = self.referenced(t, "DW_AT_type")?;
                let counts = self.counts(t);
                let es = self.size(e)?;
                self.render_array(e, es, &counts, mem, out)
            }
            "DW_TAG_structure_type" => self.render_struct(t, mem, out),
            tag => Err(format!("cannot render {tag}")),
        }
    }

    fn render_array(
        &self,
        e: usize,
        es: usize,
        counts: &[usize],
        mem: &[u8],
        out: &mut String,
    ) -> Result<(), String> {
        let Some((&n, inner)) = counts.split_first() else {
            return self.render_into(e, mem, out);
        };
        let stride = es * inner.iter().product::<usize>();
        out.push('[');
        for k in 0..n {
            if k > 0 {
                out.push_str(", ");
            }
            let m = mem.get(k * stride..).ok_or("out of the array")?;
            self.render_array(e, es, inner, m, out)?;
        }
        out.push(']');
        Ok(())
    }

    fn member_at(&self, m: usize) -> usize {
        self.num(m, "DW_AT_data_member_location").unwrap_or(0) as usize
    }

    fn render_struct(&self, t: usize, mem: &[u8], out: &mut String) -> Result<(), String> {
        let d = self.die(t);
        if let Some(&vp) = d
            .children
            .iter()
            .find(|&&c| self.die(c).tag == "DW_TAG_variant_part")
        {
            return self.render_variant(vp, mem, out);
        }
        let name = self.attr(t, "DW_AT_name").unwrap_or("?");
        let name = name.split('<').next().unwrap_or(name);
        let members: Vec<usize> = d
            .children
            .iter()
            .copied()
            .filter(|&c| {
                self.die(c).tag == "DW_TAG_member" && self.attr(c, "DW_AT_artificial").is_none()
            })
            .collect();
        out.push_str(name);
        if members.is_empty() {
            return Ok(());
        }
        let tuple = members.iter().all(|&m| {
            self.attr(m, "DW_AT_name")
                .is_some_and(|n| n.starts_with("__"))
        });
        out.push_str(if tuple { "(" } else { " { " });
        for (k, &m) in members.iter().enumerate() {
            if k > 0 {
                out.push_str(", ");
            }
            if !tuple {
                out.push_str(self.attr(m, "DW_AT_name").unwrap_or("?"));
                out.push_str(": ");
            }
            let v = mem.get(self.member_at(m)..).ok_or("out of the struct")?;
            self.render_into(self.referenced(m, "DW_AT_type")?, v, out)?;
        }
        out.push_str(if tuple { ")" } else { " }" });
        Ok(())
    }

    /// A Rust enum with data: the variant whose discriminant value the discriminant member
    /// holds (or the one with none, the niche's dataful variant).
    fn render_variant(&self, vp: usize, mem: &[u8], out: &mut String) -> Result<(), String> {
        let discr = self.referenced(vp, "DW_AT_discr")?;
        let dt = self.referenced(discr, "DW_AT_type")?;
        let n = self.size(dt)?;
        let at = self.member_at(discr);
        let v = Self::unsigned(mem.get(at..at + n).ok_or("out of the enum")?);
        let variants: Vec<usize> = self
            .die(vp)
            .children
            .iter()
            .copied()
            .filter(|&c| self.die(c).tag == "DW_TAG_variant")
            .collect();
        let chosen = variants
            .iter()
            .copied()
            .find(|&c| {
                self.num(c, "DW_AT_discr_value")
                    .is_some_and(|x| (x as u64) & mask(n) == v)
            })
            .or_else(|| {
                variants
                    .iter()
                    .copied()
                    .find(|&c| self.attr(c, "DW_AT_discr_value").is_none())
            })
            .ok_or_else(|| format!("no variant for discriminant {v}"))?;
        let m = self
            .die(chosen)
            .children
            .iter()
            .copied()
            .find(|&c| self.die(c).tag == "DW_TAG_member")
            .ok_or("a variant without its member")?;
        let inner = mem.get(self.member_at(m)..).ok_or("out of the enum")?;
        self.render_into(self.referenced(m, "DW_AT_type")?, inner, out)
    }
}

fn mask(n: usize) -> u64 {
    if n >= 8 { u64::MAX } else { (1 << (8 * n)) - 1 }
}
