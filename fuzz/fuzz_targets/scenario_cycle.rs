#![no_main]
//! See `lipmpc::fuzzing::scenario_cycle` for the property checked.
libfuzzer_sys::fuzz_target!(|data: &[u8]| lipmpc::fuzzing::scenario_cycle(data).map(drop).unwrap_or_else(|v| panic!("{v}")));
