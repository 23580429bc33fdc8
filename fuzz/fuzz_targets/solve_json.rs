#![no_main]
//! See `lipmpc::fuzzing::solve_json` for the property checked.
libfuzzer_sys::fuzz_target!(|data: &[u8]| lipmpc::fuzzing::solve_json(data).map(drop).unwrap_or_else(|v| panic!("{v}")));
