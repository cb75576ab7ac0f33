//! Counts the native module's heap allocations, so the package's tests can check that
//! stepping a vector env allocates nothing on the Rust side. Python's own allocations
//! (numpy's, the interpreter's) do not come through here.

use pyo3::prelude::*;
use quadseek_sim::alloc_count::Counting;

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations the native module has made so far.
#[pyfunction]
pub fn allocations() -> u64 {
    quadseek_sim::alloc_count::allocations()
}
