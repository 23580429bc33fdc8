#![no_main]
//! See `lipmpc::fuzzing::solver_stage_data` for the property checked.
libfuzzer_sys::fuzz_target!(|data: &[u8]| lipmpc::fuzzing::solver_stage_data(data).map(drop).unwrap_or_else(|v| panic!("{v}")));
