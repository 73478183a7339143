//! The process allocator: the system allocator, with large blocks advised
//! onto transparent huge pages.
//!
//! Building a BVH over a million triangles allocates a few hundred
//! megabytes of fresh buffers (PLOC, obvhs' reinsertion, the collapse,
//! the reorders) and touches each page once. With 4 KiB pages, a profile
//! put the page faults and their zeroing at about a fifth of PLOC's time.
//! Advising the large blocks onto 2 MiB pages (`MADV_HUGEPAGE`), as
//! Embree's `os_malloc` does for its build memory, made the 940k-triangle
//! build 1.24x faster on one thread and 1.46x on two (README, "Ray
//! throughput against Embree 4").
//!
//! The advice changes no byte a program sees: a block is allocated,
//! zeroed and freed by the system allocator exactly as before, and only
//! how the kernel backs its pages changes. It is advice: where the kernel
//! has no transparent huge pages, or they are off (`never`), the call
//! fails and is ignored. On systems other than Linux nothing is advised.
//!
//! The library does not install it; the `wavetrace` binary and the
//! benchmarks do, with
//!
//! ```no_run
//! #[global_allocator]
//! static ALLOC: wavetrace::alloc::HugePageAlloc = wavetrace::alloc::HugePageAlloc;
//! ```

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks from this size up are advised: every block this large covers at
/// least one whole 2 MiB-aligned page, whatever its address.
pub const HUGE_PAGE_MIN: usize = 4 << 20;

/// The system allocator, advising blocks of [`HUGE_PAGE_MIN`] bytes and
/// more onto transparent huge pages.
pub struct HugePageAlloc;

// SAFETY: every block comes from `System` with the caller's layout and is
// returned to it with the same layout; `advise` only passes the kernel a
// range of whole pages inside a live block, and changes none of its bytes.
unsafe impl GlobalAlloc for HugePageAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc`, passed on unchanged.
        let block = unsafe { System.alloc(layout) };
        advise(block, layout.size());
        block
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as for `alloc`.
        let block = unsafe { System.alloc_zeroed(layout) };
        advise(block, layout.size());
        block
    }

    unsafe fn dealloc(&self, block: *mut u8, layout: Layout) {
        // SAFETY: `block` came from `System` with `layout` (above).
        unsafe { System.dealloc(block, layout) }
    }

    unsafe fn realloc(&self, block: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract for `realloc`, passed on unchanged.
        let moved = unsafe { System.realloc(block, layout, new_size) };
        advise(moved, new_size);
        moved
    }
}

/// Advises the whole pages of a `size`-byte block at `block` onto huge
/// pages, if the block is large enough. Returns whether the kernel took the
/// advice (false for a small or null block, and where huge pages are off).
pub fn advise(block: *mut u8, size: usize) -> bool {
    if block.is_null() || size < HUGE_PAGE_MIN {
        return false;
    }
    advise_pages(block as usize, size)
}

#[cfg(target_os = "linux")]
fn advise_pages(start: usize, size: usize) -> bool {
    // Only whole pages inside the block: its first and last may share a
    // page with other blocks, which keep their advice as it was.
    const PAGE: usize = 4096;
    let first = start.next_multiple_of(PAGE);
    let end = (start + size) & !(PAGE - 1);
    if end <= first {
        return false;
    }
    // SAFETY: [first, end) lies inside one live block of this process, and
    // MADV_HUGEPAGE changes how its pages are backed, never their contents.
    unsafe { libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE) == 0 }
}

#[cfg(not(target_os = "linux"))]
fn advise_pages(_start: usize, _size: usize) -> bool {
    false
}
