//! The process allocator: the system allocator for small blocks; large
//! ones mapped on transparent huge pages and, once freed, kept for reuse.
//!
//! Building a BVH over a million triangles allocates a few hundred
//! megabytes of fresh buffers (PLOC, obvhs' reinsertion, the collapse,
//! the reorders) and touches each page once. Two costs come with that:
//!
//! - **Page faults.** With 4 KiB pages, a profile put the page faults and
//!   their zeroing at about a fifth of PLOC's time. Advising the large
//!   blocks onto 2 MiB pages (`MADV_HUGEPAGE`), as Embree's `os_malloc`
//!   does for its build memory, made the 940k-triangle build 1.24x faster
//!   on one thread and 1.46x on two (`docs/performance.md`, "Ray
//!   throughput against Embree 4").
//! - **Zeroing.** Even on huge pages, the kernel zeroes every page a
//!   process touches for the first time: `clear_page_erms` was a tenth of
//!   the samples of a two-thread build. The system allocator hands blocks
//!   of 32 MiB and more back to the kernel as soon as they are freed, so
//!   the next phase of a build, or the next build, faulted and zeroed its
//!   buffers again. Here a freed large block is kept mapped (up to
//!   [`CACHE_MAX`] bytes in all) and handed out again for a request of up
//!   to its size and at least half of it. A build of the 940k-triangle
//!   mesh maps 238 MB fresh and reuses 218 MB that its own earlier phases
//!   freed; a second build in the process maps nothing.
//!
//! Neither changes a byte a program sees: `alloc_zeroed` zeroes a reused
//! block itself, and a block keeps its contents through `realloc` as the
//! system allocator's do. The advice is advice: where the kernel has no
//! transparent huge pages, or they are off (`never`), it is refused and
//! ignored. Large blocks are mapped with `mmap` on Linux only; elsewhere
//! every block comes from the system allocator, unadvised.
//!
//! The library does not install it; the `wavetrace` binary and the
//! benchmarks do, with
//!
//! ```no_run
//! #[global_allocator]
//! static ALLOC: wavetrace::alloc::HugePageAlloc = wavetrace::alloc::HugePageAlloc;
//! ```

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks from this size up are large: mapped on their own (on Linux) and
/// advised. Every block this large covers at least one whole 2 MiB-aligned
/// page, whatever its address.
pub const HUGE_PAGE_MIN: usize = 4 << 20;

/// Most bytes of freed large blocks kept mapped for reuse. Past it, a
/// freed block goes back to the kernel.
pub const CACHE_MAX: usize = 1 << 30;

/// The system allocator for small blocks; large ones ([`HUGE_PAGE_MIN`]
/// bytes and more) mapped on transparent huge pages and kept for reuse
/// once freed (see the module documentation).
pub struct HugePageAlloc;

// SAFETY: a small block comes from `System` with the caller's layout and
// is returned to it with the same layout. A large block is a private
// mapping of whole 2 MiB pages (aligned to 2 MiB when mapped, to a page
// at least once the kernel has moved it to grow it), which `pool` records
// from the moment it is handed out until it is freed; it is handed to one
// caller at a time, never shorter than the caller asked, and its contents
// move with it on `realloc`. `advise` only passes the kernel a range of
// whole pages inside a live block, and changes none of its bytes.
unsafe impl GlobalAlloc for HugePageAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if let Some(block) = pool::alloc(layout, false) {
            return block;
        }
        // SAFETY: the caller's contract for `alloc`, passed on unchanged.
        let block = unsafe { System.alloc(layout) };
        advise(block, layout.size());
        block
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if let Some(block) = pool::alloc(layout, true) {
            return block;
        }
        // SAFETY: as for `alloc`.
        let block = unsafe { System.alloc_zeroed(layout) };
        advise(block, layout.size());
        block
    }

    unsafe fn dealloc(&self, block: *mut u8, layout: Layout) {
        if pool::free(block, layout) {
            return;
        }
        // SAFETY: `block` is not the pool's, so it came from `System` with
        // `layout` (above).
        unsafe { System.dealloc(block, layout) }
    }

    unsafe fn realloc(&self, block: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract: `block` is live with `layout`,
        // and `new_size` rounded to the alignment does not overflow.
        let new = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
        match pool::resize(block, layout, new) {
            pool::Resize::Done(moved) => moved,
            pool::Resize::Move => {
                // Into or out of the pool: a new block, the contents
                // copied, the old block freed.
                // SAFETY: `new` has a non-zero size (the caller's contract)
                // and the alignment of a valid layout.
                let moved = unsafe { self.alloc(new) };
                if !moved.is_null() {
                    // SAFETY: both blocks are live and hold at least the
                    // smaller of the two sizes; they are distinct blocks.
                    unsafe {
                        std::ptr::copy_nonoverlapping(block, moved, layout.size().min(new_size));
                        self.dealloc(block, layout);
                    }
                }
                moved
            }
            pool::Resize::System => {
                // SAFETY: the caller's contract for `realloc`, passed on
                // unchanged; `block` came from `System`.
                let moved = unsafe { System.realloc(block, layout, new_size) };
                advise(moved, new_size);
                moved
            }
        }
    }
}

/// Bytes of freed large blocks kept for reuse now (0 where large blocks
/// are not pooled).
pub fn cached_bytes() -> usize {
    pool::cached_bytes()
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

/// The large blocks: the live ones, to know a block's mapped size when it
/// is freed or resized, and the freed ones kept for reuse. Both are fixed
/// tables behind one lock (an allocator cannot allocate its own
/// bookkeeping); large blocks are few, and each is megabytes of work for
/// its user, so a scan of a table is cheap beside it. A request that
/// finds the live table full is served by the system allocator.
#[cfg(target_os = "linux")]
mod pool {
    use std::alloc::Layout;
    use std::sync::{Mutex, MutexGuard};

    use super::{CACHE_MAX, HUGE_PAGE_MIN, advise_pages};

    /// Large blocks are whole 2 MiB pages, mapped aligned to 2 MiB (a block
    /// the kernel moves to grow it keeps page alignment only).
    const PAGE: usize = 2 << 20;
    const LIVE_MAX: usize = 256;
    const FREE_MAX: usize = 64;

    /// A mapping: its address and length.
    #[derive(Clone, Copy)]
    struct Block {
        at: usize,
        len: usize,
    }

    const NONE: Block = Block { at: 0, len: 0 };

    struct Tables {
        live: [Block; LIVE_MAX],
        live_n: usize,
        free: [Block; FREE_MAX],
        free_n: usize,
        free_bytes: usize,
    }

    impl Tables {
        fn find_live(&self, at: usize) -> Option<usize> {
            self.live[..self.live_n].iter().position(|b| b.at == at)
        }

        fn remove_live(&mut self, i: usize) -> Block {
            let b = self.live[i];
            self.live_n -= 1;
            self.live[i] = self.live[self.live_n];
            b
        }

        fn add_live(&mut self, b: Block) -> bool {
            if self.live_n == LIVE_MAX {
                return false;
            }
            self.live[self.live_n] = b;
            self.live_n += 1;
            true
        }

        /// The smallest freed block of `len` bytes to twice that, taken
        /// out of the free table.
        fn take_free(&mut self, len: usize) -> Option<Block> {
            let i = (0..self.free_n)
                .filter(|&i| (len..=2 * len).contains(&self.free[i].len))
                .min_by_key(|&i| self.free[i].len)?;
            let b = self.free[i];
            self.free_n -= 1;
            self.free[i] = self.free[self.free_n];
            self.free_bytes -= b.len;
            Some(b)
        }

        /// Keeps `b` for reuse, if there is room.
        fn keep(&mut self, b: Block) -> bool {
            if self.free_n == FREE_MAX || self.free_bytes + b.len > CACHE_MAX {
                return false;
            }
            self.free[self.free_n] = b;
            self.free_n += 1;
            self.free_bytes += b.len;
            true
        }
    }

    static TABLES: Mutex<Tables> = Mutex::new(Tables {
        live: [NONE; LIVE_MAX],
        live_n: 0,
        free: [NONE; FREE_MAX],
        free_n: 0,
        free_bytes: 0,
    });

    fn tables() -> MutexGuard<'static, Tables> {
        // Nothing panics while the lock is held, so a poisoned lock still
        // holds consistent tables.
        TABLES.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn pooled(layout: Layout) -> bool {
        layout.size() >= HUGE_PAGE_MIN && layout.align() <= PAGE
    }

    /// A fresh private mapping of `len` bytes (a multiple of [`PAGE`]),
    /// aligned to [`PAGE`] and advised onto huge pages.
    fn map(len: usize) -> Option<Block> {
        let span = len.checked_add(PAGE)?;
        // SAFETY: a new anonymous mapping; it overlaps nothing.
        let p = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                span,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
                -1,
                0,
            )
        };
        if p == libc::MAP_FAILED {
            return None;
        }
        let base = p as usize;
        let at = base.next_multiple_of(PAGE);
        // SAFETY: the two trimmed ends lie inside the mapping just made
        // and outside [at, at + len); nothing refers to them.
        unsafe {
            if at > base {
                libc::munmap(base as *mut libc::c_void, at - base);
            }
            if base + span > at + len {
                libc::munmap((at + len) as *mut libc::c_void, base + span - (at + len));
            }
        }
        advise_pages(at, len);
        Some(Block { at, len })
    }

    fn unmap(b: Block) {
        // SAFETY: `b` is a whole mapping of the pool's, out of both tables,
        // and no longer handed out.
        unsafe { libc::munmap(b.at as *mut libc::c_void, b.len) };
    }

    /// A large block for `layout`: a freed one if one fits, or a fresh
    /// mapping. `None` where `layout` is not for the pool, or the live
    /// table is full, or the kernel refuses the mapping: the caller asks
    /// the system allocator.
    pub fn alloc(layout: Layout, zeroed: bool) -> Option<*mut u8> {
        if !pooled(layout) {
            return None;
        }
        let len = layout.size().checked_next_multiple_of(PAGE)?;
        let mut t = tables();
        if t.live_n == LIVE_MAX {
            return None;
        }
        if let Some(b) = t.take_free(len) {
            t.add_live(b);
            drop(t);
            if zeroed {
                // SAFETY: the block is live, this caller's alone, and at
                // least `layout.size()` bytes long.
                unsafe { std::ptr::write_bytes(b.at as *mut u8, 0, layout.size()) };
            }
            return Some(b.at as *mut u8);
        }
        drop(t);
        // A fresh mapping is zero already.
        let b = map(len)?;
        if tables().add_live(b) {
            Some(b.at as *mut u8)
        } else {
            unmap(b);
            None
        }
    }

    /// Frees `block` if it is the pool's: kept for reuse, or unmapped.
    /// False where it is not, and so the system allocator's.
    pub fn free(block: *mut u8, layout: Layout) -> bool {
        if !pooled(layout) {
            return false;
        }
        let mut t = tables();
        let Some(i) = t.find_live(block as usize) else {
            return false;
        };
        let b = t.remove_live(i);
        if !t.keep(b) {
            drop(t);
            unmap(b);
        }
        true
    }

    pub enum Resize {
        /// Resized in place, or moved by the kernel: the block now.
        Done(*mut u8),
        /// To be moved by allocating, copying and freeing.
        Move,
        /// Not the pool's before or after: the system allocator's.
        System,
    }

    pub fn resize(block: *mut u8, old: Layout, new: Layout) -> Resize {
        // A small block's resize (most of them: every growing `Vec`) is
        // decided without the lock.
        let not_ours = if pooled(new) {
            Resize::Move
        } else {
            Resize::System
        };
        if !pooled(old) {
            return not_ours;
        }
        let mut t = tables();
        let Some(i) = t.find_live(block as usize) else {
            return not_ours;
        };
        let len = t.live[i].len;
        if pooled(new) && new.size() <= len {
            return Resize::Done(block);
        }
        // Growing a block that needs no more than page alignment: the
        // kernel moves its pages rather than copying them (the system
        // allocator's large blocks grow the same way). Anything else (a
        // block smaller than the pool's, to the system allocator) is
        // copied.
        let grown = new.size().checked_next_multiple_of(PAGE);
        let (true, Some(grown)) = (pooled(new) && new.align() <= 4096, grown) else {
            return Resize::Move;
        };
        // The lock is held through the call, so that no other thread maps
        // a block at an address this one is leaving.
        let b = t.live[i];
        // SAFETY: `b` is a whole mapping of the pool's, this caller's
        // alone; MREMAP_MAYMOVE moves it whole, contents and all, or fails
        // and leaves it as it was.
        let p = unsafe {
            libc::mremap(
                b.at as *mut libc::c_void,
                b.len,
                grown,
                libc::MREMAP_MAYMOVE,
            )
        };
        if p == libc::MAP_FAILED {
            return Resize::Move;
        }
        t.live[i] = Block {
            at: p as usize,
            len: grown,
        };
        drop(t);
        advise_pages(p as usize, grown);
        Resize::Done(p.cast())
    }

    pub fn cached_bytes() -> usize {
        tables().free_bytes
    }
}

#[cfg(not(target_os = "linux"))]
mod pool {
    use std::alloc::Layout;

    pub fn alloc(_: Layout, _: bool) -> Option<*mut u8> {
        None
    }

    pub fn free(_: *mut u8, _: Layout) -> bool {
        false
    }

    pub enum Resize {
        Done(*mut u8),
        Move,
        System,
    }

    pub fn resize(_: *mut u8, _: Layout, _: Layout) -> Resize {
        Resize::System
    }

    pub fn cached_bytes() -> usize {
        0
    }
}
