//! Progress reporting. The library draws nothing: long operations report to an
//! [`Observer`] supplied by the caller (the command line draws bars, the C++ API calls a
//! callback, tests pass [`Silent`]). Calls may come from several worker threads at once.

/// Receives the progress of a long operation, stage by stage (`"shapes"`, `"pairs"`,
/// `"eval"`, …). Stages may overlap.
pub trait Observer: Sync {
    /// A stage of `total` items begins.
    fn begin(&self, _stage: &str, _total: usize) {}
    /// One item of `stage` (a shape or pair name) is finished.
    fn advance(&self, _stage: &str, _item: &str) {}
    /// The stage is over (possibly with fewer items than announced).
    fn end(&self, _stage: &str) {}
}

/// Reports nothing.
pub struct Silent;

impl Observer for Silent {}
