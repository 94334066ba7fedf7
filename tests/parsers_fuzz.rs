//! In-suite fuzzing of the take and log parsers: random bytes and mutations of valid files
//! must give a value or an error, never a panic (the coverage-guided targets live in fuzz/).

use airpuppet::io::{log, take_file};
use proptest::prelude::*;

const TAKE: &str = include_str!("fixtures/take_v1.take.json");
const TAKE_V2: &str = include_str!("fixtures/take_v2.take.json");
const LOG: &str = "0, 0.1, 1.2, 0.3, 10, 20, 30\n0.0083, 0.11, 1.21, 0.31, 11, -21.5, 31\n\n0.01, 0.2, 1, 0.3, 85, 170, -179\n";

fn mutate(base: &str, edits: &[(usize, u8, u8)]) -> Vec<u8> {
    let mut b = base.as_bytes().to_vec();
    for &(pos, op, byte) in edits {
        if b.is_empty() {
            break;
        }
        let i = pos % b.len();
        match op % 4 {
            0 => b[i] = byte,
            1 => {
                b.remove(i);
            }
            2 => b.insert(i, byte),
            _ => b.truncate(i),
        }
    }
    b
}

/// Whatever parses writes and parses back identically, and evaluates to finite numbers
/// everywhere (its layers composed).
fn check_accepted(bytes: &[u8], times: &[f64]) -> Result<(), TestCaseError> {
    if let Ok(take) = take_file::parse(bytes, "m.take.json") {
        let mut out = Vec::new();
        take_file::write(&take, &mut out).unwrap();
        prop_assert_eq!(&take_file::parse(&out, "w.take.json").unwrap(), &take);
        for &t in times {
            for (p, q) in take.sample(t).into_iter().flatten() {
                prop_assert!(p.is_finite() && q.is_finite(), "at {}", t);
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn take_parser_never_panics(edits in prop::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 0..8)) {
        check_accepted(&mutate(TAKE, &edits), &[-1e300, 0.3, 1.0, 1e300])?;
    }

    #[test]
    fn take_v2_parser_never_panics(
        edits in prop::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 0..8),
        times in prop::collection::vec(-3.0f64..3.0, 8),
    ) {
        check_accepted(&mutate(TAKE_V2, &edits), &times)?;
    }

    #[test]
    fn log_parser_never_panics(edits in prop::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 0..8)) {
        let bytes = mutate(LOG, &edits);
        if let Ok(text) = String::from_utf8(bytes) {
            let _ = log::parse(&text, "m.log");
        }
    }

    #[test]
    fn random_bytes_are_refused_cleanly(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let _ = take_file::parse(&bytes, "r.take.json");
        if let Ok(text) = std::str::from_utf8(&bytes) {
            let _ = log::parse(text, "r.log");
        }
    }
}
