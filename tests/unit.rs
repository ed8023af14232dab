//! Fast correctness tests of the whole pipeline (run by `.ci/run`).
mod unit_tests;

/// The allocator of the test binary: the system's, counting the allocations each thread
/// makes (`unit::storage::a_step_allocates_nothing` reads the count).
pub mod counting {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    thread_local! {
        static COUNT: Cell<u64> = const { Cell::new(0) };
    }

    /// Allocations made by the calling thread so far.
    pub fn allocations() -> u64 {
        COUNT.with(|c| c.get())
    }

    pub struct Counting;

    // SAFETY: forwards to the system allocator; the counter is a const-initialised
    // thread-local Cell (no allocation, no lock).
    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
            System.alloc(layout)
        }
        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            System.dealloc(ptr, layout)
        }
        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
            System.realloc(ptr, layout, new_size)
        }
    }

    #[global_allocator]
    static GLOBAL: Counting = Counting;
}
