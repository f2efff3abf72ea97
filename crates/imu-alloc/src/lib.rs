//! # imu-alloc
//!
//! The system allocator, with every block of [`LARGE_BLOCK_BYTES`] or more advised to the
//! kernel as a candidate for transparent huge pages. On Linux with transparent huge pages in
//! `madvise` mode (a common default), memory a program touches for the first time is mapped
//! and zeroed by the kernel a 4 KiB page at a time, a fault each; a long recording's columns,
//! its wavelet coefficients or a fit's corrections are tens to hundreds of MiB, and on a
//! virtual machine those faults can cost more than the arithmetic done on the memory. Advised
//! blocks are mapped 2 MiB at a time. numpy advises its arrays of 4 MiB or more in the same
//! way, so a program holding its samples in numpy gets this already.
//!
//! Allocation, reallocation and freeing are the system allocator's own ([`std::alloc::System`]);
//! after a large block is allocated or grown, every page it touches is advised with
//! `madvise(MADV_HUGEPAGE)`. The advice is a hint: where the kernel has no transparent huge
//! pages, or has none free, the call fails or does nothing, and the block is used as it
//! was. Small blocks are not touched (their pages are shared with other blocks, and a
//! system call each would cost more than it saves). Off Linux the allocator is the system
//! allocator unchanged.
//!
//! A library cannot choose the allocator of the program it is part of: a program opts in.
//! Its user can still opt out: with the environment variable [`OPT_OUT_VARIABLE`]
//! (`IMU_CALIB_HUGE_PAGES`) set to `0` when the first large block is allocated, no block is
//! advised (as `NUMPY_MADVISE_HUGEPAGE=0` does for numpy).
//!
//! ```
//! #[global_allocator]
//! static ALLOCATOR: imu_alloc::HugePageAlloc = imu_alloc::HugePageAlloc;
//!
//! let samples = vec![0.0_f64; 1 << 20]; // 8 MiB: its pages are advised
//! assert!(samples.iter().all(|v| *v == 0.0));
//! ```

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks of this many bytes or more are advised as transparent huge pages (4 MiB, numpy's
/// threshold: twice a huge page, so that at least one whole huge page lies inside).
pub const LARGE_BLOCK_BYTES: usize = 4 << 20;

/// The environment variable that, set to `0`, turns the advice off for the process (read
/// once, when the first large block is allocated).
pub const OPT_OUT_VARIABLE: &str = "IMU_CALIB_HUGE_PAGES";

/// The system allocator, with blocks of [`LARGE_BLOCK_BYTES`] or more advised to the kernel as
/// transparent huge pages (see the crate's documentation).
#[derive(Debug, Default, Clone, Copy)]
pub struct HugePageAlloc;

// SAFETY: every method forwards its arguments unchanged to `System`, which upholds
// `GlobalAlloc`'s contract, and returns what `System` returned; `advise` only hints the
// kernel about the pages of the block `System` just returned, never reading, writing or
// unmapping them.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for HugePageAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's `layout` is forwarded as `GlobalAlloc::alloc` requires.
        let block = unsafe { System.alloc(layout) };
        advise(block, layout.size());
        block
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as `alloc`.
        let block = unsafe { System.alloc_zeroed(layout) };
        advise(block, layout.size());
        block
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator, that is from `System`, with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: `ptr` came from `System` with `layout`; the caller vouches for `new_size`.
        let block = unsafe { System.realloc(ptr, layout, new_size) };
        advise(block, new_size);
        block
    }
}

/// Advises every page `[block, block + len)` touches as transparent huge pages, if the block
/// is large; a null block (a failed allocation) is left alone.
///
/// Every page the block touches, not only the whole pages inside it: a block the system
/// allocator mapped on its own starts a few bytes into its mapping, and advice for only a
/// part of a mapping splits it in two, which makes the allocator's reallocation of the block
/// (`mremap`, which moves one mapping without copying) fail and copy instead. The pages
/// rounded out to belong to the block's own mapping, or in the allocator's heap to
/// neighbouring blocks, whose contents advice never changes.
#[cfg(target_os = "linux")]
fn advise(block: *mut u8, len: usize) {
    if block.is_null() || len < LARGE_BLOCK_BYTES || !advice_wanted() {
        return;
    }
    let page = page_bytes();
    let start = block as usize / page * page;
    let end = (block as usize + len).next_multiple_of(page);
    // SAFETY: `[start, end)` is the pages of the block the system allocator just returned,
    // which are mapped; MADV_HUGEPAGE changes how the kernel backs pages, never their
    // contents. Its result is a hint's: ignored.
    #[allow(unsafe_code)]
    unsafe {
        libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
    }
}

/// Whether the process wants the advice: unless [`OPT_OUT_VARIABLE`] is `0` (read once).
/// Reading the variable allocates only small blocks, which never come back here.
#[cfg(target_os = "linux")]
fn advice_wanted() -> bool {
    use std::sync::atomic::{AtomicU8, Ordering};
    const UNREAD: u8 = 0;
    const WANTED: u8 = 1;
    const REFUSED: u8 = 2;
    static STATE: AtomicU8 = AtomicU8::new(UNREAD);
    match STATE.load(Ordering::Relaxed) {
        UNREAD => {
            let refused = std::env::var_os(OPT_OUT_VARIABLE).is_some_and(|v| v == "0");
            STATE.store(if refused { REFUSED } else { WANTED }, Ordering::Relaxed);
            !refused
        }
        state => state == WANTED,
    }
}

/// Off Linux: nothing to advise.
#[cfg(not(target_os = "linux"))]
fn advise(_block: *mut u8, _len: usize) {}

/// The system's page size in bytes (asked once).
#[cfg(target_os = "linux")]
fn page_bytes() -> usize {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static PAGE: AtomicUsize = AtomicUsize::new(0);
    match PAGE.load(Ordering::Relaxed) {
        0 => {
            // SAFETY: sysconf reads a system constant; it touches no memory of ours.
            #[allow(unsafe_code)]
            let asked = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
            let page = usize::try_from(asked)
                .ok()
                .filter(|p| p.is_power_of_two())
                .unwrap_or(4096);
            PAGE.store(page, Ordering::Relaxed);
            page
        }
        page => page,
    }
}
