//! The document being edited (take, selection, undo history) and the commands that call core edits.
//! Must not touch: GPU, windows, files (callers pass loaded takes in and save them out).

pub mod document;
pub mod recording;
