//! The frame receiver (reassembly + decoding) on arbitrary frame streams.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| cell_protocol::fuzzing::frames(data));
