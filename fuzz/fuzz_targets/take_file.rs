//! Fuzz target: the take file parser must return a value or an error, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(take) = airpuppet::io::take_file::parse(data, "fuzz.take.json") {
        // What parses must also write and parse back to the same take.
        let mut out = Vec::new();
        airpuppet::io::take_file::write(&take, &mut out).expect("write to memory");
        let back = airpuppet::io::take_file::parse(&out, "again.take.json").expect("re-parse");
        assert_eq!(back, take);
    }
});
