//! Integration tests of weldcheck-record: one test binary, a small harness in `util.rs`.

mod util;

mod errors;
mod field;
mod files;
mod fuzz;
mod hardening;
mod quirks;
mod roundtrip;
