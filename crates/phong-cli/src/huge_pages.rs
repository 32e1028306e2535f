//! The process's allocator: the system's for small blocks, while every large block is a
//! mapping of its own, aligned to and made of whole 2 MiB pages, advised to the kernel as a
//! candidate for transparent huge pages (`madvise(MADV_HUGEPAGE)`).
//!
//! Why: a mesh's arrays (the OBJ text, vertices, triangles, the BVH builder's records and
//! nodes) and the image are touched for the first time while the scene is loaded and
//! rendered, one 4 KiB page fault at a time, and on this project's virtual machines a fault
//! costs some 5 µs. Most Linux systems enable transparent huge pages only where a program
//! asks (`/sys/kernel/mm/transparent_hugepage/enabled` is `madvise`); a fault then maps
//! 2 MiB. Asking for huge pages inside the system allocator's blocks (session 7) helped only
//! the 2 MiB-aligned middle of blocks of several MiB: its blocks are aligned to 16 bytes.
//! Mapping each block of 1 MiB or more whole and aligned took the bunny's render from 3,950
//! faults to 1,740 (system time 19.3 → 11.8 ms, the process 2 % faster), and the dragon's
//! from 9,800 to 4,700 faults (BENCHMARKS.md, session 21).
//!
//! The cost: a block rounds up to whole 2 MiB pages, so it takes at most twice its size (yet
//! the dragon's peak went down, from about 95,400 KiB to 90,800). Where the kernel has no
//! huge pages (or they are `never`), `madvise` fails or does nothing, the result is ignored,
//! and the rounding costs address space only: untouched pages are never mapped.
//!
//! This is the one module of the workspace with `unsafe` code: [`GlobalAlloc`] is an unsafe
//! trait, and `mmap`, `munmap` and `madvise` are system calls. The library itself stays
//! `forbid(unsafe_code)`.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};

/// The size and alignment of a transparent huge page on x86-64 and most other systems.
const HUGE_PAGE: usize = 2 << 20;

/// Blocks at least this large are mappings of their own. Below it a huge page would more
/// than double a block's memory.
const LARGE_BLOCK: usize = 1 << 20;

/// The system allocator for small blocks; large ones mapped whole in huge pages.
pub struct HugePageAllocator;

// SAFETY: a small block comes from `System` and goes back to it unchanged. A large one is a
// fresh anonymous mapping of `mapped_size(size)` bytes, aligned to `HUGE_PAGE` (which is at
// least any alignment it is used for), zero when made, and unmapped only when freed.
unsafe impl GlobalAlloc for HugePageAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if is_large(layout.size(), layout.align()) {
            return map(layout.size());
        }
        // SAFETY: forwarded with the caller's guarantees about `layout`.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if is_large(layout.size(), layout.align()) {
            // A fresh anonymous mapping reads as zeros, and costs no memory until written.
            return map(layout.size());
        }
        // SAFETY: as `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, block: *mut u8, layout: Layout) {
        if is_large(layout.size(), layout.align()) {
            unmap(block, layout.size());
            return;
        }
        // SAFETY: `block` came from `System` with `layout`.
        unsafe { System.dealloc(block, layout) }
    }

    unsafe fn realloc(&self, block: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let was_large = is_large(layout.size(), layout.align());
        let is_large_now = is_large(new_size, layout.align());
        if !was_large && !is_large_now {
            // SAFETY: `block` came from `System` with `layout`; the caller's guarantees
            // about `new_size` are forwarded.
            return unsafe { System.realloc(block, layout, new_size) };
        }
        if was_large && is_large_now && mapped_size(layout.size()) == mapped_size(new_size) {
            // The mapping already has room.
            return block;
        }
        // SAFETY: the caller guarantees that `new_size`, rounded up to the alignment, does
        // not overflow `isize`, which is all a `Layout` asks.
        let new_layout = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
        // SAFETY: a new block of `new_layout`, then the old one's first bytes copied into it
        // (the two do not overlap) and the old one freed with its own layout.
        unsafe {
            let moved = self.alloc(new_layout);
            if !moved.is_null() {
                std::ptr::copy_nonoverlapping(block, moved, layout.size().min(new_size));
                self.dealloc(block, layout);
            }
            moved
        }
    }
}

/// Whether a block of `size` bytes aligned to `align` is mapped on its own.
fn is_large(size: usize, align: usize) -> bool {
    size >= LARGE_BLOCK && align <= HUGE_PAGE
}

/// The bytes mapped for a large block of `size` bytes: whole huge pages.
fn mapped_size(size: usize) -> usize {
    size.next_multiple_of(HUGE_PAGE)
}

/// A new mapping for a large block of `size` bytes, aligned to `HUGE_PAGE` and advised for
/// huge pages, or null when the system has no room.
fn map(size: usize) -> *mut u8 {
    let len = mapped_size(size);
    // One huge page more than needed, so that an aligned start lies inside; the unaligned
    // head and the tail are given back at once.
    let Some(reserved) = len.checked_add(HUGE_PAGE) else {
        return std::ptr::null_mut();
    };
    // SAFETY: a new private anonymous mapping, which no other code knows of; only its own
    // head, tail and inside are unmapped or advised.
    unsafe {
        let raw = libc::mmap(
            std::ptr::null_mut(),
            reserved,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        );
        if raw == libc::MAP_FAILED {
            return std::ptr::null_mut();
        }
        let start = raw as usize;
        let aligned = start.next_multiple_of(HUGE_PAGE);
        if aligned > start {
            libc::munmap(raw, aligned - start);
        }
        let tail = start + reserved - (aligned + len);
        if tail > 0 {
            libc::munmap((aligned + len) as *mut libc::c_void, tail);
        }
        libc::madvise(aligned as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
        aligned as *mut u8
    }
}

/// Gives back the mapping of a large block of `size` bytes made by [`map`].
fn unmap(block: *mut u8, size: usize) {
    // SAFETY: `block` starts a mapping of `mapped_size(size)` bytes made by `map`, which its
    // owner has just freed.
    unsafe {
        libc::munmap(block.cast(), mapped_size(size));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Writes a pattern into every 4093rd byte of the first `size` bytes at `block`.
    unsafe fn fill(block: *mut u8, size: usize) {
        for i in (0..size).step_by(4093) {
            // SAFETY: the caller owns `size` bytes at `block`.
            unsafe { *block.add(i) = (i % 251) as u8 };
        }
    }

    /// Whether the first `size` bytes at `block` still hold the pattern of [`fill`].
    unsafe fn holds_pattern(block: *const u8, size: usize) -> bool {
        // SAFETY: the caller owns `size` bytes at `block`.
        (0..size)
            .step_by(4093)
            .all(|i| unsafe { *block.add(i) } == (i % 251) as u8)
    }

    #[test]
    fn large_and_small_blocks_keep_their_contents_through_realloc_and_free() {
        let allocator = HugePageAllocator;
        let sizes = [
            64,
            LARGE_BLOCK - 1,
            LARGE_BLOCK,
            HUGE_PAGE + 1,
            3 * LARGE_BLOCK + 12_345,
        ];
        for size in sizes {
            let layout = Layout::from_size_align(size, 16).unwrap();
            // SAFETY: non-zero sizes, and each block is freed once with its layout.
            unsafe {
                let block = allocator.alloc_zeroed(layout);
                assert!(!block.is_null());
                assert!((0..size).step_by(4093).all(|i| *block.add(i) == 0));
                fill(block, size);
                // Grown (a small block may become a large one) …
                let grown = allocator.realloc(block, layout, 2 * size);
                assert!(!grown.is_null());
                assert!(holds_pattern(grown, size), "{size} grown");
                // … and shrunk (a large one may become small).
                let grown_layout = Layout::from_size_align(2 * size, 16).unwrap();
                let shrunk = allocator.realloc(grown, grown_layout, size / 3 + 1);
                assert!(!shrunk.is_null());
                assert!(holds_pattern(shrunk, size / 3 + 1), "{size} shrunk");
                allocator.dealloc(shrunk, Layout::from_size_align(size / 3 + 1, 16).unwrap());
            }
        }
    }

    #[test]
    fn a_large_block_starts_a_huge_page_and_grows_in_place_within_its_last_one() {
        let allocator = HugePageAllocator;
        let layout = Layout::from_size_align(LARGE_BLOCK + 100, 64).unwrap();
        // SAFETY: non-zero sizes, and the block is freed once with its last layout.
        unsafe {
            let block = allocator.alloc(layout);
            assert!(!block.is_null());
            assert_eq!(block as usize % HUGE_PAGE, 0);
            fill(block, layout.size());
            // Still within the one huge page it was given: the same block.
            let grown = allocator.realloc(block, layout, HUGE_PAGE);
            assert_eq!(grown, block);
            // Past it: a new mapping, with the contents.
            let grown_layout = Layout::from_size_align(HUGE_PAGE, 64).unwrap();
            let moved = allocator.realloc(grown, grown_layout, HUGE_PAGE + 1);
            assert!(!moved.is_null());
            assert_eq!(moved as usize % HUGE_PAGE, 0);
            assert!(holds_pattern(moved, layout.size()));
            allocator.dealloc(moved, Layout::from_size_align(HUGE_PAGE + 1, 64).unwrap());
        }
    }

    #[test]
    fn a_block_aligned_beyond_a_huge_page_is_the_system_allocators() {
        let allocator = HugePageAllocator;
        let layout = Layout::from_size_align(LARGE_BLOCK, 2 * HUGE_PAGE).unwrap();
        assert!(!is_large(layout.size(), layout.align()));
        // SAFETY: a non-zero size, freed once with its layout.
        unsafe {
            let block = allocator.alloc(layout);
            assert!(!block.is_null());
            assert_eq!(block as usize % (2 * HUGE_PAGE), 0);
            fill(block, layout.size());
            assert!(holds_pattern(block, layout.size()));
            allocator.dealloc(block, layout);
        }
    }

    /// The `VmFlags` line of the mapping of `/proc/self/smaps` that holds `address`.
    fn flags_of_mapping_at(address: usize) -> String {
        let smaps = std::fs::read_to_string("/proc/self/smaps").unwrap();
        let mut inside = false;
        for line in smaps.lines() {
            let range = line
                .split_whitespace()
                .next()
                .and_then(|r| r.split_once('-'));
            if let Some((low, high)) = range
                && let (Ok(low), Ok(high)) = (
                    usize::from_str_radix(low, 16),
                    usize::from_str_radix(high, 16),
                )
            {
                inside = (low..high).contains(&address);
            } else if inside && let Some(flags) = line.strip_prefix("VmFlags:") {
                return flags.to_owned();
            }
        }
        panic!("no mapping holds {address:#x}");
    }

    #[test]
    fn a_large_block_is_advised_for_huge_pages_where_the_kernel_has_them() {
        // A kernel without transparent huge pages refuses the advice, and the block is
        // still the system allocator's, unmarked.
        let kernel_has_them = std::path::Path::new("/sys/kernel/mm/transparent_hugepage").exists();
        let allocator = HugePageAllocator;
        let large = Layout::from_size_align(3 * LARGE_BLOCK, 16).unwrap();
        // SAFETY: a non-zero size, freed once with its layout.
        unsafe {
            let block = allocator.alloc(large);
            let middle = block as usize + large.size() / 2;
            let flags = flags_of_mapping_at(middle);
            allocator.dealloc(block, large);
            // `hg`: the kernel's mark of memory advised with `MADV_HUGEPAGE`.
            let advised = flags.split_whitespace().any(|f| f == "hg");
            assert_eq!(advised, kernel_has_them, "{flags}");
        }
    }
}
