//! Peak heap memory per thread, for reporting what each run of a study costs when several
//! run at once in one process (`vibrobed convergence --jobs N`).
//!
//! [`Tracking`] wraps the system allocator and keeps, per thread, the bytes it has live and
//! their peak since [`reset_peak`]. The binary installs it as the global allocator; a
//! library user who does not gets `None` from [`peak_since_reset`]. A run's integration
//! is single-threaded, so its thread's peak is the run's peak heap. Its output writer runs
//! on a thread of its own: a state handed to it leaves the run's count
//! ([`hand_over`]) and enters the writer's ([`take_over`]), which frees it; what the writer
//! allocates for itself (a snapshot's fields, a few grid-sized arrays at a time) is not
//! in the run's peak, nor is the Newton solve that a lone run starts alongside its march
//! (`march::Alongside`, on a thread of its own: its Jacobian and LU factors). The process's
//! peak (`VmHWM`, the run summary's) holds both.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};

/// The system allocator, counting per-thread live bytes.
pub struct Tracking;

static INSTALLED: AtomicBool = AtomicBool::new(false);

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

#[inline]
fn count(delta: isize) {
    // try_with: nothing is counted while the thread's locals are being torn down
    let _ = LIVE.try_with(|live| {
        let now = live.get() + delta;
        live.set(now);
        let _ = PEAK.try_with(|peak| {
            if now > peak.get() {
                peak.set(now);
            }
        });
    });
}

// SAFETY: every call is forwarded unchanged to the system allocator; the counting touches
// only const-initialized thread-locals, which do not allocate.
unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            count(layout.size() as isize);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            count(layout.size() as isize);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        count(-(layout.size() as isize));
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            count(new_size as isize - layout.size() as isize);
        }
        p
    }
}

/// `bytes` this thread allocated now belong to another thread, which will free them: take
/// them off this thread's live count.
pub fn hand_over(bytes: usize) {
    count(-(bytes as isize));
}

/// `bytes` another thread allocated and [`hand_over`]ed now belong to this one.
pub fn take_over(bytes: usize) {
    count(bytes as isize);
}

impl Tracking {
    /// Mark the allocator as installed (call once from `main`).
    pub fn installed(&self) {
        INSTALLED.store(true, Ordering::Relaxed);
    }
}

/// Start measuring this thread's peak from its current live bytes.
pub fn reset_peak() {
    let live = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(live));
}

/// Peak heap bytes this thread held above what it held at [`reset_peak`]; `None` when
/// [`Tracking`] is not the global allocator.
pub fn peak_since_reset(start_live: isize) -> Option<usize> {
    INSTALLED
        .load(Ordering::Relaxed)
        .then(|| (PEAK.with(Cell::get) - start_live).max(0) as usize)
}

/// This thread's live heap bytes now (pair with [`peak_since_reset`]).
pub fn live() -> isize {
    LIVE.with(Cell::get)
}
