//! The six control effectors of a character and their names; owns nothing else.

use std::fmt;

/// A control effector of the rig, in the fixed order used by Tab and by files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Effector {
    LeftHand,
    RightHand,
    LeftFoot,
    RightFoot,
    /// A look-at target the head aims at.
    Head,
    /// The body's position and facing.
    Root,
}

impl Effector {
    /// Every effector, in Tab order.
    pub const ALL: [Effector; 6] = [
        Effector::LeftHand,
        Effector::RightHand,
        Effector::LeftFoot,
        Effector::RightFoot,
        Effector::Head,
        Effector::Root,
    ];

    /// The name used on the command line and in files (`left_hand` …).
    pub fn name(self) -> &'static str {
        match self {
            Effector::LeftHand => "left_hand",
            Effector::RightHand => "right_hand",
            Effector::LeftFoot => "left_foot",
            Effector::RightFoot => "right_foot",
            Effector::Head => "head",
            Effector::Root => "root",
        }
    }

    /// Parses a name as written by [`Effector::name`].
    pub fn from_name(name: &str) -> Option<Effector> {
        Effector::ALL.into_iter().find(|e| e.name() == name)
    }

    /// Index in [`Effector::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The effector on the other side of the body (head and root are their own mirror).
    pub fn mirrored(self) -> Effector {
        match self {
            Effector::LeftHand => Effector::RightHand,
            Effector::RightHand => Effector::LeftHand,
            Effector::LeftFoot => Effector::RightFoot,
            Effector::RightFoot => Effector::LeftFoot,
            other => other,
        }
    }

    /// The next effector in Tab order, wrapping around.
    pub fn next(self) -> Effector {
        Effector::ALL[(self.index() + 1) % Effector::ALL.len()]
    }

    /// All names joined by ", " (for error messages).
    pub fn all_names() -> String {
        Effector::ALL.map(Effector::name).join(", ")
    }
}

impl fmt::Display for Effector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_mirror_is_an_involution() {
        for e in Effector::ALL {
            assert_eq!(Effector::from_name(e.name()), Some(e));
            assert_eq!(e.mirrored().mirrored(), e);
        }
        assert_eq!(Effector::from_name("left_elbow"), None);
        assert_eq!(Effector::LeftHand.mirrored(), Effector::RightHand);
        assert_eq!(Effector::Root.next(), Effector::LeftHand);
    }
}
