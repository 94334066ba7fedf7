//! The editing session shared by every front end (desktop window, VR, headless `record`):
//! the document (take, selection, history), playback, recordings, grabs, and the effects the
//! caller carries out. Must not touch: the GPU, windows, files or a clock (callers pass loaded
//! takes in, save them out, and give every call its time).

pub mod capture;
pub mod document;
pub mod follow;
pub mod hands;
pub mod layers;
pub mod motion;
pub mod path_drag;
pub mod recording;
pub mod session;

pub use session::{Command, Effect, Input, Session, SessionOptions};
