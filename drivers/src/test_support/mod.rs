//! What the test suites of this crate and the server share (feature `test-support`, and
//! this crate's own tests): the fuzz targets' settings, and mutations of valid documents
//! for the file parsers' targets.

pub mod fuzz;
pub mod mutate;
