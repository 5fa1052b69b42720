//! Where the bonds break (the paper's Fig 8 and the text under its Fig 7): near the hole,
//! as the hole grows by the detachment of the grains of its surface, or in the bulk of the
//! assembly, as the water hammer at the start of the flow breaks brittle assemblies.
//!
//! The hole is read off the grains themselves, column by column: the channel is cut into
//! vertical bins one mean diameter wide, and in each bin the hole is the tallest interval of
//! y that no grain touching the bin covers (the walls bound it), if it is at least one mean
//! diameter tall. A point is near the hole when it lies in its bin's hole or within
//! `margin` (2 d_mean in runs) of it; elsewhere, including bins where the hole has closed,
//! it is in the bulk.

use crate::dem::system::BondBreak;
use crate::dem::Grains;

/// The hole, bin by bin.
#[derive(Clone, Debug, PartialEq)]
pub struct HoleMap {
    /// Left edge of the first bin and the bin width, m.
    x0_m: f64,
    bin_m: f64,
    /// Per bin, the hole's [bottom, top] in m, or None where no interval is tall enough.
    holes: Vec<Option<[f64; 2]>>,
    /// How far from the hole a point still counts as near it, m.
    margin_m: f64,
}

impl HoleMap {
    /// The hole of `grains` in the channel `x_m` × `y_m` (m), bins of `bin_m`, holes at
    /// least `min_height_m` tall; points within `margin_m` of a hole are near it.
    pub fn new(
        grains: &Grains,
        x_m: [f64; 2],
        y_m: [f64; 2],
        bin_m: f64,
        min_height_m: f64,
        margin_m: f64,
    ) -> Self {
        let bins = (((x_m[1] - x_m[0]) / bin_m).ceil() as usize).max(1);
        let mut covered: Vec<Vec<[f64; 2]>> = vec![Vec::new(); bins];
        let bin_of = |x: f64| ((x - x_m[0]) / bin_m).floor().clamp(0.0, (bins - 1) as f64) as usize;
        for (p, &r) in grains.pos.iter().zip(&grains.radius) {
            if p[0] + r < x_m[0] || p[0] - r > x_m[1] {
                continue;
            }
            for b in bin_of(p[0] - r)..=bin_of(p[0] + r) {
                covered[b].push([p[1] - r, p[1] + r]);
            }
        }
        let holes = covered
            .into_iter()
            .map(|mut c| {
                c.sort_by(|a, b| a[0].total_cmp(&b[0]));
                let (mut best, mut top) = (None::<[f64; 2]>, y_m[0]);
                let mut consider = |lo: f64, hi: f64| {
                    if hi - lo >= min_height_m && best.is_none_or(|b| hi - lo > b[1] - b[0]) {
                        best = Some([lo, hi]);
                    }
                };
                for iv in &c {
                    if iv[0] > top {
                        consider(top, iv[0]);
                    }
                    top = top.max(iv[1]);
                }
                if y_m[1] > top {
                    consider(top, y_m[1]);
                }
                best
            })
            .collect();
        HoleMap {
            x0_m: x_m[0],
            bin_m,
            holes,
            margin_m,
        }
    }

    /// The hole's [bottom, top] in the bin of `x`, m.
    pub fn hole_at(&self, x: f64) -> Option<[f64; 2]> {
        let b = ((x - self.x0_m) / self.bin_m).floor();
        if b < 0.0 || b as usize >= self.holes.len() {
            return None;
        }
        self.holes[b as usize]
    }

    /// Whether point `p` (m) is in the hole or within the margin of it.
    pub fn near_hole(&self, p: [f64; 2]) -> bool {
        self.hole_at(p[0])
            .is_some_and(|h| p[1] >= h[0] - self.margin_m && p[1] <= h[1] + self.margin_m)
    }
}

/// Bonds broken so far, by region and kind, and when the bulk first failed.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BreakageTracker {
    /// Broken near the hole: [grain–grain, grain–wall].
    pub near_hole: [u64; 2],
    /// Broken in the bulk: [grain–grain, grain–wall].
    pub bulk: [u64; 2],
    /// Time of the first bond broken in the bulk, s.
    pub first_bulk_failure_s: Option<f64>,
}

/// A broken bond with its region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocatedBreak {
    pub bond: BondBreak,
    pub near_hole: bool,
}

impl BreakageTracker {
    /// Counts `breaks` by region against `hole`; returns them with their region.
    pub fn record(&mut self, breaks: &[BondBreak], hole: &HoleMap) -> Vec<LocatedBreak> {
        breaks
            .iter()
            .map(|b| {
                let near_hole = hole.near_hole(b.point);
                let counts = if near_hole {
                    &mut self.near_hole
                } else {
                    &mut self.bulk
                };
                counts[usize::from(b.wall)] += 1;
                if !near_hole && self.first_bulk_failure_s.is_none() {
                    self.first_bulk_failure_s = Some(b.time_s);
                }
                LocatedBreak {
                    bond: *b,
                    near_hole,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-built assembly: rows of touching 1 mm grains at the heights `ys`, from
    /// x = 0 to `x_end` (m), so the free intervals are known exactly.
    fn rows(ys: &[f64], x_end: f64) -> Grains {
        let mut g = Grains::default();
        for &y in ys {
            let mut x = 0.5e-3;
            while x < x_end {
                g.push([x, y], 0.5e-3, 2600.0, false);
                x += 1e-3;
            }
        }
        g
    }

    #[test]
    fn hole_map_finds_the_tallest_free_interval_per_bin() {
        // Rows at y = 0.5, 1.5 (lower) and 3.5 mm (upper), channel 0–4 mm: the free
        // interval is [2, 3] mm, 1 mm tall.
        let g = rows(&[0.5e-3, 1.5e-3, 3.5e-3], 6e-3);
        let map = HoleMap::new(&g, [0.0, 6e-3], [0.0, 4e-3], 1e-3, 0.9e-3, 1e-3);
        for x in [0.2e-3, 2.7e-3, 5.9e-3] {
            let h = map.hole_at(x).expect("a hole in every bin");
            assert!(
                (h[0] - 2e-3).abs() < 1e-12 && (h[1] - 3e-3).abs() < 1e-12,
                "{h:?}"
            );
        }
        // Near: inside the hole, and within the 1 mm margin; bulk beyond it.
        assert!(map.near_hole([3e-3, 2.5e-3]));
        assert!(map.near_hole([3e-3, 1.05e-3]));
        assert!(!map.near_hole([3e-3, 0.95e-3]));
        assert!(map.near_hole([3e-3, 3.95e-3]));
        // Outside the channel's bins: no hole.
        assert!(map.hole_at(-1e-3).is_none() && map.hole_at(7e-3).is_none());
    }

    #[test]
    fn closed_hole_and_short_gaps_are_bulk() {
        // Four full rows: no gap at all, nothing is near a hole.
        let g = rows(&[0.5e-3, 1.5e-3, 2.5e-3, 3.5e-3], 4e-3);
        let map = HoleMap::new(&g, [0.0, 4e-3], [0.0, 4e-3], 1e-3, 0.9e-3, 2e-3);
        assert!(map.hole_at(2e-3).is_none());
        assert!(!map.near_hole([2e-3, 2e-3]));
        // A 0.5 mm gap is shorter than the minimum height: no hole either.
        let g = rows(&[0.5e-3, 1.5e-3, 3.0e-3 + 0.5e-3], 4e-3);
        let map = HoleMap::new(&g, [0.0, 4e-3], [0.0, 4e-3], 1e-3, 1.5e-3, 2e-3);
        assert!(map.hole_at(2e-3).is_none());
    }

    #[test]
    fn breaks_are_counted_by_region_and_kind_with_the_first_bulk_time() {
        let g = rows(&[0.5e-3, 1.5e-3, 3.5e-3], 6e-3);
        let map = HoleMap::new(&g, [0.0, 6e-3], [0.0, 4e-3], 1e-3, 0.9e-3, 0.6e-3);
        let brk = |t: f64, y: f64, wall: bool| BondBreak {
            time_s: t,
            point: [2.5e-3, y],
            wall,
            ids: [0, 1],
        };
        let mut tracker = BreakageTracker::default();
        // Near the hole (its edge at 2 mm, margin 0.6 mm): grain–grain at 1.5 mm.
        // Bulk: grain–grain at 1.0 mm (t = 0.2 s) and grain–wall at 0 (t = 0.3 s); a
        // grain–wall bond on the top wall at 4 mm is within 1 mm of the hole's top (3 mm)
        // but beyond the 0.6 mm margin: bulk.
        let located = tracker.record(
            &[
                brk(0.1, 1.5e-3, false),
                brk(0.2, 1.0e-3, false),
                brk(0.3, 0.0, true),
                brk(0.4, 4.0e-3, true),
            ],
            &map,
        );
        assert_eq!(tracker.near_hole, [1, 0]);
        assert_eq!(tracker.bulk, [1, 2]);
        assert_eq!(tracker.first_bulk_failure_s, Some(0.2));
        let regions: Vec<bool> = located.iter().map(|l| l.near_hole).collect();
        assert_eq!(regions, [true, false, false, false]);
        // A later bulk failure does not move the first one.
        tracker.record(&[brk(0.5, 0.5e-3, false)], &map);
        assert_eq!(tracker.first_bulk_failure_s, Some(0.2));
        assert_eq!(tracker.bulk, [2, 2]);
    }
}
