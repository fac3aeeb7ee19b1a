//! Large query-time arrays (BVH nodes, triangle blocks) on transparent huge
//! pages where Linux offers them on request (`madvise` mode, the default of
//! many distributions). Incoherent rays touch nodes and blocks all over
//! tens of megabytes; with 4 KiB pages nearly every such access also misses
//! the TLB, with 2 MiB pages the whole world stays mapped by a few dozen
//! entries. Embree asks for huge pages the same way.

/// An empty vector with room for `capacity` items whose memory the kernel is
/// asked to back with huge pages. Must be called before the memory is
/// written: pages already touched stay small. Best effort: elsewhere, or
/// when the request fails, it is an ordinary `Vec::with_capacity`.
pub fn huge_page_vec<T>(capacity: usize) -> Vec<T> {
    let v = Vec::with_capacity(capacity);
    advise_huge_pages(v.as_ptr() as usize, v.capacity() * std::mem::size_of::<T>());
    v
}

/// Below this the TLB copes and a huge page would only waste memory.
#[cfg(target_os = "linux")]
const MIN_BYTES: usize = 4 << 20;

#[cfg(target_os = "linux")]
fn advise_huge_pages(start: usize, bytes: usize) {
    const PAGE: usize = 4096;
    const MADV_HUGEPAGE: i32 = 14;
    extern "C" {
        fn madvise(addr: *mut std::ffi::c_void, len: usize, advice: i32) -> i32;
    }
    if bytes < MIN_BYTES {
        return;
    }
    // madvise wants a page-aligned start; the partial pages at either end
    // are left alone.
    let first = start.next_multiple_of(PAGE);
    let end = (start + bytes) / PAGE * PAGE;
    // SAFETY: the range lies inside the vector's own allocation; the advice
    // only changes how the kernel backs it, never its contents. A failure
    // (e.g. THP disabled) leaves ordinary pages.
    unsafe {
        madvise(first as *mut std::ffi::c_void, end - first, MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge_pages(_start: usize, _bytes: usize) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_huge_page_vector_is_an_ordinary_empty_vector() {
        let mut v: Vec<u64> = huge_page_vec(1 << 20);
        assert!(v.is_empty() && v.capacity() >= 1 << 20);
        v.extend(0..1 << 20);
        assert_eq!(v[12345], 12345);
        let small: Vec<u8> = huge_page_vec(10);
        assert!(small.capacity() >= 10);
    }
}
