//! The huge-page allocator, installed as this test binary's allocator as
//! the `wavetrace` binary installs it: blocks keep their contents through
//! allocation, zeroing and growth; the large ones carry the kernel's
//! huge-page advice (`hg` in `/proc/self/smaps`) over exactly their own
//! whole pages; freed large blocks are reused, zeroed where asked, and
//! kept only up to the cap.

use std::alloc::{GlobalAlloc, Layout};
use std::sync::{Mutex, MutexGuard};

use wavetrace::alloc::{CACHE_MAX, HUGE_PAGE_MIN, HugePageAlloc, advise, cached_bytes};

#[global_allocator]
static ALLOC: HugePageAlloc = HugePageAlloc;

/// The tests take turns: which freed block a request gets depends on what
/// the others have freed.
fn serial() -> MutexGuard<'static, ()> {
    static TURN: Mutex<()> = Mutex::new(());
    TURN.lock().unwrap_or_else(|e| e.into_inner())
}

const MIB: usize = 1 << 20;

/// A block from the allocator itself, filled with `byte`.
fn filled(size: usize, align: usize, byte: u8) -> (*mut u8, Layout) {
    let layout = Layout::from_size_align(size, align).unwrap();
    // SAFETY: a non-zero size; the block is freed by the caller.
    let p = unsafe { ALLOC.alloc(layout) };
    assert!(!p.is_null());
    assert_eq!(p as usize % align, 0, "alignment {align}");
    // SAFETY: `p` is a live block of `size` bytes.
    unsafe { std::ptr::write_bytes(p, byte, size) };
    (p, layout)
}

/// Whether all `size` bytes at `p` are `byte`.
fn all(p: *const u8, size: usize, byte: u8) -> bool {
    // SAFETY: the callers pass live blocks of at least `size` bytes.
    unsafe { std::slice::from_raw_parts(p, size) }
        .iter()
        .all(|&b| b == byte)
}

#[test]
fn blocks_keep_their_contents() {
    let _turn = serial();
    // Zeroed, large: every byte zero, then written and read back.
    let mut big = vec![0u32; (HUGE_PAGE_MIN / 4) * 3 + 17];
    assert!(big.iter().all(|&x| x == 0));
    for (i, x) in big.iter_mut().enumerate() {
        *x = i as u32 ^ 0x9e37_79b9;
    }
    // Grown past its capacity several times (realloc, advised again).
    let len = big.len();
    for extra in 0..(HUGE_PAGE_MIN / 2) {
        big.push(extra as u32);
    }
    big.extend(std::iter::repeat_n(7u32, HUGE_PAGE_MIN * 2));
    for (i, &x) in big[..len].iter().enumerate() {
        assert_eq!(x, i as u32 ^ 0x9e37_79b9, "word {i} after growth");
    }
    assert!(
        big[len..len + HUGE_PAGE_MIN / 2]
            .iter()
            .enumerate()
            .all(|(i, &x)| x == i as u32)
    );
    assert!(big[len + HUGE_PAGE_MIN / 2..].iter().all(|&x| x == 7));
    // Shrunk, then small blocks beside it.
    big.truncate(1000);
    big.shrink_to_fit();
    assert_eq!(big[999], 999 ^ 0x9e37_79b9);
    let small: Vec<Vec<u8>> = (0..1000).map(|i| vec![i as u8; i % 97]).collect();
    assert!(
        small
            .iter()
            .enumerate()
            .all(|(i, v)| v.len() == i % 97 && v.iter().all(|&b| b == i as u8))
    );
}

#[test]
fn small_and_null_blocks_are_not_advised() {
    let _turn = serial();
    let mut small = vec![1u8; HUGE_PAGE_MIN - 1];
    assert!(!advise(small.as_mut_ptr(), small.len()));
    assert!(!advise(std::ptr::null_mut(), HUGE_PAGE_MIN * 4));
}

/// The `VmFlags` of the mapping that holds `address`, from smaps.
#[cfg(target_os = "linux")]
fn vm_flags(address: usize) -> Option<String> {
    let smaps = std::fs::read_to_string("/proc/self/smaps").ok()?;
    let mut inside = false;
    for line in smaps.lines() {
        let first = line.split_whitespace().next().unwrap_or("");
        if let Some((lo, hi)) = first.split_once('-')
            && let (Ok(lo), Ok(hi)) = (usize::from_str_radix(lo, 16), usize::from_str_radix(hi, 16))
        {
            inside = (lo..hi).contains(&address);
        } else if inside && let Some(flags) = line.strip_prefix("VmFlags:") {
            return Some(flags.trim().to_string());
        }
    }
    None
}

#[cfg(target_os = "linux")]
fn huge_pages_off() -> bool {
    // Missing (no THP in the kernel) or "[never]": the advice is refused.
    std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled")
        .map(|s| s.contains("[never]"))
        .unwrap_or(true)
}

#[cfg(target_os = "linux")]
#[test]
fn large_blocks_carry_the_advice_over_their_own_pages() {
    if huge_pages_off() {
        eprintln!("transparent huge pages are off here: nothing to check");
        return;
    }
    let _turn = serial();
    // Through the allocator: a large block's interior is advised.
    let big = vec![0u8; HUGE_PAGE_MIN * 4];
    let middle = big.as_ptr() as usize + big.len() / 2;
    let flags = vm_flags(middle).expect("the block's mapping in smaps");
    assert!(
        flags.split(' ').any(|f| f == "hg"),
        "no huge-page advice: {flags}"
    );

    // The range is the block's own whole pages: a block carved out of the
    // middle of an unadvised mapping leaves the pages around it unadvised.
    // SAFETY: a fresh anonymous mapping, unmapped below; nothing else
    // refers to it.
    let region = unsafe {
        libc::mmap(
            std::ptr::null_mut(),
            HUGE_PAGE_MIN * 4,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        )
    };
    assert_ne!(region, libc::MAP_FAILED);
    let base = region as usize;
    // A block that starts 100 bytes into the second 4 MiB and ends 100
    // bytes before the fourth.
    let start = base + HUGE_PAGE_MIN + 100;
    let size = HUGE_PAGE_MIN * 2 - 200;
    assert!(advise(start as *mut u8, size));
    let has_hg = |a: usize| vm_flags(a).unwrap().split(' ').any(|f| f == "hg");
    assert!(has_hg(start + size / 2));
    // The partial first and last pages are left as they were.
    assert!(
        !has_hg(start - 1),
        "the page holding the block's first bytes"
    );
    assert!(!has_hg(start + size), "the page holding its last bytes");
    assert!(!has_hg(base));
    assert!(has_hg(start.next_multiple_of(4096)));
    assert!(has_hg(((start + size) & !4095) - 1));
    // SAFETY: the mapping made above, with its size; no reference into it
    // outlives this call.
    assert_eq!(unsafe { libc::munmap(region, HUGE_PAGE_MIN * 4) }, 0);
}

#[test]
fn freed_large_blocks_are_reused_and_zeroed_where_asked() {
    let _turn = serial();
    // Sizes no other test frees, so that no other freed block fits them
    // better.
    let size = 100 * MIB + 123;
    let (p, layout) = filled(size, 8, 0xab);
    // SAFETY: freed once, with its layout.
    unsafe { ALLOC.dealloc(p, layout) };
    assert!(cached_bytes() >= size);
    // The same block again, zeroed: no byte of the old contents is left.
    // SAFETY: as `filled`.
    let q = unsafe { ALLOC.alloc_zeroed(layout) };
    assert_eq!(q, p, "the freed block is handed out again");
    assert!(all(q, size, 0), "a reused block zeroed for alloc_zeroed");
    // SAFETY: freed once, with its layout.
    unsafe { ALLOC.dealloc(q, layout) };

    // A freed block serves requests from half its size up, no smaller.
    let (big, big_layout) = filled(520 * MIB, 64, 1);
    // SAFETY: freed once, with its layout.
    unsafe { ALLOC.dealloc(big, big_layout) };
    let (small, small_layout) = filled(120 * MIB, 64, 2);
    assert_ne!(small, big, "a quarter of the block is too little for it");
    let (half, half_layout) = filled(260 * MIB, 64, 3);
    assert_eq!(half, big, "half the block is enough");
    assert!(all(small, 120 * MIB, 2) && all(half, 260 * MIB, 3));
    // SAFETY: each freed once, with its layout.
    unsafe {
        ALLOC.dealloc(small, small_layout);
        ALLOC.dealloc(half, half_layout);
    }
}

#[test]
fn resized_blocks_keep_their_contents_in_and_out_of_the_pool() {
    let _turn = serial();
    // Growing in place (within its 2 MiB pages), then by the kernel moving
    // its pages, then past an alignment the kernel does not keep (copied),
    // then shrunk below the pool's sizes (to the system allocator), then
    // grown from there back into the pool.
    let steps = [
        (HUGE_PAGE_MIN, 8),
        (HUGE_PAGE_MIN + MIB, 8),
        (40 * MIB, 8),
        (HUGE_PAGE_MIN + 1, 8),
        (MIB, 8),
        (HUGE_PAGE_MIN * 3, 8),
    ];
    for align in [8, 1 << 16] {
        let (mut p, mut layout) = filled(steps[0].0, align, 0);
        // SAFETY: `p` is live with `layout` at every step; the bytes
        // written are inside it.
        unsafe {
            for (i, x) in (0..steps[0].0).step_by(4093).enumerate() {
                *p.add(x) = i as u8 | 1;
            }
            let mut kept = steps[0].0;
            for &(size, _) in &steps[1..] {
                p = ALLOC.realloc(p, layout, size);
                assert!(!p.is_null());
                assert_eq!(p as usize % align, 0, "alignment {align} after realloc");
                layout = Layout::from_size_align(size, align).unwrap();
                kept = kept.min(size);
                for (i, x) in (0..kept).step_by(4093).enumerate() {
                    assert_eq!(*p.add(x), i as u8 | 1, "byte {x} at size {size}");
                }
                // The new tail is writable.
                std::ptr::write_bytes(p.add(kept), 0, size - kept);
            }
            ALLOC.dealloc(p, layout);
        }
    }
    // Aligned past the pool's pages: the system allocator's, aligned.
    let (p, layout) = filled(HUGE_PAGE_MIN, 8 * MIB, 9);
    assert!(all(p, HUGE_PAGE_MIN, 9));
    // SAFETY: freed once, with its layout.
    unsafe { ALLOC.dealloc(p, layout) };
}

#[test]
fn the_cache_and_the_live_table_have_limits() {
    let _turn = serial();
    // More freed bytes than the cache keeps: the rest go back.
    let size = 24 * MIB;
    stamped_round_trip(
        Layout::from_size_align(size, 8).unwrap(),
        CACHE_MAX / size + 8,
    );
    let cached = cached_bytes();
    assert!(cached > 0 && cached <= CACHE_MAX, "{cached} bytes cached");

    // More live large blocks than the pool tracks: the rest come from the
    // system allocator, and each goes back where it came from.
    stamped_round_trip(Layout::from_size_align(HUGE_PAGE_MIN, 8).unwrap(), 300);
}

/// Allocates `n` blocks of `layout` at once, stamps each one's first and
/// last bytes, then checks the stamps and frees them all.
fn stamped_round_trip(layout: Layout, n: usize) {
    let last = layout.size() - 1;
    // SAFETY: non-zero sizes; each block is freed once, with its layout.
    // Only its first and last bytes are touched.
    let blocks: Vec<*mut u8> = (0..n)
        .map(|i| unsafe {
            let p = ALLOC.alloc(layout);
            assert!(!p.is_null());
            *p = i as u8;
            *p.add(last) = !(i as u8);
            p
        })
        .collect();
    for (i, &p) in blocks.iter().enumerate() {
        // SAFETY: as above.
        unsafe {
            assert_eq!((*p, *p.add(last)), (i as u8, !(i as u8)), "block {i}");
            ALLOC.dealloc(p, layout);
        }
    }
}

#[test]
fn threads_never_share_a_block() {
    let _turn = serial();
    // Four threads allocate, grow, shrink and free large blocks at once;
    // each stamps its blocks and finds its stamps intact, so no block is
    // handed to two owners.
    let workers: Vec<_> = (0..4u8)
        .map(|t| {
            std::thread::spawn(move || {
                let mut seed = 0x9e37_79b9_u32.wrapping_mul(t as u32 + 1);
                let mut next = move || {
                    seed ^= seed << 13;
                    seed ^= seed >> 17;
                    seed ^= seed << 5;
                    seed
                };
                let mut held: Vec<Vec<u8>> = Vec::new();
                for i in 0..60u32 {
                    let size = HUGE_PAGE_MIN + (next() as usize % (24 * MIB));
                    let stamp = t.wrapping_mul(61).wrapping_add(i as u8);
                    let mut v = vec![stamp; size];
                    if next() % 3 == 0 {
                        v.resize(size + MIB * (next() as usize % 8), stamp);
                    }
                    held.push(v);
                    if held.len() > 3 {
                        let v = held.remove(next() as usize % held.len());
                        let s = v[0];
                        assert!(v.iter().all(|&b| b == s), "thread {t}: a block changed");
                    }
                }
                for v in held {
                    let s = v[0];
                    assert!(v.iter().all(|&b| b == s), "thread {t}: a block changed");
                }
            })
        })
        .collect();
    for w in workers {
        w.join().expect("a worker failed");
    }
}
