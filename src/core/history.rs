//! Undo/redo history of snapshots with labels. Generic and pure; the editor stores takes in
//! it (cheap: tracks are shared, so a snapshot costs only the tracks an edit replaced).

use std::collections::VecDeque;

/// Default number of undo levels kept.
pub const DEFAULT_LEVELS: usize = 200;

/// Snapshots before each edit (undo) and after each undone edit (redo).
#[derive(Clone, Debug)]
pub struct History<T> {
    undo: VecDeque<(String, T)>,
    redo: Vec<(String, T)>,
    levels: usize,
}

impl<T> Default for History<T> {
    fn default() -> Self {
        History::new(DEFAULT_LEVELS)
    }
}

impl<T> History<T> {
    /// A history keeping at most `levels` undo steps (at least 1).
    pub fn new(levels: usize) -> History<T> {
        History {
            undo: VecDeque::new(),
            redo: Vec::new(),
            levels: levels.max(1),
        }
    }

    /// Records that `label` is about to change the state from `before`. Clears redo.
    pub fn record(&mut self, label: impl Into<String>, before: T) {
        self.redo.clear();
        self.undo.push_back((label.into(), before));
        while self.undo.len() > self.levels {
            self.undo.pop_front();
        }
    }

    /// Steps back: gives the state before the last edit, keeping `current` for redo.
    pub fn undo(&mut self, current: T) -> Result<(String, T), T> {
        match self.undo.pop_back() {
            Some((label, before)) => {
                self.redo.push((label.clone(), current));
                Ok((label, before))
            }
            None => Err(current),
        }
    }

    /// Steps forward again: gives the state after the last undone edit.
    pub fn redo(&mut self, current: T) -> Result<(String, T), T> {
        match self.redo.pop() {
            Some((label, after)) => {
                self.undo.push_back((label.clone(), current));
                Ok((label, after))
            }
            None => Err(current),
        }
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Label of the edit that undo would revert.
    pub fn undo_label(&self) -> Option<&str> {
        self.undo.back().map(|(l, _)| l.as_str())
    }

    pub fn redo_label(&self) -> Option<&str> {
        self.redo.last().map(|(l, _)| l.as_str())
    }

    pub fn undo_len(&self) -> usize {
        self.undo.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undo_redo_walk_back_and_forth_and_new_edits_clear_redo() {
        let mut h = History::new(150);
        let mut state = 0;
        for i in 1..=120 {
            h.record(format!("set {i}"), state);
            state = i;
        }
        for want in (0..120).rev() {
            let (_, s) = h.undo(state).unwrap();
            state = s;
            assert_eq!(state, want);
        }
        assert!(h.undo(state).is_err());
        let (label, s) = h.redo(state).unwrap();
        assert_eq!((label.as_str(), s), ("set 1", 1));
        h.record("branch", s);
        assert!(!h.can_redo());
    }

    #[test]
    fn oldest_levels_fall_off() {
        let mut h = History::new(3);
        for i in 0..5 {
            h.record("e", i);
        }
        assert_eq!(h.undo_len(), 3);
        let (_, s) = h.undo(99).unwrap();
        assert_eq!(s, 4);
    }
}
