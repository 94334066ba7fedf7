//! Real tracking data through the input pipeline: captures shaped like a real tracker's (74–113
//! frames/s, two hands, the followed hand lost twice and found again under new ids), read from
//! files as `replay:` reads them, and the commands that follow one hand (`stream filter`,
//! `record`).

mod input_common;
use input_common::{self as common, csv_rows, record, stream_filter, succeeded, CapturedHand};

use std::path::Path;

use airpuppet::core::filter::FilterParams;
use airpuppet::core::hand::{Handedness, SceneMapping};
use airpuppet::core::Effector;
use airpuppet::input::capture::CaptureReader;
use airpuppet::input::pipeline::{HandPipeline, Tracking, LOSS_AFTER};

/// The two losses of the right hand: (start, end) in seconds.
const LOSSES: [(f64, f64); 2] = [(2.0, 2.36), (4.0, 4.88)];

/// Six seconds: the right hand (first seen, alone) sweeping on the right; from 0.5 s the left
/// hand 420 mm to its left (2.5 m in the scene) stays in view to the end; the right hand is
/// lost twice and comes back under a new id each time, the second time 150 mm higher.
fn write_two_losses(path: &Path) {
    let mut frames = Vec::new();
    for t in common::tracker_times(10.0, 6.0) {
        let s = t - 10.0;
        let mut hands = Vec::new();
        if s >= 0.5 {
            hands.push(CapturedHand::left(11, [-300.0, 230.0, 0.0]));
        }
        let lost = LOSSES.iter().any(|(a, b)| s >= *a && s < *b);
        if !lost {
            let (id, lift) = if s < LOSSES[0].0 {
                (10, 0.0)
            } else if s < LOSSES[1].0 {
                (12, 0.0)
            } else {
                (13, 150.0)
            };
            let palm = [
                120.0 + 60.0 * s.sin(),
                250.0 + lift + 40.0 * (1.3 * s).cos(),
                -10.0,
            ];
            hands.push(CapturedHand::right(id, palm));
        }
        frames.push((t, hands));
    }
    common::write_hands_capture(path, &frames);
}

#[test]
fn the_followed_hand_is_held_to_its_side_through_two_losses_in_a_capture() {
    let (_dir, cap) = two_losses();
    let mapping = SceneMapping::default();
    let mut reader = CaptureReader::open(&cap, mapping).unwrap();
    let mut p = HandPipeline::new(None, Some(FilterParams::default()), mapping);
    let mut returns = Vec::new();
    let mut lost_since = Vec::new();
    let mut previous: Option<f64> = None;
    while let Some(frame) = reader.next_frame().unwrap() {
        let s = frame.t - 10.0;
        match p.track(&frame) {
            Tracking::Hand { sample, returned } => {
                assert_eq!(sample.handedness, Handedness::Right, "at {s}");
                assert!(
                    sample.palm_source.x > 0.0,
                    "at {s}: {:?}",
                    sample.palm_source
                );
                if returned {
                    // The filter starts over on the returning hand.
                    assert_eq!(Some(sample.palm_source), p.raw().map(|r| r.palm_source));
                    returns.push((s, sample.id, sample.t - previous.unwrap()));
                }
                previous = Some(sample.t);
            }
            Tracking::Missing { t, since, lost } => {
                assert!(
                    LOSSES.iter().any(|(a, b)| s >= *a && s < *b),
                    "missing at {s}"
                );
                assert_eq!(Some(since), previous);
                assert_eq!(lost, t - since > LOSS_AFTER);
                if lost && lost_since.last() != Some(&since) {
                    lost_since.push(since);
                }
            }
            Tracking::Nothing => panic!("at {s}: the right hand is in the first frame"),
        }
    }
    assert_eq!(lost_since.len(), 2, "both losses are reported as lost");
    assert_eq!(returns.len(), 2, "{returns:?}");
    for ((at, id, gap), ((a, b), want_id)) in returns.iter().zip(LOSSES.iter().zip([12, 13])) {
        assert_eq!(*id, want_id);
        assert!(*at >= *b && *at < b + 0.014, "returned at {at}");
        assert!(*gap > b - a && *gap < b - a + 0.03, "gap {gap}");
    }
}

/// A temporary folder holding the capture of [`write_two_losses`].
fn two_losses() -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("two_losses.jsonl");
    write_two_losses(&cap);
    (dir, cap)
}

/// `record` of the right hand from the capture of [`write_two_losses`], asserted to
/// succeed: the recorded track and stderr.
fn record_right_hand() -> (airpuppet::core::Track, String) {
    let (dir, cap) = two_losses();
    let take = dir.path().join("t.take.json");
    let err = succeeded(&record(&common::replay(&cap), "right_hand", &take, ""));
    let t = airpuppet::io::take_file::load(&take).unwrap();
    (t.track(Effector::RightHand).unwrap().clone(), err)
}

#[test]
fn stream_filter_follows_the_side_and_reports_the_losses() {
    let (dir, cap) = two_losses();
    let csv = dir.path().join("f.csv");
    let err = succeeded(&stream_filter(&cap, &csv, ""));
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows = csv_rows(&text);
    assert!(rows.len() > 400, "{} rows", rows.len());
    for r in &rows {
        let in_loss = LOSSES.iter().any(|(a, b)| r[0] >= *a && r[0] < *b);
        assert!(!in_loss, "a row during a loss: {r:?}");
        assert!(r[1] > 0.0 && r[4] > 0.0, "the left hand: {r:?}");
    }
    let line = err
        .lines()
        .find(|l| l.contains("the right hand was lost 2 time(s)"))
        .unwrap_or_else(|| panic!("{err}"));
    // "at A s for L s" per loss: A the last sample before it, L until the first after it.
    let printed: Vec<(f64, f64)> = line
        .split("at ")
        .skip(1)
        .map(|x| {
            let w: Vec<&str> = x.split(' ').collect();
            (w[0].parse().unwrap(), w[3].parse().unwrap())
        })
        .collect();
    assert_eq!(printed.len(), 2, "{line}");
    for ((at, len), (a, b)) in printed.into_iter().zip(LOSSES) {
        assert!(at < a && at > a - 0.014, "{line}");
        assert!(len > b - a && len < b - a + 0.03, "{line}");
    }
}

#[test]
fn record_without_a_side_never_follows_the_other_hand() {
    let (track, _) = record_right_hand();
    // The right hand is at x = 0.36..1.08 m in the scene, the left at -1.8 m.
    for k in track.keys() {
        assert!(
            k.pos.x > 0.3,
            "key at {} follows the left hand: {}",
            k.t,
            k.pos
        );
    }
    assert!(track.end_time() > 5.9, "to the end of the capture");
}

/// Through a loss the recorded effector holds where the hand was lost (no glide to where it
/// comes back), and continues from there with the returning hand's motion, without a jump.
#[test]
fn record_holds_through_a_loss_and_continues_without_a_jump() {
    let (track, err) = record_right_hand();
    assert!(err.contains("hand lost"), "record says when: {err}");
    // Times of the recording start at the first frame (source time 10 s).
    for (a, b) in LOSSES {
        let held = track.sample(a - 0.02).0;
        // Inside the gap (past the 0.1 s that makes it a loss) the track holds.
        let mut u = a + 0.12;
        while u < b {
            let p = track.sample(u).0;
            assert!(
                (p - held).length() < 0.012,
                "at {u:.3} s the effector moved {:.4} m during the loss",
                (p - held).length()
            );
            u += 0.05;
        }
        // Back: no jump at the return, though the hand came back elsewhere (and 0.9 m
        // higher in the scene after the second loss).
        let before = track.sample(b - 0.01).0;
        let after = track.sample(b + 0.03).0;
        assert!(
            (after - before).length() < 0.05,
            "jump of {:.3} m at the return at {b} s",
            (after - before).length()
        );
    }
    // Without the clutch, the second loss would glide 0.9 m up towards the returning hand.
    let end = track.sample(5.9).0;
    let start = track.sample(1.9).0;
    assert!((end.y - start.y).abs() < 0.5, "{start} -> {end}");
}
