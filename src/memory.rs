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
//! in the run's peak. The Newton solve that a lone run starts alongside its march
//! (`march::Alongside`, on a thread of its own: its Jacobian and LU factors) is not in its
//! thread's peak either; an [`Account`] counts a run's threads together ([`joined`]: the
//! solve joins the account of the thread that started the run). The process's peak
//! (`VmHWM`, the run summary's) holds all of them.
//!
//! These counts include a 64 MiB scratch buffer per thread that faer's matrix products
//! allocate once (`private-gemm-x86`'s thread-local `MEM`, found with heaptrack on the
//! Fig. 9 case): most of its pages are never touched, so it is in a thread's heap peak
//! (about 67 MiB of the hard cases' ~70 MiB a thread) but not in the resident peak.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::{Cell, RefCell};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicIsize, Ordering};

/// The live heap bytes of the threads that have [`joined`] it, together, and their peak.
#[derive(Debug, Default)]
pub struct Account {
    live: AtomicIsize,
    peak: AtomicIsize,
}

impl Account {
    /// The most bytes its threads held at once, from 0 when it was made; `None` when
    /// [`Tracking`] is not the global allocator.
    pub fn peak(&self) -> Option<usize> {
        INSTALLED
            .load(Ordering::Relaxed)
            .then(|| self.peak.load(Ordering::Relaxed).max(0) as usize)
    }
}

/// The system allocator, counting per-thread live bytes.
pub struct Tracking;

static INSTALLED: AtomicBool = AtomicBool::new(false);

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
    /// The account this thread counts into too (null: none), valid while [`joined`] runs;
    /// and the same account for [`current`] to hand to threads the run starts.
    static ACCOUNT: Cell<*const Account> = const { Cell::new(std::ptr::null()) };
    static JOINED: RefCell<Option<Arc<Account>>> = const { RefCell::new(None) };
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
    let _ = ACCOUNT.try_with(|a| {
        let account = a.get();
        if !account.is_null() {
            // SAFETY: set only by `joined`, which holds the account alive and clears the
            // pointer before it returns (also when its closure unwinds)
            let account = unsafe { &*account };
            let now = account.live.fetch_add(delta, Ordering::Relaxed) + delta;
            account.peak.fetch_max(now, Ordering::Relaxed);
        }
    });
}

/// Run `f` with this thread's allocations counted in `account` as well (as those of the
/// other threads that joined it).
pub fn joined<R>(account: &Arc<Account>, f: impl FnOnce() -> R) -> R {
    /// Restores the thread's account, also when `f` panics.
    struct Restore(*const Account, Option<Arc<Account>>);
    impl Drop for Restore {
        fn drop(&mut self) {
            ACCOUNT.with(|a| a.set(self.0));
            let earlier = self.1.take();
            JOINED.with(|j| *j.borrow_mut() = earlier);
        }
    }
    let earlier = JOINED.with(|j| j.borrow_mut().replace(account.clone()));
    let _restore = Restore(ACCOUNT.with(|a| a.replace(Arc::as_ptr(account))), earlier);
    f()
}

/// The account this thread counts into, if any: for a thread that works for the same run.
pub fn current() -> Option<Arc<Account>> {
    JOINED.with(|j| j.borrow().clone())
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Two threads in one account: its peak is what they held at once, and each thread's
    /// own count is unchanged by it; a thread outside the account is not in it.
    #[test]
    fn an_account_counts_its_threads_together() {
        let account = Arc::new(Account::default());
        let both = std::sync::Barrier::new(2);
        std::thread::scope(|s| {
            for _ in 0..2 {
                s.spawn(|| {
                    joined(&account, || {
                        count(1000);
                        assert!(current().is_some());
                        both.wait();
                        count(-1000);
                    })
                });
            }
            s.spawn(|| {
                assert!(current().is_none());
                count(5000);
                count(-5000);
            });
        });
        assert_eq!(account.peak.load(Ordering::Relaxed), 2000);
        assert_eq!(account.live.load(Ordering::Relaxed), 0);
        assert!(current().is_none());
    }
}
