//! The payload decoder on arbitrary bytes under any kind.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| cell_protocol::fuzzing::payload(data));
