//! IR: line of sight between robots, and each robot's IR frame (the carriers it hears).
//!
//! # IR
//! Every robot transmits omnidirectionally on its own carrier (its ID) the payload its brain
//! returned last. A receiver at `p` hears a transmitter at distance `L` with strength
//! `S = K/L² · (1 + noise·n)` (`K` from the brain's `LocatorCal`, so the brain's locator
//! `L² = K/S` inverts exactly this law), if the transmitter is within its aperture (half-angle
//! `ir.aperture_deg` around the receiver's facing) and the line of sight from the robot's
//! centre is not blocked by a wall, an obstacle or another robot. Receivers on the same
//! carrier add up (band-pass by carrier); a sum below `ir.floor` is 0 (not heard). A carrier
//! any receiver hears becomes one `IrChannel` with the payload of its strongest transmitter;
//! the 8 loudest are kept (ties to the lower carrier). Chasers carry the pair model (two
//! receivers at ±`half_sep` on the left–right axis facing forward, `strength = [left, right,
//! 0]`) or the tone model (three detectors on the rim facing `ir.tone_angles_deg`, each with the
//! half-angle `ir.tone_aperture_deg`, `[left, middle, right]`); targets carry
//! one omnidirectional receiver (`[S, 0, 0]`), enough to hear that they are captured.

use teachbots_brain::{IrChannel, IrFrame, Payload};

use crate::geom::{self, Vec2};
use crate::rng::Noise;
use crate::scenario::Kind;
use crate::world::Robot;
use crate::world::statics::Obstacle;

use super::{Keep, Scratch, SenseCtx};

impl SenseCtx<'_> {
    /// IR links from robot `i` to every higher-index robot within range with a clear line of
    /// sight (each pair is found once, from its lower index: sight is symmetric).
    #[cfg_attr(feature = "profile-stages", inline(never))]
    #[cfg_attr(not(feature = "profile-stages"), inline(always))]
    pub(super) fn links(
        &self,
        i: usize,
        pos: Vec2,
        range2: f64,
        sc: &mut Scratch,
        links: &mut Vec<u32>,
    ) {
        links.clear();
        let p = self.p;
        let rad2 = p.radius * p.radius;
        // Obstacles that can cut a segment from here of length ≤ range, listed on first need.
        let many = self.obstacles.len() > 16;
        let mut listed = false;
        let near = sc.near.as_slice();
        for &(j, w, l2) in near {
            // Candidates: higher index, within IR range.
            if !(j as usize > i && l2 <= range2) {
                continue;
            }
            // Other robots: a blocker's centre projects inside the segment, within r of it
            // (|v|²·l² − t² < r²·l², the squared distance from the line times l²). The
            // transmitter's own entry never passes (its t is `w·w`, which is `l2`, not less),
            // so no index test is needed. Every robot is tested, with no early exit: a branch
            // per robot, taken at random (a blocker is rare, and anywhere in the list), cost
            // more at 1 000 robots than the tests an exit saved (−14 % CPU time there).
            let rl2 = rad2 * l2;
            let mut by_robot = false;
            for &(_, v, v2) in near {
                let t = v.dot(w);
                // `&`, not `&&`: no branch per condition (they are cheap and unpredictable).
                by_robot |= (t > 0.0) & (t < l2) & (v2 * l2 - t * t < rl2);
            }
            if by_robot {
                continue;
            }
            let q = self.pos[j as usize];
            let bbox = (
                Vec2::new(pos.x.min(q.x), pos.y.min(q.y)),
                Vec2::new(pos.x.max(q.x), pos.y.max(q.y)),
            );
            let blocked = if many {
                if !listed {
                    self.obstacles_near(pos, &mut sc.obst);
                    listed = true;
                }
                sc.obst
                    .as_slice()
                    .iter()
                    .any(|&k| self.group_blocks(&self.obstacles[k as usize], pos, q, bbox))
            } else {
                self.obstacles
                    .iter()
                    .any(|o| self.group_blocks(o, pos, q, bbox))
            };
            if !blocked {
                links.push(j);
            }
        }
    }

    /// The obstacles whose bounding circle comes within IR range of `pos`: the only ones that
    /// can cut a line of sight from there (its closest point to the circle's centre is within
    /// `r` of it and within `range` of `pos`).
    fn obstacles_near(&self, pos: Vec2, out: &mut Keep<u32>) {
        let range = self.p.ir_range;
        // The cell's list holds every obstacle within IR range of a point of the cell; the
        // exact test picks the same ones as a scan of all obstacles would.
        let (cx, cy) = self.obst_near.coords(pos);
        let cell = self.obst_near.cell(cx, cy);
        let mut out = out.fill(cell.len());
        for &k in cell {
            let o = &self.obstacles[k as usize];
            let lim = range + o.r;
            out.offer(k, (o.c - pos).len_sq() < lim * lim);
        }
    }

    /// Whether an obstacle group cuts the segment `p → q` (its bounding circle first). The
    /// arena walls are never tested: the arena is convex and robots are inside it.
    fn group_blocks(&self, o: &Obstacle, p: Vec2, q: Vec2, bbox: (Vec2, Vec2)) -> bool {
        // A circle clear of the segment's bounding box by more than rounding cannot meet it.
        let (lo, hi) = bbox;
        if (o.hi.x < lo.x) | (o.lo.x > hi.x) | (o.hi.y < lo.y) | (o.lo.y > hi.y) {
            return false;
        }
        geom::segment_hits_circle(p, q, o.c, o.r)
            && self.statics[o.first as usize..o.end as usize]
                .iter()
                .any(|s| s.blocks(p, q))
    }

    /// Sum what `N` receivers (position, facing and aperture cosine; no facing:
    /// omnidirectional) hear of the transmitters `links`, per carrier (IDs are 4 bits), into
    /// `acc`; returns which carriers were heard (bit per carrier).
    #[inline(always)]
    fn hear<const N: usize>(
        &self,
        links: [&[u32]; 2],
        rx: [(Vec2, Option<(Vec2, f64)>); N],
        noise: &mut Noise,
        acc: &mut [IrAcc; 16],
    ) -> u16 {
        let p = self.p;
        let mut seen: u16 = 0;
        for part in links {
            for &j in part {
                let (tx_pos, (tx_id, tx_payload)) = (self.pos[j as usize], self.tx[j as usize]);
                if tx_id as usize >= 16 {
                    continue;
                }
                let mut s = [0.0f64; 3];
                for (slot, &(rp, facing)) in s.iter_mut().zip(&rx) {
                    let v = tx_pos - rp;
                    let d2 = v.len_sq().max(1e-6);
                    if let Some((f, cos_ap)) = facing {
                        // Within the aperture: dot(v, f) ≥ cos(ap)·|v|, compared squared.
                        let dot = v.dot(f);
                        let c2 = cos_ap * cos_ap * d2;
                        let inside = if cos_ap >= 0.0 {
                            dot >= 0.0 && dot * dot >= c2
                        } else {
                            dot >= 0.0 || dot * dot <= c2
                        };
                        if !inside {
                            continue;
                        }
                    }
                    let n = if p.ir_noise > 0.0 {
                        1.0 + p.ir_noise * noise.normal()
                    } else {
                        1.0
                    };
                    *slot = (p.ir_k / d2 * n).max(0.0);
                }
                let best = s.iter().copied().fold(0.0, f64::max);
                let bit = 1u16 << tx_id;
                let e = &mut acc[usize::from(tx_id)];
                if seen & bit == 0 {
                    seen |= bit;
                    *e = IrAcc {
                        s: [0.0; 3],
                        best: -1.0,
                        payload: tx_payload,
                    };
                }
                for (acc_k, s_k) in e.s.iter_mut().zip(s) {
                    *acc_k += s_k;
                }
                if best > e.best {
                    e.best = best;
                    e.payload = tx_payload;
                }
            }
        }
        seen
    }

    /// Robot `i`'s IR frame, written into its readings.
    #[cfg_attr(feature = "profile-stages", inline(never))]
    #[cfg_attr(not(feature = "profile-stages"), inline(always))]
    pub(super) fn ir_frame(&self, i: usize, r: &mut Robot, noise: &mut Noise, sc: &mut Scratch) {
        let (pos, dir, kind) = (r.pos, r.dir, r.kind);
        let p = self.p;
        // Receivers: (position, facing) in the world; facing None = omnidirectional. Each
        // model gets its own copy of the link loop, unrolled over its receivers.
        let left = dir.perp();
        let f = &self.found[i];
        let links = [&f.lower[..], &f.links[..]];
        let acc = &mut sc.ir_acc;
        let mut seen = match (kind, p.tones) {
            (Kind::Target, _) => self.hear(links, [(pos, None)], noise, acc),
            (Kind::Chaser, None) => {
                let f = Some((dir, p.ir_cos_ap));
                let rx = [(pos + left * p.half_sep, f), (pos - left * p.half_sep, f)];
                self.hear(links, rx, noise, acc)
            }
            (Kind::Chaser, Some(t)) => {
                let rx = t.map(|f| {
                    let facing = f.rotate(dir);
                    (pos + facing * p.tone_radius, Some((facing, p.tone_cos_ap)))
                });
                self.hear(links, rx, noise, acc)
            }
        };
        // Loudest first, ties to the lower carrier: a total order, so the result is the same
        // whatever order the links came in. Kept sorted by insertion (a robot hears few
        // carriers), visited in carrier order.
        let heard = &mut sc.ir_heard;
        let mut nh = 0;
        while seen != 0 {
            let carrier = seen.trailing_zeros() as u8;
            seen &= seen - 1;
            let a = &acc[usize::from(carrier)];
            let q = a.s.map(|v| {
                if v >= p.ir_floor {
                    v.min(u32::MAX as f64) as u32
                } else {
                    0
                }
            });
            if q == [0; 3] {
                continue;
            }
            let strength = if kind == Kind::Target {
                [q[0], 0, 0]
            } else {
                q
            };
            let loud: u64 = strength.iter().map(|&v| u64::from(v)).sum();
            // Carriers come in ascending order: an equally loud one already listed is lower.
            let mut k = nh;
            while k > 0 && heard[k - 1].0 < loud {
                heard[k] = heard[k - 1];
                k -= 1;
            }
            heard[k] = Heard(
                loud,
                IrChannel {
                    carrier,
                    strength,
                    payload: Some(a.payload),
                },
            );
            nh += 1;
        }
        // Filled in place (a fresh frame, as if built anew).
        let frame = &mut r.raw.ir;
        *frame = IrFrame::new();
        for Heard(_, ch) in &heard[..nh] {
            if frame.push(*ch).is_err() {
                break;
            }
        }
    }
}

/// One carrier's sums while a robot's IR frame is built.
#[derive(Clone, Copy, Debug)]
pub(crate) struct IrAcc {
    s: [f64; 3],
    best: f64,
    payload: Payload,
}

impl Default for IrAcc {
    fn default() -> Self {
        Self {
            s: [0.0; 3],
            best: -1.0,
            payload: Payload::plain(0),
        }
    }
}

/// A carrier heard while a robot's IR frame is built: its loudness (sum of strengths), its
/// channel.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Heard(u64, IrChannel);

impl Default for Heard {
    fn default() -> Self {
        Self(
            0,
            IrChannel {
                carrier: 0,
                strength: [0; 3],
                payload: None,
            },
        )
    }
}
