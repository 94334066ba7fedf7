//! The `AIRPUPPET_XR_HEADLESS_*` environment variables, read once per XrInstance (and for
//! xrEnumerateInstanceExtensionProperties). It only parses; it must not touch runtime state.

use std::path::PathBuf;

pub const ENV_HANDS: &str = "AIRPUPPET_XR_HEADLESS_HANDS";
pub const ENV_NO_HMD: &str = "AIRPUPPET_XR_HEADLESS_NO_HMD";
pub const ENV_SIZE: &str = "AIRPUPPET_XR_HEADLESS_SIZE";
pub const ENV_RATE: &str = "AIRPUPPET_XR_HEADLESS_RATE";
pub const ENV_EXIT_AFTER: &str = "AIRPUPPET_XR_HEADLESS_EXIT_AFTER_FRAMES";
pub const ENV_LOSE_AFTER: &str = "AIRPUPPET_XR_HEADLESS_LOSE_AFTER_FRAMES";
pub const ENV_PROFILE: &str = "AIRPUPPET_XR_HEADLESS_PROFILE";
pub const ENV_MOTION: &str = "AIRPUPPET_XR_HEADLESS_MOTION";
pub const ENV_DUMP: &str = "AIRPUPPET_XR_HEADLESS_DUMP";
pub const ENV_NOISE_MM: &str = "AIRPUPPET_XR_HEADLESS_HAND_NOISE_MM";
/// Largest hand-tracking noise accepted, millimetres.
pub const MAX_NOISE_MM: f32 = 100.0;

pub const DEFAULT_WIDTH: u32 = 320;
pub const DEFAULT_HEIGHT: u32 = 288;
pub const DEFAULT_RATE: f64 = 90.0;
/// Largest swapchain image and view size the system reports.
pub const MAX_IMAGE_SIZE: u32 = 4096;

#[derive(Clone, Debug)]
pub struct Config {
    pub hands: bool,
    pub no_hmd: bool,
    pub width: u32,
    pub height: u32,
    pub rate: f64,
    pub exit_after_frames: Option<u64>,
    pub lose_after_frames: Option<u64>,
    pub profile: Option<String>,
    pub motion: Option<PathBuf>,
    pub dump: Option<PathBuf>,
    /// Tracked hands' joints jitter by up to this much on each axis, millimetres
    /// (deterministic, per frame time and hand).
    pub hand_noise_mm: f32,
}

fn var(name: &str) -> Option<String> {
    std::env::var(name).ok().filter(|v| !v.trim().is_empty())
}

fn warn(name: &str, value: &str, fallback: &str) {
    eprintln!("xr-headless: ignoring {name}={value:?} (malformed); using {fallback}");
}

/// Parses `WxH`.
pub fn parse_size(s: &str) -> Option<(u32, u32)> {
    let (w, h) = s.trim().split_once(['x', 'X'])?;
    let w: u32 = w.trim().parse().ok()?;
    let h: u32 = h.trim().parse().ok()?;
    if w == 0 || h == 0 || w > MAX_IMAGE_SIZE || h > MAX_IMAGE_SIZE {
        return None;
    }
    Some((w, h))
}

/// Accepts `/interaction_profiles/oculus/touch_controller` or `oculus/touch_controller`.
pub fn normalize_profile(s: &str) -> String {
    let s = s.trim();
    if s.starts_with('/') {
        s.to_owned()
    } else {
        format!("/interaction_profiles/{s}")
    }
}

fn frames(name: &str) -> Option<u64> {
    let v = var(name)?;
    match v.trim().parse::<u64>() {
        Ok(n) if n > 0 => Some(n),
        _ => {
            warn(name, &v, "no limit");
            None
        }
    }
}

impl Config {
    /// Whether XR_EXT_hand_tracking is offered (everything but `…HANDS=0`).
    pub fn hands_from_env() -> bool {
        var(ENV_HANDS).is_none_or(|v| v.trim() != "0")
    }

    pub fn from_env() -> Config {
        let (width, height) = match var(ENV_SIZE) {
            None => (DEFAULT_WIDTH, DEFAULT_HEIGHT),
            Some(v) => parse_size(&v).unwrap_or_else(|| {
                warn(ENV_SIZE, &v, "320x288");
                (DEFAULT_WIDTH, DEFAULT_HEIGHT)
            }),
        };
        let rate = match var(ENV_RATE) {
            None => DEFAULT_RATE,
            Some(v) => match v.trim().parse::<f64>() {
                Ok(r) if r.is_finite() && (1.0..=1000.0).contains(&r) => r,
                _ => {
                    warn(ENV_RATE, &v, "90");
                    DEFAULT_RATE
                }
            },
        };
        Config {
            hands: Self::hands_from_env(),
            no_hmd: var(ENV_NO_HMD).is_some_and(|v| v.trim() == "1"),
            width,
            height,
            rate,
            exit_after_frames: frames(ENV_EXIT_AFTER),
            lose_after_frames: frames(ENV_LOSE_AFTER),
            profile: var(ENV_PROFILE).map(|p| normalize_profile(&p)),
            motion: var(ENV_MOTION).map(PathBuf::from),
            dump: var(ENV_DUMP).map(PathBuf::from),
            hand_noise_mm: match var(ENV_NOISE_MM) {
                None => 0.0,
                Some(v) => match v.trim().parse::<f32>() {
                    Ok(n) if n.is_finite() && (0.0..=MAX_NOISE_MM).contains(&n) => n,
                    _ => {
                        warn(ENV_NOISE_MM, &v, "0");
                        0.0
                    }
                },
            },
        }
    }

    /// Nanoseconds between display refreshes.
    pub fn period_ns(&self) -> i64 {
        (1e9 / self.rate).round() as i64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes() {
        assert_eq!(parse_size("640x480"), Some((640, 480)));
        assert_eq!(parse_size(" 64 X 32 "), Some((64, 32)));
        assert_eq!(parse_size("0x10"), None);
        assert_eq!(parse_size("640"), None);
        assert_eq!(parse_size("99999x2"), None);
    }

    #[test]
    fn profiles() {
        assert_eq!(
            normalize_profile("valve/index_controller"),
            "/interaction_profiles/valve/index_controller"
        );
        assert_eq!(
            normalize_profile("/interaction_profiles/htc/vive_controller"),
            "/interaction_profiles/htc/vive_controller"
        );
    }
}
