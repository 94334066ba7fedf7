//! Shared plumbing for the exported functions: the error type, the panic guard at the FFI
//! boundary (with or without the global lock), pointer, structure-type and time checks,
//! handing out handles, the two-call idiom, fixed-size C strings, the clock and pose math.
//! It owns no runtime state and must not lock the global state except around a command's
//! body (`locked`) or to report a violation.

use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

use openxr_sys as xr;

use crate::state::{lock, Runtime};

/// Why an OpenXR call failed. `msg` is `Some` when the failure is the application's fault
/// (a spec violation), which is then printed and recorded; `None` for conditions that are
/// not the application's fault (session lost, form factor unavailable, …).
pub struct Error {
    pub code: xr::Result,
    pub msg: Option<String>,
}

pub type Res<T = xr::Result> = std::result::Result<T, Error>;

/// A failure caused by the application breaking the spec.
pub fn viol(code: xr::Result, msg: impl Into<String>) -> Error {
    Error {
        code,
        msg: Some(msg.into()),
    }
}

/// A failure that is a normal runtime condition, not an application bug.
pub fn quiet(code: xr::Result) -> Error {
    Error { code, msg: None }
}

/// Returns early with a violation: `bail!(CODE, "format", args…)`.
macro_rules! bail {
    ($code:expr, $($arg:tt)*) => {
        return Err($crate::util::viol($code, format!($($arg)*)))
    };
}
pub(crate) use bail;

/// Runs the body of an exported function: catches panics (never unwinding into the caller),
/// records violations and turns the outcome into the `XrResult` handed back.
pub fn guard(name: &'static str, body: impl FnOnce() -> Res) -> xr::Result {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(code)) => code,
        Ok(Err(e)) => {
            if let Some(msg) = e.msg {
                crate::state::report_violation(&format!("{name}: {msg}"));
            }
            e.code
        }
        Err(_) => {
            eprintln!("xr-headless: internal error (panic) in {name}");
            xr::Result::ERROR_RUNTIME_FAILURE
        }
    }
}

/// Runs the body of an exported function with the global state locked (see [`guard`]); the
/// lock is released before a violation is reported.
pub fn locked(name: &'static str, body: impl FnOnce(&mut Runtime) -> Res) -> xr::Result {
    guard(name, || body(&mut lock()))
}

/// Reads an input structure pointer: null → XR_ERROR_VALIDATION_FAILURE.
///
/// # Safety
/// `p` must be null or point to a readable `T` for the lifetime `'a`.
pub unsafe fn input<'a, T>(p: *const T, what: &str) -> Res<&'a T> {
    // SAFETY: the caller guarantees `p` is null or valid.
    unsafe { p.as_ref() }.ok_or_else(|| {
        viol(
            xr::Result::ERROR_VALIDATION_FAILURE,
            format!("{what} is NULL"),
        )
    })
}

/// An input array of `count` elements: XR_ERROR_VALIDATION_FAILURE (`{what} is NULL`) when
/// `count` is not 0 and `p` is null.
///
/// # Safety
/// `p` must be null or point to `count` readable elements for the lifetime `'a`.
pub unsafe fn input_array<'a, T>(p: *const T, count: u32, what: &str) -> Res<&'a [T]> {
    if count == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        bail!(xr::Result::ERROR_VALIDATION_FAILURE, "{what} is NULL");
    }
    // SAFETY: not null; the caller guarantees `count` elements.
    Ok(unsafe { std::slice::from_raw_parts(p, count as usize) })
}

/// An input array that must not be empty: XR_ERROR_VALIDATION_FAILURE (`{count_name} must
/// be > 0 with an array`) when `count` is 0 or `p` is null.
///
/// # Safety
/// As [`input_array`].
pub unsafe fn required_array<'a, T>(p: *const T, count: u32, count_name: &str) -> Res<&'a [T]> {
    if count == 0 || p.is_null() {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "{count_name} must be > 0 with an array"
        );
    }
    // SAFETY: as above.
    unsafe { input_array(p, count, count_name) }
}

/// Checks an output pointer is not null.
pub fn output<T>(p: *mut T, what: &str) -> Res<*mut T> {
    if p.is_null() {
        bail!(xr::Result::ERROR_VALIDATION_FAILURE, "{what} is NULL");
    }
    Ok(p)
}

/// Checks the `type` member of a structure: XR_ERROR_VALIDATION_FAILURE on mismatch.
pub fn check_type(got: xr::StructureType, want: xr::StructureType, what: &str) -> Res<()> {
    if got != want {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "{what}.type is {}, must be {}",
            structure_type_name(got),
            structure_type_name(want)
        );
    }
    Ok(())
}

/// An OpenXR structure that starts with a `type` member, and the type it must have.
pub trait Typed {
    const TYPE: xr::StructureType;
    fn ty(&self) -> xr::StructureType;
}

macro_rules! typed {
    ($($t:ty),* $(,)?) => {
        $(impl Typed for $t {
            const TYPE: xr::StructureType = <$t>::TYPE;
            fn ty(&self) -> xr::StructureType {
                self.ty
            }
        })*
    };
}

// The structures the runtime reads or fills.
typed!(
    xr::ActionCreateInfo,
    xr::ActionSetCreateInfo,
    xr::ActionSpaceCreateInfo,
    xr::ActionStateBoolean,
    xr::ActionStateFloat,
    xr::ActionStateGetInfo,
    xr::ActionStatePose,
    xr::ActionStateVector2f,
    xr::ActionsSyncInfo,
    xr::BoundSourcesForActionEnumerateInfo,
    xr::EventDataBuffer,
    xr::ExtensionProperties,
    xr::FrameBeginInfo,
    xr::FrameEndInfo,
    xr::FrameState,
    xr::FrameWaitInfo,
    xr::GraphicsRequirementsVulkanKHR,
    xr::HandJointLocationsEXT,
    xr::HandJointsLocateInfoEXT,
    xr::HandTrackerCreateInfoEXT,
    xr::HapticActionInfo,
    xr::InputSourceLocalizedNameGetInfo,
    xr::InstanceCreateInfo,
    xr::InstanceProperties,
    xr::InteractionProfileState,
    xr::InteractionProfileSuggestedBinding,
    xr::ReferenceSpaceCreateInfo,
    xr::SessionActionSetsAttachInfo,
    xr::SessionBeginInfo,
    xr::SessionCreateInfo,
    xr::SpaceLocation,
    xr::SwapchainCreateInfo,
    xr::SwapchainImageAcquireInfo,
    xr::SwapchainImageReleaseInfo,
    xr::SwapchainImageVulkanKHR,
    xr::SwapchainImageWaitInfo,
    xr::SystemGetInfo,
    xr::SystemProperties,
    xr::View,
    xr::ViewConfigurationProperties,
    xr::ViewConfigurationView,
    xr::ViewLocateInfo,
    xr::ViewState,
    xr::VulkanDeviceCreateInfoKHR,
    xr::VulkanGraphicsDeviceGetInfoKHR,
    xr::VulkanInstanceCreateInfoKHR,
);

/// Reads a required input structure: XR_ERROR_VALIDATION_FAILURE when `p` is null or the
/// structure's `type` is not `T`'s.
///
/// # Safety
/// `p` must be null or point to a readable `T` for the lifetime `'a`.
pub unsafe fn typed_input<'a, T: Typed>(p: *const T, what: &str) -> Res<&'a T> {
    // SAFETY: forwarded from the caller.
    let s = unsafe { input(p, what)? };
    check_type(s.ty(), T::TYPE, what)?;
    Ok(s)
}

/// Reads an optional input structure: `None` when `p` is null, else as [`typed_input`].
///
/// # Safety
/// As [`typed_input`].
pub unsafe fn optional_input<'a, T: Typed>(p: *const T, what: &str) -> Res<Option<&'a T>> {
    if p.is_null() {
        return Ok(None);
    }
    // SAFETY: forwarded from the caller.
    unsafe { typed_input(p, what) }.map(Some)
}

/// An output structure the application owns: XR_ERROR_VALIDATION_FAILURE when `p` is null
/// or the structure's `type` is not `T`'s.
///
/// # Safety
/// `p` must be null or point to a readable and writable `T` for the lifetime `'a`.
pub unsafe fn typed_output<'a, T: Typed>(p: *mut T, what: &str) -> Res<&'a mut T> {
    let p = output(p, what)?;
    // SAFETY: checked non-null; the caller guarantees it is valid.
    let s = unsafe { &mut *p };
    check_type(s.ty(), T::TYPE, what)?;
    Ok(s)
}

/// Writes a new handle to an output the caller has checked with [`output`].
pub fn hand_out<H: xr::Handle>(out: *mut H, raw: u64) -> Res {
    // SAFETY: checked non-null by the caller (`output`); the application owns it.
    unsafe { out.write(H::from_raw(raw)) };
    Ok(xr::Result::SUCCESS)
}

/// Checks an XrTime argument is positive: XR_ERROR_TIME_INVALID otherwise.
pub fn check_time(t: xr::Time, what: &str) -> Res<i64> {
    let ns = t.as_nanos();
    if ns <= 0 {
        bail!(
            xr::Result::ERROR_TIME_INVALID,
            "{what} {ns} is not a valid XrTime"
        );
    }
    Ok(ns)
}

/// Checks a `createFlags` member that has no valid bits yet: XR_ERROR_VALIDATION_FAILURE
/// (`{what} must be 0`) unless it is 0.
pub fn check_no_flags(raw: u64, what: &str) -> Res<()> {
    if raw != 0 {
        bail!(xr::Result::ERROR_VALIDATION_FAILURE, "{what} must be 0");
    }
    Ok(())
}

/// Checks an enum argument of which the runtime supports only some values: Ok when
/// `supported`; `unsupported` (the code and the message) for a value the specification
/// knows (`known`); XR_ERROR_VALIDATION_FAILURE (`{raw} is not a valid {type_name}`)
/// otherwise.
pub fn check_enum(
    raw: i32,
    (supported, known): (bool, bool),
    unsupported: (xr::Result, String),
    type_name: &str,
) -> Res<()> {
    if supported {
        return Ok(());
    }
    if known {
        return Err(viol(unsupported.0, unsupported.1));
    }
    bail!(
        xr::Result::ERROR_VALIDATION_FAILURE,
        "{raw} is not a valid {type_name}"
    )
}

/// Checks a pose the application passes: XR_ERROR_POSE_INVALID unless [`pose_valid`].
pub fn check_pose(p: &xr::Posef, what: &str) -> Res<()> {
    if !pose_valid(p) {
        bail!(xr::Result::ERROR_POSE_INVALID, "{what} is not a valid pose");
    }
    Ok(())
}

/// Finds a structure of type `ty` in an input `next` chain.
///
/// # Safety
/// `next` must be null or the head of a valid chain of OpenXR structures.
pub unsafe fn find_in_chain(
    next: *const std::ffi::c_void,
    ty: xr::StructureType,
) -> *const xr::BaseInStructure {
    let mut p = next as *const xr::BaseInStructure;
    // At most 65 elements are looked at, in case the chain loops.
    for _ in 0..=64 {
        // SAFETY: each element of a valid chain starts with a BaseInStructure header.
        match unsafe { p.as_ref() } {
            Some(s) if s.ty == ty => return p,
            Some(s) => p = s.next,
            None => break,
        }
    }
    std::ptr::null()
}

/// Finds a structure of type `ty` in an output `next` chain.
///
/// # Safety
/// `next` must be null or the head of a valid chain of OpenXR structures.
pub unsafe fn find_in_out_chain(
    next: *mut std::ffi::c_void,
    ty: xr::StructureType,
) -> *mut xr::BaseOutStructure {
    // SAFETY: an output chain has the layout of an input chain (type, then next).
    unsafe { find_in_chain(next, ty) as *mut xr::BaseOutStructure }
}

/// The two-call idiom for arrays of plain values.
///
/// # Safety
/// `count_out` must be valid for writes; `buf` must be valid for `capacity` writes when
/// `capacity` is not 0.
pub unsafe fn two_call<T: Copy>(
    items: &[T],
    capacity: u32,
    count_out: *mut u32,
    buf: *mut T,
    what: &str,
) -> Res {
    // SAFETY: forwarded from the caller.
    if unsafe { two_call_count(items.len() as u32, capacity, count_out, what)? } {
        let buf = output(buf, what)?;
        for (i, item) in items.iter().enumerate() {
            // SAFETY: i < n <= capacity elements, which the caller guarantees are writable.
            unsafe { buf.add(i).write(*item) };
        }
    }
    Ok(xr::Result::SUCCESS)
}

/// The two-call idiom for arrays of typed structures: writes the count and checks the
/// capacity, then fills the elements as [`fill_typed`].
///
/// # Safety
/// As [`two_call`]; the `capacity` elements must be readable too.
pub unsafe fn two_call_typed<T: Typed>(
    n: usize,
    capacity: u32,
    count_out: *mut u32,
    buf: *mut T,
    what: &str,
    fill: impl FnMut(usize, &mut T),
) -> Res {
    // SAFETY: forwarded from the caller.
    if unsafe { two_call_count(n as u32, capacity, count_out, what)? } {
        // SAFETY: forwarded from the caller.
        unsafe { fill_typed(n, buf, what, fill)? };
    }
    Ok(xr::Result::SUCCESS)
}

/// Fills the first `n` elements of an application's array of typed structures once
/// [`two_call_count`] said so: checks `buf` and each element's `type` (in order), filling
/// each with `fill(i, element)`.
///
/// # Safety
/// `buf` must be null or valid for reading and writing `n` elements.
pub unsafe fn fill_typed<T: Typed>(
    n: usize,
    buf: *mut T,
    what: &str,
    mut fill: impl FnMut(usize, &mut T),
) -> Res<()> {
    let buf = output(buf, what)?;
    for i in 0..n {
        // SAFETY: i < n elements, which the caller guarantees are valid.
        let e = unsafe { &mut *buf.add(i) };
        check_type(e.ty(), T::TYPE, &format!("{what}[{i}]"))?;
        fill(i, e);
    }
    Ok(())
}

/// Checks the capacity of an output array in the two-call idiom and writes the count.
/// Returns `true` when the caller must now fill `n` elements.
///
/// # Safety
/// `count_out` must be valid for writes.
pub unsafe fn two_call_count(n: u32, capacity: u32, count_out: *mut u32, what: &str) -> Res<bool> {
    let count_out = output(count_out, &format!("{what} count output"))?;
    // SAFETY: checked non-null above.
    unsafe { *count_out = n };
    if capacity == 0 {
        return Ok(false);
    }
    if capacity < n {
        bail!(
            xr::Result::ERROR_SIZE_INSUFFICIENT,
            "{what}: capacity {capacity} is less than the {n} elements needed"
        );
    }
    Ok(true)
}

/// The two-call idiom for strings (the count includes the terminating NUL).
///
/// # Safety
/// As [`two_call`].
pub unsafe fn two_call_str(
    s: &str,
    capacity: u32,
    count_out: *mut u32,
    buf: *mut c_char,
    what: &str,
) -> Res {
    let mut bytes: Vec<c_char> = s.bytes().map(|b| b as c_char).collect();
    bytes.push(0);
    // SAFETY: forwarded from the caller.
    unsafe { two_call(&bytes, capacity, count_out, buf, what) }
}

/// Reads a NUL-terminated string from a fixed-size array; `None` if there is no NUL or it
/// is not UTF-8.
pub fn fixed_str(arr: &[c_char]) -> Option<String> {
    let end = arr.iter().position(|&c| c == 0)?;
    let bytes: Vec<u8> = arr[..end].iter().map(|&c| c as u8).collect();
    String::from_utf8(bytes).ok()
}

/// Copies `s` into a fixed-size C string array, truncating, always NUL-terminated.
pub fn write_fixed(dst: &mut [c_char], s: &str) {
    let n = s.len().min(dst.len() - 1);
    for (d, b) in dst.iter_mut().zip(s.bytes().take(n)) {
        *d = b as c_char;
    }
    dst[n] = 0;
}

/// Reads a NUL-terminated C string.
///
/// # Safety
/// `p` must be null or point to a NUL-terminated string.
pub unsafe fn c_str(p: *const c_char, what: &str) -> Res<String> {
    if p.is_null() {
        bail!(xr::Result::ERROR_VALIDATION_FAILURE, "{what} is NULL");
    }
    // SAFETY: the caller guarantees NUL termination.
    let s = unsafe { CStr::from_ptr(p) };
    match s.to_str() {
        Ok(s) => Ok(s.to_owned()),
        Err(_) => bail!(xr::Result::ERROR_VALIDATION_FAILURE, "{what} is not UTF-8"),
    }
}

/// CLOCK_MONOTONIC in nanoseconds: the runtime's XrTime.
// time_t and c_long are i64 only on 64-bit targets; the conversions keep 32-bit building.
#[allow(clippy::useless_conversion)]
pub fn now_ns() -> i64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    i64::from(ts.tv_sec) * 1_000_000_000 + i64::from(ts.tv_nsec)
}

/// `XR_TYPE_…` name of a structure type, or `XR_UNKNOWN_STRUCTURE_TYPE_<n>`.
pub fn structure_type_name(t: xr::StructureType) -> String {
    let dbg = format!("{t:?}");
    if dbg.parse::<i64>().is_ok() {
        format!("XR_UNKNOWN_STRUCTURE_TYPE_{}", t.into_raw())
    } else {
        format!("XR_TYPE_{dbg}")
    }
}

/// `XR_…` name of a result, or `XR_UNKNOWN_SUCCESS_<n>` / `XR_UNKNOWN_FAILURE_<n>`.
pub fn result_name(r: xr::Result) -> String {
    let dbg = format!("{r:?}");
    if dbg.parse::<i64>().is_ok() {
        if r.into_raw() >= 0 {
            format!("XR_UNKNOWN_SUCCESS_{}", r.into_raw())
        } else {
            format!("XR_UNKNOWN_FAILURE_{}", -r.into_raw())
        }
    } else {
        format!("XR_{dbg}")
    }
}

/// Name of a session state for logs and session.json (`"FOCUSED"`).
pub fn state_name(s: xr::SessionState) -> String {
    format!("{s:?}")
}

// ---------------------------------------------------------------------------------------
// Pose math (right-handed, quaternions as x, y, z, w).

pub const IDENTITY: xr::Posef = xr::Posef {
    orientation: xr::Quaternionf {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    },
    position: xr::Vector3f {
        x: 0.0,
        y: 0.0,
        z: 0.0,
    },
};

pub fn v3(x: f32, y: f32, z: f32) -> xr::Vector3f {
    xr::Vector3f { x, y, z }
}

pub fn add(a: xr::Vector3f, b: xr::Vector3f) -> xr::Vector3f {
    v3(a.x + b.x, a.y + b.y, a.z + b.z)
}

pub fn scale(a: xr::Vector3f, s: f32) -> xr::Vector3f {
    v3(a.x * s, a.y * s, a.z * s)
}

pub fn qmul(a: xr::Quaternionf, b: xr::Quaternionf) -> xr::Quaternionf {
    xr::Quaternionf {
        w: a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
        x: a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
        y: a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
        z: a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
    }
}

pub fn qconj(q: xr::Quaternionf) -> xr::Quaternionf {
    xr::Quaternionf {
        x: -q.x,
        y: -q.y,
        z: -q.z,
        w: q.w,
    }
}

pub fn qnorm(q: xr::Quaternionf) -> xr::Quaternionf {
    let n = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if n <= f32::EPSILON {
        return IDENTITY.orientation;
    }
    xr::Quaternionf {
        x: q.x / n,
        y: q.y / n,
        z: q.z / n,
        w: q.w / n,
    }
}

pub fn rotate(q: xr::Quaternionf, v: xr::Vector3f) -> xr::Vector3f {
    let p = xr::Quaternionf {
        x: v.x,
        y: v.y,
        z: v.z,
        w: 0.0,
    };
    let r = qmul(qmul(q, p), qconj(q));
    v3(r.x, r.y, r.z)
}

/// `a ∘ b`: `b` expressed in `a`'s frame, mapped out to `a`'s parent.
pub fn compose(a: xr::Posef, b: xr::Posef) -> xr::Posef {
    xr::Posef {
        orientation: qnorm(qmul(a.orientation, b.orientation)),
        position: add(a.position, rotate(a.orientation, b.position)),
    }
}

pub fn invert(a: xr::Posef) -> xr::Posef {
    let q = qconj(a.orientation);
    xr::Posef {
        orientation: q,
        position: rotate(q, scale(a.position, -1.0)),
    }
}

/// A pose is valid when its quaternion is unit length within 1% and all values are finite.
pub fn pose_valid(p: &xr::Posef) -> bool {
    let q = p.orientation;
    let v = p.position;
    let all = [q.x, q.y, q.z, q.w, v.x, v.y, v.z];
    if all.iter().any(|f| !f.is_finite()) {
        return false;
    }
    let n = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    (n - 1.0).abs() <= 0.01
}

pub fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

/// Spherical interpolation between unit quaternions (shortest arc).
pub fn slerp(a: xr::Quaternionf, b: xr::Quaternionf, t: f32) -> xr::Quaternionf {
    let mut b = b;
    let mut dot = a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
    if dot < 0.0 {
        b = xr::Quaternionf {
            x: -b.x,
            y: -b.y,
            z: -b.z,
            w: -b.w,
        };
        dot = -dot;
    }
    if dot > 0.9995 {
        return qnorm(xr::Quaternionf {
            x: lerp(a.x, b.x, t),
            y: lerp(a.y, b.y, t),
            z: lerp(a.z, b.z, t),
            w: lerp(a.w, b.w, t),
        });
    }
    let theta = dot.clamp(-1.0, 1.0).acos();
    let s = theta.sin();
    let wa = ((1.0 - t) * theta).sin() / s;
    let wb = (t * theta).sin() / s;
    qnorm(xr::Quaternionf {
        x: a.x * wa + b.x * wb,
        y: a.y * wa + b.y * wb,
        z: a.z * wa + b.z * wb,
        w: a.w * wa + b.w * wb,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: xr::Vector3f, b: xr::Vector3f) -> bool {
        (a.x - b.x).abs() < 1e-5 && (a.y - b.y).abs() < 1e-5 && (a.z - b.z).abs() < 1e-5
    }

    #[test]
    fn compose_and_invert_round_trip() {
        let q = qnorm(xr::Quaternionf {
            x: 0.1,
            y: 0.7,
            z: -0.2,
            w: 0.6,
        });
        let a = xr::Posef {
            orientation: q,
            position: v3(1.0, 2.0, 3.0),
        };
        let b = xr::Posef {
            orientation: IDENTITY.orientation,
            position: v3(-0.5, 0.25, 4.0),
        };
        let c = compose(invert(a), compose(a, b));
        assert!(close(c.position, b.position));
    }

    #[test]
    fn names() {
        assert_eq!(
            result_name(xr::Result::ERROR_CALL_ORDER_INVALID),
            "XR_ERROR_CALL_ORDER_INVALID"
        );
        assert_eq!(
            result_name(xr::Result::from_raw(-999_999)),
            "XR_UNKNOWN_FAILURE_999999"
        );
        assert_eq!(
            structure_type_name(xr::StructureType::FRAME_STATE),
            "XR_TYPE_FRAME_STATE"
        );
        assert_eq!(
            structure_type_name(xr::StructureType::from_raw(123_456_789)),
            "XR_UNKNOWN_STRUCTURE_TYPE_123456789"
        );
    }
}
