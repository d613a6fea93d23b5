//! The passes: the loops over the data layout (struct-of-arrays spheres, cells as runs of
//! spheres, the neighbour half list), and the only code that knows half lists and blocks.
//! Each applies laws from `crate::laws` and splits its work by [`crate::parallel::Execution`];
//! each output element is computed from the inputs alone, so the results do not depend on the
//! number of threads (decision 0005).

pub mod cells;
pub mod drift;
pub mod pairs;
