//! The bincode decoder of `ddgame show` allocates no more than a result file can justify.
//!
//! bincode allocates a string at its claimed length before reading it; the decoding limit follows
//! the payload's size, so a corrupt length prefix in a tiny file is refused without the
//! allocation. This test binary installs a global allocator that records the largest single
//! allocation of the current thread (a const-initialized thread-local `Cell`, which never
//! allocates itself), so other test threads do not interfere.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use ddgame_cli::output::{bincode_kind, from_bincode, to_bincode, MAGIC};

struct LargestAllocation;

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

fn record(size: usize) {
    // `try_with` fails only during thread teardown; nothing to record then.
    let _ = LARGEST.try_with(|c| c.set(c.get().max(size)));
}

unsafe impl GlobalAlloc for LargestAllocation {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: LargestAllocation = LargestAllocation;

/// Largest allocation made by `f` on this thread.
fn largest_allocation_of<R>(f: impl FnOnce() -> R) -> (R, usize) {
    LARGEST.with(|c| c.set(0));
    let r = f();
    (r, LARGEST.with(Cell::get))
}

/// bincode's varint for a u32 length: the 0xFC marker and four little-endian bytes.
fn claimed_length(len: u32) -> Vec<u8> {
    let mut v = vec![0xFC];
    v.extend(len.to_le_bytes());
    v
}

/// Claimed lengths just under the global limit of 2^30 bytes.
const HUGE: u32 = (1 << 30) - 64;

#[test]
fn a_huge_kind_length_in_a_tiny_file_is_refused_without_allocating_it() {
    let mut file = MAGIC.to_vec();
    file.extend(claimed_length(HUGE));
    file.extend(b"solve");
    assert_eq!(file.len(), 18);
    let (result, largest) = largest_allocation_of(|| bincode_kind(&file));
    let err = result.expect_err("a claimed 1 GiB kind in 18 bytes");
    assert!(
        err.message
            .contains("corrupt result header: a length prefix claims more than the 10 bytes"),
        "{}",
        err.message
    );
    assert!(largest < 1 << 16, "largest allocation {largest} bytes");
}

#[test]
fn a_huge_string_length_in_a_payload_is_refused_without_allocating_it() {
    let mut payload = claimed_length(HUGE);
    payload.extend([b'x'; 100]);
    let (result, largest) = largest_allocation_of(|| from_bincode::<String>(&payload));
    let err = result.expect_err("a claimed 1 GiB string in 105 bytes");
    assert!(
        err.message
            .contains("corrupt result: a length prefix claims more"),
        "{}",
        err.message
    );
    assert!(largest < 1 << 16, "largest allocation {largest} bytes");
}

#[test]
fn legitimate_results_fit_the_size_following_limit() {
    // The densest claims per wire byte in the result types: small integers (1 wire byte, 8
    // claimed), options of them, and strings of every size around the limit's tiers.
    let small: Vec<usize> = (0..100_000).map(|i| i % 7).collect();
    let file = to_bincode("sizes", &small).unwrap();
    let (kind, payload) = bincode_kind(&file).unwrap();
    assert_eq!(kind, "sizes");
    assert_eq!(from_bincode::<Vec<usize>>(payload).unwrap(), small);

    let options: Vec<Option<u64>> = (0..50_000).map(|i| (i % 3 != 0).then_some(i)).collect();
    let file = to_bincode("options", &options).unwrap();
    let (_, payload) = bincode_kind(&file).unwrap();
    assert_eq!(from_bincode::<Vec<Option<u64>>>(payload).unwrap(), options);

    for len in [0, 1, 255, 4096, 65_537, 1 << 20] {
        let text = "e".repeat(len);
        let file = to_bincode("text", &text).unwrap();
        let (_, payload) = bincode_kind(&file).unwrap();
        assert_eq!(
            from_bincode::<String>(payload).unwrap(),
            text,
            "length {len}"
        );
    }
}
