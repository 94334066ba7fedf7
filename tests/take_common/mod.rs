//! Checks of saved takes that the end-to-end tests of the desktop editor and of VR share: what
//! a recording into a new additive layer must leave. Must not run anything: it reads takes.

use airpuppet::core::layer::LayerMode;
use airpuppet::core::{Effector, Take, Track};

/// Asserts that `saved` kept every base track of `base` key for key and holds one additive
/// layer whose right-hand offsets start near zero (the effector continued from where the
/// motion below had it); those offsets.
pub fn right_hand_offsets_of_a_new_additive_layer<'a>(saved: &'a Take, base: &Take) -> &'a Track {
    for e in Effector::ALL {
        assert_eq!(
            saved.track(e).map(Track::keys),
            base.track(e).map(Track::keys),
            "the base of {e} is untouched"
        );
    }
    let layers = saved.layers();
    assert_eq!(layers.len(), 1, "one layer");
    assert_eq!(layers[0].mode, LayerMode::Additive);
    let offsets = layers[0]
        .track(Effector::RightHand)
        .expect("the layer holds the recording");
    let first = offsets.keys()[0].pos;
    assert!(first.length() < 0.03, "first offset {first:?}");
    offsets
}
