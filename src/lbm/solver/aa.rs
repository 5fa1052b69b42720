//! The AA-pattern kernel (Bailey et al. 2009): in-place stream and collide over spans of
//! nodes, even and odd steps.

use super::SharedPtr;
use crate::lbm::collide::{collide, Model, Variant};
use crate::lbm::lattice::OPP;
use crate::lbm::real::Real;

/// The AA kernel's view of the populations, shareable across threads.
pub(super) struct AaKernel<T> {
    pub(super) base: SharedPtr<T>,
    pub(super) n: usize,
    pub(super) offs: [isize; 9],
    pub(super) model: Model<T>,
    pub(super) variant: Variant,
}

// SAFETY: the kernel only reaches the populations through `AaKernel::spans`, whose callers
// guarantee disjoint access.
unsafe impl<T: Send + Sync> Sync for AaKernel<T> {}

impl<T: Real> AaKernel<T> {
    /// Runs the even (`even`) or odd step over `spans`.
    ///
    /// # Safety
    /// Slice t_i holds the incoming f_i of the span's nodes: slot i in place (even step) or
    /// slot ī shifted by −c_i (odd step); the kernel writes f*_i to t_ī. In either parity
    /// each fluid node reads and writes exactly the nine storage cells
    /// {incoming(x, i)} = {outgoing(x, i)}, and distinct nodes own distinct cells, so the
    /// nine slices of a span are disjoint from each other and from any other span's. The
    /// caller must not run this concurrently with anything else touching those cells. All
    /// offsets stay inside the haloed grid since spans hold interior nodes only.
    pub(super) unsafe fn spans(&self, spans: &[(u32, u32)], even: bool) {
        for &(start, len) in spans {
            let t: [&mut [T]; 9] = std::array::from_fn(|i| {
                let (slot, off) = if even {
                    (i, 0)
                } else {
                    (OPP[i], self.offs[OPP[i]])
                };
                let p = self.base.0.add(slot * self.n).offset(start as isize + off);
                std::slice::from_raw_parts_mut(p, len as usize)
            });
            let [t0, t1, t2, t3, t4, t5, t6, t7, t8] = t;
            let m = &self.model;
            match self.variant {
                Variant::Bgk => {
                    span_kernel::<T, false, false>(m, t0, t1, t2, t3, t4, t5, t6, t7, t8)
                }
                Variant::BgkForced => {
                    span_kernel::<T, false, true>(m, t0, t1, t2, t3, t4, t5, t6, t7, t8)
                }
                Variant::Trt => {
                    span_kernel::<T, true, false>(m, t0, t1, t2, t3, t4, t5, t6, t7, t8)
                }
                Variant::TrtForced => {
                    span_kernel::<T, true, true>(m, t0, t1, t2, t3, t4, t5, t6, t7, t8)
                }
            }
        }
    }
}

impl<T: Real> AaKernel<T> {
    /// The even step over `spans` in pieces of 512 B per array (64 f64 or 128 f32 nodes), each piece first prefetching the
    /// storage `ahead` nodes further on (the next row, for the wavefront of the fused step).
    ///
    /// # Safety
    /// As [`Self::spans`]; prefetches stay inside the population array.
    pub(super) unsafe fn spans_prefetching(&self, spans: &[(u32, u32)], ahead: usize) {
        let piece_len = (512 / std::mem::size_of::<T>()) as u32;
        let line = 64 / std::mem::size_of::<T>();
        for &(start, len) in spans {
            let mut done = 0;
            while done < len {
                let piece = piece_len.min(len - done);
                let first = start as usize + done as usize + ahead;
                for slot in 0..9 {
                    let base = self.base.0.add(slot * self.n);
                    let mut k = 0;
                    while k < piece as usize {
                        let idx = first + k;
                        if idx < self.n {
                            prefetch(base.add(idx));
                        }
                        k += line;
                    }
                }
                self.spans(&[(start + done, piece)], true);
                done += piece;
            }
        }
    }
}

#[inline(always)]
pub(super) fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is only a hint; it never faults or changes memory.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T1 }>(p as *const i8);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// The fast kernel over one span: t_i[x] is the incoming f_i of node x, f*_i goes to t_ī[x].
/// Nine separate `&mut` slices tell the compiler they do not alias, so it vectorises.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
pub(super) fn span_kernel<T: Real, const TRT: bool, const FORCED: bool>(
    m: &Model<T>,
    t0: &mut [T],
    t1: &mut [T],
    t2: &mut [T],
    t3: &mut [T],
    t4: &mut [T],
    t5: &mut [T],
    t6: &mut [T],
    t7: &mut [T],
    t8: &mut [T],
) {
    let n = t0.len();
    let (t1, t2, t3, t4) = (&mut t1[..n], &mut t2[..n], &mut t3[..n], &mut t4[..n]);
    let (t5, t6, t7, t8) = (&mut t5[..n], &mut t6[..n], &mut t7[..n], &mut t8[..n]);
    for x in 0..n {
        let g = [
            t0[x], t1[x], t2[x], t3[x], t4[x], t5[x], t6[x], t7[x], t8[x],
        ];
        let o = collide::<T, TRT, FORCED>(m, g);
        t0[x] = o[0];
        t3[x] = o[1];
        t4[x] = o[2];
        t1[x] = o[3];
        t2[x] = o[4];
        t7[x] = o[5];
        t8[x] = o[6];
        t5[x] = o[7];
        t6[x] = o[8];
    }
}
