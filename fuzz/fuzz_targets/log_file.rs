//! Fuzz target: the plain-text log parser must return a track or an error, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(track) = airpuppet::io::log::parse(text, "fuzz.log") {
            let mut out = Vec::new();
            airpuppet::io::log::write(&track, &mut out).expect("write to memory");
            let again = String::from_utf8(out).expect("logs are text");
            airpuppet::io::log::parse(&again, "again.log").expect("re-parse");
        }
    }
});
