//! The `_into` / `_with_stack` routines and a sized [`Pinv`] allocate nothing
//! per call.
//!
//! This test binary installs a global allocator that counts allocations made
//! by the current thread (a const-initialized thread-local `Cell`, which
//! itself never allocates), so other test threads do not interfere.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::{low_rank, rng};
use ddgame_pinv::{
    numerical_rank_scratch, numerical_rank_with_stack, pinv_into, pinv_scratch,
    singular_values_into, singular_values_scratch, Pinv, Tolerance,
};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::{Mat, Par};

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    // `try_with` fails only during thread teardown; nothing to count then.
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCS.with(Cell::get)
}

#[test]
fn into_routines_do_not_allocate() {
    // The counter sees this thread's allocations.
    let c0 = allocations();
    drop(std::hint::black_box(vec![0u8; 64]));
    assert_eq!(allocations(), c0 + 1);

    let par = Par::Seq;
    let shapes = [(12, 7), (7, 12), (30, 5), (5, 30), (9, 9), (0, 4), (16, 16)];
    let mut g = rng(3);
    // Inputs, outputs and scratch all made up front.
    let inputs: Vec<Mat<f64>> = shapes
        .iter()
        .enumerate()
        .map(|(i, &(m, n))| low_rank(m, n, (i % 3 + 1).min(m.min(n)), &mut g))
        .collect();
    // Also a badly scaled input, which goes through the scaled copy.
    let tiny = Mat::from_fn(10, 6, |i, j| inputs[0][(i, j)] * 1e-200);
    let inputs: Vec<Mat<f64>> = inputs.into_iter().chain([tiny]).collect();
    let mut outs: Vec<Mat<f64>> = inputs
        .iter()
        .map(|a| Mat::zeros(a.ncols(), a.nrows()))
        .collect();
    let mut svals: Vec<Vec<f64>> = inputs
        .iter()
        .map(|a| vec![0.0; a.nrows().min(a.ncols())])
        .collect();
    let req = StackReq::any_of(
        &inputs
            .iter()
            .flat_map(|a| {
                let (m, n) = a.shape();
                [
                    pinv_scratch(m, n, par),
                    singular_values_scratch(m, n, par),
                    numerical_rank_scratch(m, n, par),
                ]
            })
            .collect::<Vec<_>>(),
    );
    let mut buf = MemBuffer::new(req);
    let stack = MemStack::new(&mut buf);
    let mut ws = Pinv::new(30, 30, par);

    let mut run = |stack: &mut MemStack| {
        let mut ranks = 0;
        for ((a, out), s) in inputs.iter().zip(outs.iter_mut()).zip(svals.iter_mut()) {
            ranks += pinv_into(out.as_mut(), a.as_ref(), Tolerance::Default, par, stack)
                .unwrap()
                .rank;
            singular_values_into(a.as_ref(), s, par, stack).unwrap();
            ranks += numerical_rank_with_stack(a.as_ref(), Tolerance::Relative(1e-10), par, stack)
                .unwrap()
                .rank;
            ranks += ws
                .pinv_into(out.as_mut(), a.as_ref(), Tolerance::Default)
                .unwrap()
                .rank;
            ranks += ws
                .numerical_rank(a.as_ref(), Tolerance::Default)
                .unwrap()
                .rank;
            ws.singular_values_into(a.as_ref(), s).unwrap();
        }
        ranks
    };

    // faer's matmul allocates on its first call in a thread: warm up once.
    let expected = run(stack);
    let before = allocations();
    for _ in 0..20 {
        assert_eq!(run(stack), expected);
    }
    assert_eq!(allocations() - before, 0);
}
