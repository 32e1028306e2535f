//! The process's allocator: the system's, with every large block advised to the kernel as
//! a candidate for transparent huge pages (`madvise(MADV_HUGEPAGE)`).
//!
//! Why: a large mesh's arrays (the dragon's OBJ text, vertices, triangles, the BVH builder's
//! records and nodes: some 150 MB of fresh memory in all) are touched for the first time
//! while the mesh is loaded, one 4 KiB page fault at a time: 39,000 faults, a fifth of a
//! second of kernel time on the dragon. Most Linux systems enable transparent huge pages
//! only where a program asks (`/sys/kernel/mm/transparent_hugepage/enabled` is `madvise`).
//! Asking for the large blocks makes their faults 2 MiB each: ~10,000 faults instead of
//! ~39,000, and the dragon's process ~6 % faster (BENCHMARKS.md, session 7).
//!
//! The advice changes nothing else: the memory is the system allocator's, allocated, moved
//! and freed by it as before. Where the kernel has no huge pages (or they are `never`),
//! `madvise` fails or does nothing and the result is ignored.
//!
//! This is the one module of the workspace with `unsafe` code: [`GlobalAlloc`] is an unsafe
//! trait, and `madvise` a system call. The library itself stays `forbid(unsafe_code)`.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks at least this large are advised. Smaller ones would gain little: a block must hold
/// a whole 2 MiB-aligned huge page to get one, and the kernel's huge pages round a partly
/// used block's memory up to 2 MiB.
const LARGE_BLOCK: usize = 4 << 20;

/// The system allocator, advising its large blocks for huge pages.
pub struct HugePageAllocator;

// SAFETY: every block comes from `System` and goes back to it unchanged; `advise` only
// passes advice about pages wholly inside a block the caller now owns.
unsafe impl GlobalAlloc for HugePageAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded with the caller's guarantees about `layout`.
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

    unsafe fn dealloc(&self, block: *mut u8, layout: Layout) {
        // SAFETY: `block` came from `System` with `layout`.
        unsafe { System.dealloc(block, layout) }
    }

    unsafe fn realloc(&self, block: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: `block` came from `System` with `layout`; the caller's guarantees about
        // `new_size` are forwarded.
        let moved = unsafe { System.realloc(block, layout, new_size) };
        advise(moved, new_size);
        moved
    }
}

/// Advises the whole pages inside the `size` bytes at `block` for huge pages, if the block
/// is large.
fn advise(block: *mut u8, size: usize) {
    if block.is_null() || size < LARGE_BLOCK {
        return;
    }
    // SAFETY: `sysconf` only reads a constant of the system.
    let page = usize::try_from(unsafe { libc::sysconf(libc::_SC_PAGESIZE) }).unwrap_or(4096);
    let start = (block as usize).next_multiple_of(page);
    let end = (block as usize + size) / page * page;
    if end > start {
        // SAFETY: `[start, end)` lies inside the block just allocated, which the caller owns;
        // `MADV_HUGEPAGE` is advice only, and leaves the memory's contents as they are.
        unsafe {
            libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_and_small_blocks_keep_their_contents_through_realloc_and_free() {
        let allocator = HugePageAllocator;
        for size in [64, LARGE_BLOCK - 1, LARGE_BLOCK, 3 * LARGE_BLOCK + 12_345] {
            let layout = Layout::from_size_align(size, 16).unwrap();
            // SAFETY: a non-zero size, and each block is freed once with its layout.
            unsafe {
                let block = allocator.alloc_zeroed(layout);
                assert!(!block.is_null());
                assert!((0..size).step_by(4093).all(|i| *block.add(i) == 0));
                for i in (0..size).step_by(4093) {
                    *block.add(i) = (i % 251) as u8;
                }
                let grown = allocator.realloc(block, layout, 2 * size);
                assert!(!grown.is_null());
                assert!(
                    (0..size)
                        .step_by(4093)
                        .all(|i| *grown.add(i) == (i % 251) as u8)
                );
                allocator.dealloc(grown, Layout::from_size_align(2 * size, 16).unwrap());
            }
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
