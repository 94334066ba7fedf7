//! The OpenXR session lifecycle as an explicit state machine: which session states were seen,
//! when to begin / end the session and when to leave. Must not touch: OpenXR handles or
//! calls, the GPU or the clock (std only; the frame loop feeds in the events it polls and
//! performs the returned [`Step`]).
#![forbid(unsafe_code)]

/// `XrSessionState`, without the runtime's types.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SessionState {
    Unknown,
    Idle,
    Ready,
    Synchronized,
    Visible,
    Focused,
    Stopping,
    LossPending,
    Exiting,
}

impl SessionState {
    /// The OpenXR enum name without its `XR_SESSION_STATE_` prefix (`IDLE`, `READY`, ...).
    pub fn name(self) -> &'static str {
        match self {
            SessionState::Unknown => "UNKNOWN",
            SessionState::Idle => "IDLE",
            SessionState::Ready => "READY",
            SessionState::Synchronized => "SYNCHRONIZED",
            SessionState::Visible => "VISIBLE",
            SessionState::Focused => "FOCUSED",
            SessionState::Stopping => "STOPPING",
            SessionState::LossPending => "LOSS_PENDING",
            SessionState::Exiting => "EXITING",
        }
    }

    /// From the raw `XrSessionState` value (1 = IDLE ... 8 = EXITING); any other value,
    /// including a future one, is `Unknown`.
    pub fn from_raw(value: i32) -> SessionState {
        match value {
            1 => SessionState::Idle,
            2 => SessionState::Ready,
            3 => SessionState::Synchronized,
            4 => SessionState::Visible,
            5 => SessionState::Focused,
            6 => SessionState::Stopping,
            7 => SessionState::LossPending,
            8 => SessionState::Exiting,
            _ => SessionState::Unknown,
        }
    }
}

/// What the frame loop must do after an event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    None,
    /// Call `xrBeginSession`; frames are waited, begun and ended from now on.
    Begin,
    /// Call `xrEndSession`; no more frames.
    End,
    /// Leave the frame loop and destroy the session (`lost`: the session or instance is gone,
    /// so the exit is an error to report, not a normal end).
    Exit {
        lost: bool,
    },
}

/// The session lifecycle: fed every `XrEventDataSessionStateChanged` (and instance loss),
/// answers with the [`Step`] to perform, and keeps the states reached for the exit summary.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Lifecycle {
    running: bool,
    exit: bool,
    lost: bool,
    exit_requested: bool,
    states: Vec<SessionState>,
}

impl Lifecycle {
    pub fn new() -> Lifecycle {
        Lifecycle::default()
    }

    /// The session reached `s`. READY begins the session (unless it runs already or the
    /// application already decided to exit), STOPPING ends a running one, EXITING and
    /// LOSS_PENDING exit (the latter as lost); every other state is no step. `s` is recorded
    /// unless it repeats the last recorded state.
    pub fn on_state(&mut self, s: SessionState) -> Step {
        if self.states.last() != Some(&s) {
            self.states.push(s);
        }
        match s {
            SessionState::Ready if !self.running && !self.exit => {
                self.running = true;
                Step::Begin
            }
            SessionState::Stopping if self.running => {
                self.running = false;
                Step::End
            }
            SessionState::Exiting => self.exit_now(false),
            SessionState::LossPending => self.exit_now(true),
            _ => Step::None,
        }
    }

    /// `XrEventDataInstanceLossPending` (or `XR_ERROR_INSTANCE_LOST`): exit as lost.
    pub fn on_instance_loss(&mut self) -> Step {
        self.exit_now(true)
    }

    fn exit_now(&mut self, lost: bool) -> Step {
        self.running = false;
        self.exit = true;
        self.lost |= lost;
        Step::Exit { lost }
    }

    /// Whether the session runs (between a `Begin` and an `End`): frames must be waited,
    /// begun and ended.
    pub fn running(&self) -> bool {
        self.running
    }

    /// Whether the frame loop must stop.
    pub fn should_exit(&self) -> bool {
        self.exit
    }

    /// Whether the exit came from a lost session or instance.
    pub fn lost(&self) -> bool {
        self.lost
    }

    /// The application wants to leave (Ctrl-C, `--exit-after`, the window closed). `true`:
    /// call `xrRequestExitSession` now and keep running frames until the runtime stops the
    /// session; only once, and only while running. `false` when there is nothing to ask:
    /// before the session runs (or after it stopped) the exit is marked and the caller
    /// leaves directly; a second request while the first is pending changes nothing.
    pub fn request_exit(&mut self) -> bool {
        if !self.running {
            self.exit = true;
            return false;
        }
        let first = !self.exit_requested;
        self.exit_requested = true;
        first
    }

    /// Every state reached, in order, consecutive repeats collapsed.
    pub fn states(&self) -> &[SessionState] {
        &self.states
    }

    /// One line for the log at exit, e.g.
    /// `vr: 540 frames submitted; states IDLE READY SYNCHRONIZED VISIBLE FOCUSED STOPPING IDLE EXITING`.
    pub fn summary(&self, frames: u64) -> String {
        let mut line = format!("vr: {frames} frames submitted; states");
        if self.states.is_empty() {
            line.push_str(" (none)");
        }
        for s in &self.states {
            line.push(' ');
            line.push_str(s.name());
        }
        line
    }
}

#[cfg(test)]
mod tests {
    use super::SessionState::*;
    use super::*;

    fn feed(l: &mut Lifecycle, states: &[SessionState]) -> Vec<Step> {
        states.iter().map(|&s| l.on_state(s)).collect()
    }

    #[test]
    fn normal_session_begins_runs_stops_and_exits() {
        let mut l = Lifecycle::new();
        assert!(!l.running() && !l.should_exit());
        let steps = feed(&mut l, &[Idle, Ready, Synchronized, Visible, Focused]);
        assert_eq!(
            steps,
            [Step::None, Step::Begin, Step::None, Step::None, Step::None]
        );
        assert!(l.running());
        assert!(l.request_exit(), "running: ask the runtime");
        assert!(
            l.running() && !l.should_exit(),
            "frames go on until STOPPING"
        );
        let steps = feed(&mut l, &[Visible, Synchronized, Stopping]);
        assert_eq!(steps, [Step::None, Step::None, Step::End]);
        assert!(!l.running() && !l.should_exit());
        let steps = feed(&mut l, &[Idle, Exiting]);
        assert_eq!(steps, [Step::None, Step::Exit { lost: false }]);
        assert!(l.should_exit() && !l.lost());
        assert_eq!(
            l.states(),
            [
                Idle,
                Ready,
                Synchronized,
                Visible,
                Focused,
                Visible,
                Synchronized,
                Stopping,
                Idle,
                Exiting
            ]
        );
        assert_eq!(
            l.summary(540),
            "vr: 540 frames submitted; states IDLE READY SYNCHRONIZED VISIBLE FOCUSED \
             VISIBLE SYNCHRONIZED STOPPING IDLE EXITING"
        );
    }

    #[test]
    fn runtime_initiated_stop_ends_without_a_request() {
        let mut l = Lifecycle::new();
        feed(&mut l, &[Idle, Ready, Synchronized, Visible, Focused]);
        assert_eq!(l.on_state(Stopping), Step::End);
        assert!(!l.running() && !l.should_exit());
        assert_eq!(l.on_state(Stopping), Step::None, "already ended");
        // The runtime may start it again.
        assert_eq!(l.on_state(Idle), Step::None);
        assert_eq!(l.on_state(Ready), Step::Begin);
        assert!(l.running());
        assert_eq!(l.on_state(Ready), Step::None, "already running");
        assert_eq!(
            l.states(),
            [
                Idle,
                Ready,
                Synchronized,
                Visible,
                Focused,
                Stopping,
                Idle,
                Ready
            ]
        );
    }

    #[test]
    fn loss_exits_as_lost() {
        let mut l = Lifecycle::new();
        feed(&mut l, &[Idle, Ready, Synchronized]);
        assert_eq!(l.on_state(LossPending), Step::Exit { lost: true });
        assert!(l.should_exit() && l.lost() && !l.running());
        assert!(!l.request_exit(), "nothing to ask a lost session");

        let mut l = Lifecycle::new();
        feed(&mut l, &[Idle, Ready]);
        assert_eq!(l.on_instance_loss(), Step::Exit { lost: true });
        assert!(l.should_exit() && l.lost() && !l.running());
        assert_eq!(
            l.states(),
            [Idle, Ready],
            "instance loss is not a session state"
        );
    }

    #[test]
    fn exit_requested_before_ready_leaves_directly() {
        let mut l = Lifecycle::new();
        assert_eq!(l.on_state(Idle), Step::None);
        assert!(!l.request_exit(), "not running: the caller exits itself");
        assert!(l.should_exit() && !l.lost());
        assert_eq!(l.on_state(Ready), Step::None, "no begin once leaving");
        assert!(!l.running());
    }

    #[test]
    fn a_second_request_asks_nothing() {
        let mut l = Lifecycle::new();
        feed(&mut l, &[Idle, Ready]);
        assert!(l.request_exit());
        assert!(!l.request_exit());
        assert!(!l.request_exit());
        assert!(l.running() && !l.should_exit());
        assert_eq!(l.on_state(Stopping), Step::End);
        assert!(!l.request_exit(), "after STOPPING: leave directly");
        assert!(l.should_exit());
    }

    #[test]
    fn unknown_is_recorded_but_gives_no_step() {
        let mut l = Lifecycle::new();
        assert_eq!(l.on_state(Unknown), Step::None);
        assert_eq!(l.on_state(Unknown), Step::None);
        assert!(!l.running() && !l.should_exit());
        assert_eq!(l.states(), [Unknown]);
        assert_eq!(l.summary(0), "vr: 0 frames submitted; states UNKNOWN");
        assert_eq!(
            Lifecycle::new().summary(3),
            "vr: 3 frames submitted; states (none)"
        );
    }

    #[test]
    fn raw_values_and_names_round_trip() {
        let all = [
            Unknown,
            Idle,
            Ready,
            Synchronized,
            Visible,
            Focused,
            Stopping,
            LossPending,
            Exiting,
        ];
        // Reference: the variant's name in upper snake case.
        let upper_snake = |camel: String| {
            let mut out = String::new();
            for (i, c) in camel.chars().enumerate() {
                if c.is_uppercase() && i > 0 {
                    out.push('_');
                }
                out.push(c.to_ascii_uppercase());
            }
            out
        };
        for (raw, s) in all.iter().enumerate() {
            assert_eq!(SessionState::from_raw(raw as i32), *s);
            assert_eq!(s.name(), upper_snake(format!("{s:?}")));
        }
        assert_eq!(SessionState::from_raw(9), Unknown);
        assert_eq!(SessionState::from_raw(-1), Unknown);
        assert_eq!(SessionState::from_raw(0x7FFF_FFFF), Unknown);
    }
}
