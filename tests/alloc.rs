//! The huge-page allocator, installed as this test binary's allocator as
//! the `wavetrace` binary installs it: blocks keep their contents through
//! allocation, zeroing and growth, and the large ones carry the kernel's
//! huge-page advice (`hg` in `/proc/self/smaps`) over exactly their own
//! whole pages.

use wavetrace::alloc::{HUGE_PAGE_MIN, HugePageAlloc, advise};

#[global_allocator]
static ALLOC: HugePageAlloc = HugePageAlloc;

#[test]
fn blocks_keep_their_contents() {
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
