//! What the test suites of this crate and the server share (feature `test-support`, and
//! this crate's own tests): the fuzz targets' settings.

pub mod fuzz;
