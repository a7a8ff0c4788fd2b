//! A global allocator for binaries that solve long crawlers: the system allocator for small
//! blocks; on Linux, blocks of 2 MiB and more are anonymous mappings of their own at a 2 MiB
//! boundary, advised to the kernel as transparent huge pages (`madvise(MADV_HUGEPAGE)`; a
//! fresh mapping is zeroed, so `vec![0.0; n]` costs no pass). Elsewhere: the system allocator.
//!
//! Why: a structured solve at N = 10⁶ touches ~130 MB of fresh vectors (modes, eigenvector,
//! gait), and with 4 KiB pages ~20 % of its time went to page faults (`perf`: the kernel's
//! fault path, not the zeroing). With 2 MiB pages there are 512× fewer faults. NumPy advises
//! its arrays of 4 MiB and more the same way, so a comparison with it is like for like. The
//! library does not register it (a global allocator is the binary's choice): the `peristalsis`
//! binary and the `structured` bench do, with
//! `#[global_allocator] static ALLOC: peristalsis_optim::alloc::HugePages = HugePages;`.
//! Huge pages are a hint the kernel may ignore (`/sys/kernel/mm/transparent_hugepage/enabled`
//! set to `never`): results never depend on it.

use std::alloc::{GlobalAlloc, Layout, System};

/// The system allocator for small blocks; large ones mapped directly, 2 MiB-aligned and
/// advised as huge pages (module docs).
#[derive(Debug, Default, Clone, Copy)]
pub struct HugePages;

/// Blocks of this size and more are mapped on huge pages (a block of N/2 doubles at N = 10⁶
/// is 4 MB, just under NumPy's 4 MiB).
pub const HUGE_PAGE_THRESHOLD: usize = 2 << 20;

const HUGE: usize = 2 << 20;

/// Whether a block of `layout` is mapped here (else it is the system allocator's).
fn mapped(layout: Layout) -> bool {
    cfg!(target_os = "linux") && layout.size() >= HUGE_PAGE_THRESHOLD && layout.align() <= HUGE
}

/// The length of the mapping of a block of `size` bytes: whole huge pages (a multiple of any
/// page size up to 2 MiB, so both ends of the mapping are page boundaries).
fn mapping_len(size: usize) -> usize {
    size.div_ceil(HUGE) * HUGE
}

/// A fresh zeroed mapping of `mapping_len(size)` bytes at a 2 MiB boundary, advised as huge
/// pages; null if the system has no memory for it.
#[cfg(target_os = "linux")]
unsafe fn map(size: usize) -> *mut u8 {
    let len = mapping_len(size);
    let Some(total) = len.checked_add(HUGE) else {
        return std::ptr::null_mut();
    };
    // SAFETY: an anonymous private mapping at an address of the kernel's choice; the parts
    // outside the aligned [start, start + len) are unmapped again, and that range is what the
    // caller gets (and gives back to `unmap`).
    unsafe {
        let p = libc::mmap(
            std::ptr::null_mut(),
            total,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        );
        if p == libc::MAP_FAILED {
            return std::ptr::null_mut();
        }
        let base = p as usize;
        let start = base.div_ceil(HUGE) * HUGE;
        if start > base {
            libc::munmap(p, start - base);
        }
        let tail = base + total - (start + len);
        if tail > 0 {
            libc::munmap((start + len) as *mut libc::c_void, tail);
        }
        // a hint: where transparent huge pages are off this fails and the pages stay small
        libc::madvise(start as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
        start as *mut u8
    }
}

#[cfg(target_os = "linux")]
unsafe fn unmap(ptr: *mut u8, size: usize) {
    // SAFETY: `ptr` is the start of a mapping of `mapping_len(size)` bytes made by `map`.
    unsafe {
        libc::munmap(ptr as *mut libc::c_void, mapping_len(size));
    }
}

#[cfg(not(target_os = "linux"))]
unsafe fn map(_: usize) -> *mut u8 {
    unreachable!("`mapped` is false off Linux")
}

#[cfg(not(target_os = "linux"))]
unsafe fn unmap(_: *mut u8, _: usize) {
    unreachable!("`mapped` is false off Linux")
}

// SAFETY: a block is either the system allocator's (allocated, grown and freed by `System`
// with the caller's layout) or a mapping of its own (`mapped(layout)`, decided by the layout
// alone, so `dealloc` and `realloc` find the block's kind from the layout they are given): at a
// 2 MiB boundary, so aligned for any `align ≤ 2 MiB`, zeroed (fresh anonymous memory), at
// least `size` bytes long.
unsafe impl GlobalAlloc for HugePages {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if mapped(layout) {
            // SAFETY: a non-zero size.
            unsafe { map(layout.size()) }
        } else {
            // SAFETY: forwarded with the caller's guarantees.
            unsafe { System.alloc(layout) }
        }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if mapped(layout) {
            // SAFETY: a non-zero size; a fresh mapping is zeroed.
            unsafe { map(layout.size()) }
        } else {
            // SAFETY: forwarded with the caller's guarantees.
            unsafe { System.alloc_zeroed(layout) }
        }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if mapped(layout) {
            // SAFETY: `ptr` came from `map(layout.size())`.
            unsafe { unmap(ptr, layout.size()) }
        } else {
            // SAFETY: forwarded with the caller's guarantees.
            unsafe { System.dealloc(ptr, layout) }
        }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller guarantees that `new_size` with `layout.align()` is a layout.
        let new = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
        match (mapped(layout), mapped(new)) {
            // SAFETY: forwarded with the caller's guarantees.
            (false, false) => unsafe { System.realloc(ptr, layout, new_size) },
            (true, true) if mapping_len(new_size) == mapping_len(layout.size()) => ptr,
            _ => {
                // SAFETY: `new` is a non-zero layout; the old block is valid for its size and
                // the new one for `new_size`, so both for the smaller; they do not overlap; the
                // old block is freed as it was allocated.
                unsafe {
                    let p = self.alloc(new);
                    if !p.is_null() {
                        std::ptr::copy_nonoverlapping(ptr, p, layout.size().min(new_size));
                        self.dealloc(ptr, layout);
                    }
                    p
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Blocks below and above the threshold come back usable, zeroed where asked, and keep
    /// their contents through a reallocation across the threshold.
    #[test]
    fn blocks_are_usable() {
        let a = HugePages;
        for size in [
            8,
            4096,
            HUGE_PAGE_THRESHOLD / 2 + 8,
            HUGE_PAGE_THRESHOLD - 8,
            HUGE_PAGE_THRESHOLD,
            9 << 20,
        ] {
            let layout = Layout::from_size_align(size, 8).unwrap();
            // SAFETY: a non-zero size; the block is written within its size and freed once.
            unsafe {
                let p = a.alloc_zeroed(layout);
                assert!(!p.is_null());
                assert!((0..size).step_by(4093).all(|i| *p.add(i) == 0));
                *p.add(size - 1) = 7;
                let q = a.realloc(p, layout, size * 2);
                assert!(!q.is_null());
                assert_eq!(*q.add(size - 1), 7);
                a.dealloc(q, Layout::from_size_align(size * 2, 8).unwrap());
            }
        }
    }
}
