//! 3Dconnexion SpaceMouse over HID (`hidapi`, Linux hidraw without libudev): device discovery,
//! report parsing, and integration of the cap's velocity into a cursor pose, delivered as
//! hand samples from a thread named `spacemouse-hid`. Must not touch: filters, recording, files.
//!
//! Axes: the HID reports give x right, y towards the user, z down (and rotations about those
//! axes); the cursor lives in Leap-like space (mm, +Y up, +Z towards the user), so device
//! `(x, y, z)` maps to `(x, -z, y)`. Button 1 (bit 0) is grab, button 2 (bit 1) is pinch.

use std::ffi::CString;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use glam::{Quat, Vec3};

use super::channel::{self, Receiver};
use crate::core::hand::{HandFrame, HandSample, Handedness, SceneMapping};

/// 3Dconnexion's own vendor id (newer models).
pub const VENDOR_3DCONNEXION: u16 = 0x256f;
/// Logitech's vendor id, used by older 3Dconnexion models.
pub const VENDOR_LOGITECH: u16 = 0x046d;
/// 3Dconnexion products sold under Logitech's vendor id (SpaceMouse Plus XT, CADMan, Classic,
/// SpaceBall 5000, SpaceTraveler, SpacePilot, SpaceNavigator, SpaceExplorer, SpaceNavigator for
/// Notebooks, SpacePilot Pro, SpaceMouse Pro, NuLOOQ).
pub const LOGITECH_3DX_PRODUCTS: [u16; 12] = [
    0xc603, 0xc605, 0xc606, 0xc621, 0xc623, 0xc625, 0xc626, 0xc627, 0xc628, 0xc629, 0xc62b, 0xc640,
];

/// Whether a vendor/product pair is a 3Dconnexion 6-DoF device.
pub fn is_spacemouse(vendor: u16, product: u16) -> bool {
    vendor == VENDOR_3DCONNEXION
        || (vendor == VENDOR_LOGITECH && LOGITECH_3DX_PRODUCTS.contains(&product))
}

/// One HID input report.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Report {
    /// Report 1 (7 bytes): translation x, y, z.
    Translation([i16; 3]),
    /// Report 2 (7 bytes): rotation about x, y, z.
    Rotation([i16; 3]),
    /// Report 1 of newer models (13 bytes): translation then rotation.
    Motion([i16; 6]),
    /// Report 3: pressed buttons, bit 0 = button 1.
    Buttons(u32),
}

fn axes<const N: usize>(data: &[u8]) -> [i16; N] {
    let mut out = [0i16; N];
    for (o, c) in out.iter_mut().zip(data.chunks_exact(2)) {
        *o = i16::from_le_bytes([c[0], c[1]]);
    }
    out
}

/// Parses a report (first byte = report id, then little-endian 16-bit values). `None` for an
/// unknown id or a report too short for its id.
pub fn parse_report(bytes: &[u8]) -> Option<Report> {
    let (&id, data) = bytes.split_first()?;
    match id {
        1 if data.len() >= 12 => Some(Report::Motion(axes::<6>(&data[..12]))),
        1 if data.len() >= 6 => Some(Report::Translation(axes::<3>(&data[..6]))),
        2 if data.len() >= 6 => Some(Report::Rotation(axes::<3>(&data[..6]))),
        3 if !data.is_empty() => {
            let mut b = [0u8; 4];
            let n = data.len().min(4);
            b[..n].copy_from_slice(&data[..n]);
            Some(Report::Buttons(u32::from_le_bytes(b)))
        }
        _ => None,
    }
}

/// The device's latest axis values (tx, ty, tz, rx, ry, rz; device axes) and buttons.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DeviceState {
    pub axes: [i16; 6],
    pub buttons: u32,
}

impl DeviceState {
    pub fn apply(&mut self, report: Report) {
        match report {
            Report::Translation(t) => self.axes[..3].copy_from_slice(&t),
            Report::Rotation(r) => self.axes[3..].copy_from_slice(&r),
            Report::Motion(m) => self.axes = m,
            Report::Buttons(b) => self.buttons = b,
        }
    }

    /// Button `n` (1-based) is pressed.
    pub fn button(&self, n: u32) -> bool {
        (1..=32).contains(&n) && self.buttons & (1 << (n - 1)) != 0
    }
}

/// How cap deflection becomes cursor motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CursorSettings {
    /// Raw values with a magnitude up to this are treated as zero.
    pub dead_zone: i16,
    /// Raw value of a full deflection (about 350 on most models; larger values are clamped).
    pub full_scale: f32,
    /// Cursor speed at full deflection, mm/s, times `sensitivity`.
    pub max_speed: f32,
    /// Turn rate at full deflection, degrees/s, times `rot_sensitivity`.
    pub max_turn: f32,
    pub sensitivity: f32,
    pub rot_sensitivity: f32,
}

impl Default for CursorSettings {
    fn default() -> CursorSettings {
        CursorSettings {
            dead_zone: 15,
            full_scale: 350.0,
            max_speed: 250.0,
            max_turn: 90.0,
            sensitivity: 1.0,
            rot_sensitivity: 1.0,
        }
    }
}

impl CursorSettings {
    /// A raw value as a fraction of full deflection in -1..=1, zero inside the dead zone and
    /// continuous at its edge.
    pub fn shape(&self, raw: i16) -> f32 {
        let dz = self.dead_zone.max(0) as f32;
        let mag = (raw as f32).abs();
        if mag <= dz || self.full_scale <= dz {
            return 0.0;
        }
        (((mag - dz) / (self.full_scale - dz)).min(1.0)).copysign(raw as f32)
    }
}

/// A pose moved by the cap's velocity, in Leap-like source space (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cursor {
    pub pos: Vec3,
    pub rot: Quat,
    pub settings: CursorSettings,
}

impl Cursor {
    /// Starts 250 mm above the origin (the middle of the default scene mapping's volume).
    pub fn new(settings: CursorSettings) -> Cursor {
        Cursor {
            pos: Vec3::new(0.0, 250.0, 0.0),
            rot: Quat::IDENTITY,
            settings,
        }
    }

    /// Integrates the current deflection over `dt` seconds (negative or huge steps clamped
    /// to 0..=0.1 s). Rotations turn about the scene axes.
    pub fn step(&mut self, state: &DeviceState, dt: f64) {
        let dt = if dt.is_finite() {
            dt.clamp(0.0, 0.1) as f32
        } else {
            0.0
        };
        let s = &self.settings;
        let f = |i: usize| s.shape(state.axes[i]);
        let v = Vec3::new(f(0), -f(2), f(1)) * (s.max_speed * s.sensitivity);
        let w = Vec3::new(f(3), -f(5), f(4)) * (s.max_turn.to_radians() * s.rot_sensitivity);
        self.pos += v * dt;
        let turned = Quat::from_scaled_axis(w * dt) * self.rot;
        let len = turned.length();
        if len.is_finite() && len > 1e-6 {
            self.rot = turned / len;
        }
    }

    /// The cursor as a hand sample at source time `t`.
    pub fn sample(&self, t: f64, state: &DeviceState, mapping: &SceneMapping) -> HandSample {
        HandSample {
            t,
            id: 0,
            handedness: Handedness::Right,
            palm_source: self.pos,
            palm_scene: mapping.to_scene(self.pos),
            rot: self.rot,
            grab: if state.button(1) { 1.0 } else { 0.0 },
            pinch: if state.button(2) { 1.0 } else { 0.0 },
        }
    }
}

/// A 3Dconnexion device found by [`enumerate`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpaceMouseInfo {
    pub vendor_id: u16,
    pub product_id: u16,
    pub product: String,
    pub path: CString,
}

/// The 3Dconnexion devices present (one entry per device, its multi-axis interface).
pub fn enumerate() -> Result<Vec<SpaceMouseInfo>, String> {
    let api = hidapi::HidApi::new().map_err(|e| format!("HID unavailable: {e}"))?;
    let mut out: Vec<SpaceMouseInfo> = Vec::new();
    for d in api.device_list() {
        if !is_spacemouse(d.vendor_id(), d.product_id()) {
            continue;
        }
        // Usage page 1 usage 8 is "multi-axis controller"; 0 means the backend did not say.
        if d.usage_page() != 0 && !(d.usage_page() == 1 && d.usage() == 8) {
            continue;
        }
        if out.iter().any(|o| o.path.as_c_str() == d.path()) {
            continue;
        }
        out.push(SpaceMouseInfo {
            vendor_id: d.vendor_id(),
            product_id: d.product_id(),
            product: d
                .product_string()
                .unwrap_or("3Dconnexion device")
                .to_owned(),
            path: d.path().to_owned(),
        });
    }
    Ok(out)
}

/// A device being read: a thread named `spacemouse-hid` integrates the cursor every report
/// (and at least every 10 ms) and delivers one-hand frames. Source time is seconds since open.
pub struct SpaceMouse {
    rx: Receiver<HandFrame>,
    alive: Arc<AtomicU8>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    pub info: SpaceMouseInfo,
}

impl SpaceMouse {
    /// Opens the first device found (or fails saying why).
    pub fn open_first(
        settings: CursorSettings,
        mapping: SceneMapping,
    ) -> Result<SpaceMouse, String> {
        let info = enumerate()?
            .into_iter()
            .next()
            .ok_or("no 3Dconnexion device found")?;
        SpaceMouse::open(info, settings, mapping)
    }

    pub fn open(
        info: SpaceMouseInfo,
        settings: CursorSettings,
        mapping: SceneMapping,
    ) -> Result<SpaceMouse, String> {
        let (tx, rx) = channel::bounded(256);
        let alive = Arc::new(AtomicU8::new(1));
        let stop = Arc::new(AtomicBool::new(false));
        let (opened_tx, opened_rx) = std::sync::mpsc::channel();
        let (path, alive2, stop2) = (info.path.clone(), alive.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name("spacemouse-hid".into())
            .spawn(move || {
                let dev = match hidapi::HidApi::new().and_then(|api| api.open_path(&path)) {
                    Ok(d) => {
                        let _ = opened_tx.send(Ok(()));
                        d
                    }
                    Err(e) => {
                        let _ = opened_tx
                            .send(Err(format!("cannot open {}: {e}", path.to_string_lossy())));
                        alive2.store(0, Ordering::Release);
                        return;
                    }
                };
                let start = Instant::now();
                let mut last = 0.0f64;
                let mut state = DeviceState::default();
                let mut cursor = Cursor::new(settings);
                let mut buf = [0u8; 64];
                while !stop2.load(Ordering::Acquire) {
                    match dev.read_timeout(&mut buf, 10) {
                        Ok(n) => {
                            if let Some(r) = parse_report(&buf[..n]) {
                                state.apply(r);
                            }
                        }
                        Err(e) => {
                            tracing::warn!("{}: {e}", path.to_string_lossy());
                            break;
                        }
                    }
                    let t = start.elapsed().as_secs_f64();
                    cursor.step(&state, t - last);
                    last = t;
                    tx.push(HandFrame {
                        t,
                        hands: vec![cursor.sample(t, &state, &mapping)],
                    });
                }
                alive2.store(0, Ordering::Release);
            })
            .map_err(|e| e.to_string())?;
        match opened_rx.recv_timeout(Duration::from_secs(2)) {
            Ok(Ok(())) => Ok(SpaceMouse {
                rx,
                alive,
                stop,
                thread: Some(thread),
                info,
            }),
            Ok(Err(e)) => {
                let _ = thread.join();
                Err(e)
            }
            Err(_) => Err("the HID device did not open in time".into()),
        }
    }

    /// False once the device was unplugged or failed.
    pub fn is_alive(&self) -> bool {
        self.alive.load(Ordering::Acquire) != 0
    }

    /// Every frame since the last call; never waits.
    pub fn drain_into(&self, out: &mut Vec<HandFrame>) {
        self.rx.drain_into(out);
    }
}

impl Drop for SpaceMouse {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_separate_and_combined_reports_from_bytes() {
        // SpaceNavigator, pushing right (+x 0x0102 = 258) and a little down (z = -2 -> 0xfffe).
        let r = parse_report(&[0x01, 0x02, 0x01, 0x00, 0x00, 0xfe, 0xff]).unwrap();
        assert_eq!(r, Report::Translation([258, 0, -2]));
        let r = parse_report(&[0x02, 0xa2, 0xfe, 0x5e, 0x01, 0x00, 0x00]).unwrap();
        assert_eq!(r, Report::Rotation([-350, 350, 0]));
        // SpaceMouse Compact / Wireless: one 13-byte report with all six axes.
        let r = parse_report(&[
            0x01, 0x0a, 0x00, 0xf6, 0xff, 0x00, 0x00, 0x01, 0x00, 0x02, 0x00, 0x03, 0x80,
        ])
        .unwrap();
        assert_eq!(r, Report::Motion([10, -10, 0, 1, 2, -32765]));
        assert_eq!(parse_report(&[0x03, 0x01, 0x00]), Some(Report::Buttons(1)));
        assert_eq!(parse_report(&[0x03, 0x02]), Some(Report::Buttons(2)));
        assert_eq!(
            parse_report(&[0x03, 0x00, 0x00, 0x00, 0x80, 0xff]),
            Some(Report::Buttons(0x8000_0000))
        );
    }

    #[test]
    fn short_empty_and_unknown_reports_are_none() {
        for bytes in [
            &[][..],
            &[0x01],
            &[0x01, 1, 2, 3, 4, 5],
            &[0x02, 1, 2],
            &[0x03],
            &[0x17, 1, 2, 3, 4, 5, 6],
        ] {
            assert_eq!(parse_report(bytes), None, "{bytes:?}");
        }
    }

    #[test]
    fn state_keeps_the_latest_of_each_report() {
        let mut s = DeviceState::default();
        s.apply(Report::Translation([1, 2, 3]));
        s.apply(Report::Rotation([4, 5, 6]));
        assert_eq!(s.axes, [1, 2, 3, 4, 5, 6]);
        s.apply(Report::Translation([0, 0, 0]));
        assert_eq!(s.axes, [0, 0, 0, 4, 5, 6]);
        s.apply(Report::Buttons(0b11));
        assert!(s.button(1) && s.button(2) && !s.button(3) && !s.button(0) && !s.button(40));
    }

    #[test]
    fn dead_zone_and_sensitivity_shape_the_velocity() {
        let st = CursorSettings::default();
        assert_eq!(st.shape(15), 0.0);
        assert_eq!(st.shape(-10), 0.0);
        assert!(
            st.shape(16) > 0.0 && st.shape(16) < 0.01,
            "continuous at the dead zone's edge"
        );
        assert_eq!(st.shape(350), 1.0);
        assert_eq!(st.shape(i16::MIN), -1.0);
        let mut c = Cursor::new(CursorSettings {
            sensitivity: 2.0,
            ..st
        });
        let start = c.pos;
        let mut s = DeviceState::default();
        s.apply(Report::Translation([10, 0, 0]));
        c.step(&s, 0.05);
        assert_eq!(c.pos, start, "inside the dead zone nothing moves");
        // Full right and full down (+z) for 0.1 s at 2 x 250 mm/s: 50 mm right, 50 mm down.
        s.apply(Report::Translation([350, 0, 350]));
        c.step(&s, 0.1);
        assert!(
            (c.pos - (start + Vec3::new(50.0, -50.0, 0.0))).length() < 1e-3,
            "{}",
            c.pos
        );
        // Towards the user (+y on the device) is +z in source space.
        s.apply(Report::Translation([0, 350, 0]));
        c.step(&s, 0.1);
        assert!((c.pos.z - 50.0).abs() < 1e-3);
        // Twist about the device's z (down): a turn about +Y the other way, 90 deg/s.
        s.apply(Report::Motion([0, 0, 0, 0, 0, 350]));
        for _ in 0..10 {
            c.step(&s, 0.1);
        }
        let expect = Quat::from_rotation_y(-90f32.to_radians());
        assert!(c.rot.angle_between(expect) < 1e-3, "{:?}", c.rot);
        assert!((c.rot.length() - 1.0).abs() < 1e-5);
        // Huge and negative steps are clamped, NaN is ignored.
        let p = c.pos;
        c.step(
            &DeviceState {
                axes: [350, 0, 0, 0, 0, 0],
                buttons: 0,
            },
            f64::NAN,
        );
        c.step(
            &DeviceState {
                axes: [350, 0, 0, 0, 0, 0],
                buttons: 0,
            },
            -1.0,
        );
        assert_eq!(c.pos, p);
    }

    #[test]
    fn button_one_grabs() {
        let c = Cursor::new(CursorSettings::default());
        let s = DeviceState {
            axes: [0; 6],
            buttons: 1,
        };
        let h = c.sample(2.0, &s, &SceneMapping::default());
        assert_eq!((h.grab, h.pinch, h.t), (1.0, 0.0, 2.0));
        assert!((h.palm_scene - Vec3::new(0.0, 1.0, 0.0)).length() < 1e-6);
    }

    #[test]
    fn vendors_and_products_are_recognised() {
        assert!(is_spacemouse(0x256f, 0xc635));
        assert!(is_spacemouse(0x046d, 0xc626));
        assert!(
            !is_spacemouse(0x046d, 0xc52b),
            "a Logitech receiver is not a SpaceMouse"
        );
        assert!(!is_spacemouse(0x1234, 0xc626));
    }
}
