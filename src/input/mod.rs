//! Input sources: the Leap/Ultraleap WebSocket client, captures and their replay, the
//! SpaceMouse over HID, the mouse fallback's maths, `--source` specs and the input stage
//! (selection, filter, mapping). Produces plain core `HandSample`s / `HandFrame`s.
//! Must not touch: GPU, windows, the editor's document, take files.

pub mod capture;
pub mod channel;
pub mod leap;
pub mod mouse;
pub mod pipeline;
pub mod replay;
pub mod source;
pub mod spacemouse;
pub mod xr_runtime;
