//! XrInstance: extension enumeration, instance creation and destruction, instance
//! properties, result/structure-type strings, the event queue (xrPollEvent), the path table
//! and XR_KHR_convert_timespec_time. It must not create sessions or touch Vulkan objects
//! (destroying an instance asks the session module to tear its sessions down).

use std::collections::{HashMap, VecDeque};
use std::ffi::c_char;

use openxr_sys as xr;
use xr::Handle as _;

use crate::config::Config;
use crate::dispatch::args::{
    ConvertTimeToTimespecTimeKHR, ConvertTimespecTimeToTimeKHR, CreateInstance, DestroyInstance,
    EnumerateApiLayerProperties, EnumerateInstanceExtensionProperties, GetInstanceProperties,
    PathToString, PollEvent, ResultToString, StringToPath, StructureTypeToString,
};
use crate::motion::Motion;
use crate::state::{lock, owned, Runtime};
use crate::util::{
    bail, c_str, check_no_flags, check_time, fixed_str, hand_out, input, input_array, output,
    quiet, result_name, structure_type_name, two_call_count, two_call_str, two_call_typed,
    typed_input, typed_output, write_fixed, Res,
};

pub const RUNTIME_NAME: &str = "airpuppet headless";
/// The OpenXR version the runtime implements.
pub const API_VERSION: xr::Version = xr::Version::new(1, 0, 34);

const EXT_VULKAN2: &str = "XR_KHR_vulkan_enable2";
const EXT_TIMESPEC: &str = "XR_KHR_convert_timespec_time";
const EXT_HANDS: &str = "XR_EXT_hand_tracking";

/// Extensions the application enabled.
#[derive(Clone, Copy, Default, Debug)]
pub struct Exts {
    pub vulkan2: bool,
    pub timespec: bool,
    pub hands: bool,
}

fn offered(hands: bool) -> Vec<(&'static str, u32)> {
    let mut v = vec![
        (EXT_VULKAN2, xr::KHR_vulkan_enable2_SPEC_VERSION),
        (EXT_TIMESPEC, xr::KHR_convert_timespec_time_SPEC_VERSION),
    ];
    if hands {
        v.push((EXT_HANDS, xr::EXT_hand_tracking_SPEC_VERSION));
    }
    v
}

/// Interned semantic paths of one instance (ids start at 1; 0 is XR_NULL_PATH).
#[derive(Default)]
pub struct Paths {
    names: Vec<String>,
    ids: HashMap<String, u64>,
}

impl Paths {
    pub fn intern(&mut self, s: &str) -> u64 {
        if let Some(&id) = self.ids.get(s) {
            return id;
        }
        self.names.push(s.to_owned());
        let id = self.names.len() as u64;
        self.ids.insert(s.to_owned(), id);
        id
    }

    pub fn name(&self, id: u64) -> Option<&str> {
        if id == 0 {
            return None;
        }
        self.names.get(id as usize - 1).map(String::as_str)
    }
}

/// Checks the path string rules of the spec's "Path Names" section.
pub fn path_well_formed(s: &str) -> bool {
    if s.len() >= xr::MAX_PATH_LENGTH || !s.starts_with('/') || s.ends_with('/') {
        return false;
    }
    s[1..].split('/').all(|c| {
        !c.is_empty()
            && c != "."
            && c != ".."
            && c.bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b"-_.".contains(&b))
    })
}

pub enum EventKind {
    State(xr::SessionState),
    ProfileChanged,
}

pub struct Event {
    pub session: u64,
    pub kind: EventKind,
    pub time: i64,
}

pub struct Instance {
    pub cfg: Config,
    pub ext: Exts,
    pub paths: Paths,
    pub events: VecDeque<Event>,
    pub violations: Vec<String>,
    pub system_fetched: bool,
    pub vk: crate::vulkan::InstanceVk,
    pub suggestions: crate::input::Suggestions,
    pub motion: Motion,
    pub frames_total: u64,
    pub report: Option<crate::dump::Written>,
}

// ---------------------------------------------------------------------------------------

/// xrEnumerateApiLayerProperties: a runtime has no API layers, so the count is 0 and the
/// array is never written.
pub unsafe fn enumerate_api_layer_properties(a: EnumerateApiLayerProperties) -> Res {
    let _never_written = a.props;
    // SAFETY: count_out is checked for null.
    unsafe { two_call_count(0, a.capacity, a.count_out, "properties") }.map(|_| xr::Result::SUCCESS)
}

/// xrEnumerateInstanceExtensionProperties.
pub unsafe fn extension_properties(a: EnumerateInstanceExtensionProperties) -> Res {
    if !a.layer_name.is_null() {
        return Err(quiet(xr::Result::ERROR_API_LAYER_NOT_PRESENT));
    }
    let exts = offered(Config::hands_from_env());
    // SAFETY: the helper checks the pointers and writes only up to the capacity.
    unsafe {
        two_call_typed(
            exts.len(),
            a.capacity,
            a.count_out,
            a.props,
            "properties",
            |i, p| {
                write_fixed(&mut p.extension_name, exts[i].0);
                p.extension_version = exts[i].1;
            },
        )
    }
}

/// The extensions of `info` (all of them offered, else XR_ERROR_EXTENSION_NOT_PRESENT).
///
/// # Safety
/// `info.enabled_extension_names` must hold `enabled_extension_count` strings.
unsafe fn enabled_extensions(info: &xr::InstanceCreateInfo, hands: bool) -> Res<Exts> {
    let (names, count) = (info.enabled_extension_names, info.enabled_extension_count);
    // SAFETY: the application's array of enabledExtensionCount names.
    let names = unsafe { input_array(names, count, "enabledExtensionNames")? };
    let offer = offered(hands);
    let mut ext = Exts::default();
    for &name in names {
        // SAFETY: each name is a NUL-terminated string.
        let name = unsafe { c_str(name, "enabledExtensionNames[i]")? };
        if !offer.iter().any(|(n, _)| *n == name) {
            return Err(quiet(xr::Result::ERROR_EXTENSION_NOT_PRESENT));
        }
        match name.as_str() {
            EXT_VULKAN2 => ext.vulkan2 = true,
            EXT_TIMESPEC => ext.timespec = true,
            EXT_HANDS => ext.hands = true,
            _ => {}
        }
    }
    Ok(ext)
}

/// xrCreateInstance.
pub unsafe fn create_instance(a: CreateInstance) -> Res {
    // SAFETY: the loader passes the application's create info.
    let info = unsafe { typed_input(a.info, "createInfo")? };
    let out = output(a.out, "instance")?;
    check_no_flags(info.create_flags.into_raw(), "createFlags")?;
    let app = &info.application_info;
    match fixed_str(&app.application_name) {
        Some(n) if !n.is_empty() => {}
        _ => bail!(
            xr::Result::ERROR_NAME_INVALID,
            "applicationInfo.applicationName is empty or not NUL-terminated"
        ),
    }
    if fixed_str(&app.engine_name).is_none() {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "applicationInfo.engineName is not NUL-terminated"
        );
    }
    if app.api_version.major() != 1 || app.api_version.minor() != 0 {
        return Err(quiet(xr::Result::ERROR_API_VERSION_UNSUPPORTED));
    }
    let cfg = Config::from_env();
    // SAFETY: the application's array of enabledExtensionCount names.
    let ext = unsafe { enabled_extensions(info, cfg.hands)? };
    let motion = Motion::load(cfg.motion.as_deref());
    let mut rt = lock();
    let h = rt.new_handle();
    rt.instances.insert(
        h,
        Instance {
            cfg,
            ext,
            paths: Paths::default(),
            events: VecDeque::new(),
            violations: Vec::new(),
            system_fetched: false,
            vk: Default::default(),
            suggestions: Default::default(),
            motion,
            frames_total: 0,
            report: None,
        },
    );
    hand_out(out, h)
}

/// xrDestroyInstance.
pub unsafe fn destroy_instance(rt: &mut Runtime, a: DestroyInstance) -> Res {
    rt.instance(a.instance)?;
    destroy(rt, a.instance.into_raw());
    Ok(xr::Result::SUCCESS)
}

fn destroy(rt: &mut Runtime, raw: u64) {
    const CALL: &str = "xrDestroyInstance";
    let sessions = owned(&rt.sessions, |s| s.instance == raw);
    rt.leaked(raw, CALL, "", sessions.len(), "XrSession");
    for s in sessions {
        crate::session::destroy(rt, s);
    }
    let sets = owned(&rt.action_sets, |s| s.instance == raw);
    rt.leaked(raw, CALL, "", sets.len(), "XrActionSet");
    for s in sets {
        crate::input::destroy_set(rt, s);
    }
    let Some(inst) = rt.instances.remove(&raw) else {
        return;
    };
    eprintln!(
        "xr-headless: {} frames, {} violations",
        inst.frames_total,
        inst.violations.len()
    );
    if let Some(w) = &inst.report {
        w.rewrite_violations(&inst.violations);
    }
}

/// xrGetInstanceProperties.
pub unsafe fn get_instance_properties(rt: &mut Runtime, a: GetInstanceProperties) -> Res {
    rt.instance(a.instance)?;
    // SAFETY: the application's structure.
    let p = unsafe { typed_output(a.props, "instanceProperties")? };
    p.runtime_version = xr::Version::new(0, 1, 0);
    write_fixed(&mut p.runtime_name, RUNTIME_NAME);
    Ok(xr::Result::SUCCESS)
}

/// Writes the name of a value into the application's fixed-size buffer of `size`
/// characters (xrResultToString, xrStructureTypeToString).
fn to_string(
    rt: &mut Runtime,
    instance: xr::Instance,
    buffer: *mut c_char,
    size: usize,
    name: &str,
) -> Res {
    rt.instance(instance)?;
    let buffer = output(buffer, "buffer")?;
    // SAFETY: the buffer has `size` characters by contract.
    let dst = unsafe { std::slice::from_raw_parts_mut(buffer, size) };
    write_fixed(dst, name);
    Ok(xr::Result::SUCCESS)
}

/// xrResultToString.
pub unsafe fn result_to_string(rt: &mut Runtime, a: ResultToString) -> Res {
    let size = xr::MAX_RESULT_STRING_SIZE;
    to_string(rt, a.instance, a.buffer, size, &result_name(a.value))
}

/// xrStructureTypeToString.
pub unsafe fn structure_type_to_string(rt: &mut Runtime, a: StructureTypeToString) -> Res {
    let size = xr::MAX_STRUCTURE_NAME_SIZE;
    to_string(
        rt,
        a.instance,
        a.buffer,
        size,
        &structure_type_name(a.value),
    )
}

/// Writes an event into the application's XrEventDataBuffer.
fn write_event(data: &mut xr::EventDataBuffer, ev: &Event) {
    let session = xr::Handle::from_raw(ev.session);
    let data = data as *mut xr::EventDataBuffer;
    // SAFETY: the 4016-byte buffer holds any event structure.
    unsafe {
        match ev.kind {
            EventKind::State(state) => (data as *mut xr::EventDataSessionStateChanged).write(
                xr::EventDataSessionStateChanged {
                    ty: xr::StructureType::EVENT_DATA_SESSION_STATE_CHANGED,
                    next: std::ptr::null(),
                    session,
                    state,
                    time: xr::Time::from_nanos(ev.time),
                },
            ),
            EventKind::ProfileChanged => (data as *mut xr::EventDataInteractionProfileChanged)
                .write(xr::EventDataInteractionProfileChanged {
                    ty: xr::StructureType::EVENT_DATA_INTERACTION_PROFILE_CHANGED,
                    next: std::ptr::null(),
                    session,
                }),
        }
    }
}

/// xrPollEvent.
pub unsafe fn poll_event(rt: &mut Runtime, a: PollEvent) -> Res {
    let inst = rt.instance(a.instance)?;
    // SAFETY: the application's buffer.
    let data = unsafe { typed_output(a.data, "eventData")? };
    let Some(ev) = inst.events.pop_front() else {
        return Ok(xr::Result::EVENT_UNAVAILABLE);
    };
    if let (EventKind::State(state), Some(s)) = (&ev.kind, rt.sessions.get_mut(&ev.session)) {
        s.state = *state;
    }
    write_event(data, &ev);
    Ok(xr::Result::SUCCESS)
}

/// xrStringToPath.
pub unsafe fn string_to_path(rt: &mut Runtime, a: StringToPath) -> Res {
    let inst = rt.instance(a.instance)?;
    // SAFETY: the application passes a NUL-terminated string.
    let s = unsafe { c_str(a.s, "pathString")? };
    let out = output(a.out, "path")?;
    if !path_well_formed(&s) {
        bail!(
            xr::Result::ERROR_PATH_FORMAT_INVALID,
            "{s:?} is not a well-formed path"
        );
    }
    let id = inst.paths.intern(&s);
    // SAFETY: checked non-null.
    unsafe { *out = xr::Path::from_raw(id) };
    Ok(xr::Result::SUCCESS)
}

/// xrPathToString.
pub unsafe fn path_to_string(rt: &mut Runtime, a: PathToString) -> Res {
    let inst = rt.instance(a.instance)?;
    let Some(name) = inst.paths.name(a.path.into_raw()) else {
        bail!(
            xr::Result::ERROR_PATH_INVALID,
            "path {} is not a valid XrPath",
            a.path.into_raw()
        );
    };
    // SAFETY: the two-call helper checks the pointers.
    unsafe { two_call_str(name, a.capacity, a.count_out, a.buffer, "buffer") }
}

/// xrConvertTimespecTimeToTimeKHR.
// time_t and c_long are i64 only on 64-bit targets; the conversions keep 32-bit building.
#[allow(clippy::useless_conversion)]
pub unsafe fn timespec_to_time(rt: &mut Runtime, a: ConvertTimespecTimeToTimeKHR) -> Res {
    rt.instance(a.instance)?;
    // SAFETY: the application passes a valid timespec.
    let ts = unsafe { input(a.ts, "timespecTime")? };
    let out = output(a.out, "time")?;
    let ns = i64::from(ts.tv_sec)
        .checked_mul(1_000_000_000)
        .and_then(|v| v.checked_add(i64::from(ts.tv_nsec)));
    match ns {
        Some(ns) if ns > 0 && (0..1_000_000_000).contains(&i64::from(ts.tv_nsec)) => {
            // SAFETY: checked non-null.
            unsafe { *out = xr::Time::from_nanos(ns) };
            Ok(xr::Result::SUCCESS)
        }
        _ => bail!(
            xr::Result::ERROR_TIME_INVALID,
            "timespec {{{}, {}}} is not a valid time",
            ts.tv_sec,
            ts.tv_nsec
        ),
    }
}

/// xrConvertTimeToTimespecTimeKHR.
pub unsafe fn time_to_timespec(rt: &mut Runtime, a: ConvertTimeToTimespecTimeKHR) -> Res {
    rt.instance(a.instance)?;
    let out = output(a.out, "timespecTime")?;
    let ns = check_time(a.time, "time")?;
    // SAFETY: checked non-null.
    unsafe {
        (*out).tv_sec = (ns / 1_000_000_000) as libc::time_t;
        (*out).tv_nsec = (ns % 1_000_000_000) as libc::c_long;
    }
    Ok(xr::Result::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_rules() {
        assert!(path_well_formed("/user/hand/left"));
        assert!(path_well_formed(
            "/interaction_profiles/khr/simple_controller"
        ));
        assert!(!path_well_formed("user/hand"));
        assert!(!path_well_formed("/user/hand/"));
        assert!(!path_well_formed("/user//hand"));
        assert!(!path_well_formed("/User/hand"));
        assert!(!path_well_formed("/user/../hand"));
        assert!(!path_well_formed("/user/ha nd"));
        assert!(!path_well_formed(&format!("/{}", "a".repeat(300))));
    }

    #[test]
    fn paths_intern() {
        let mut p = Paths::default();
        let a = p.intern("/a");
        assert_eq!(p.intern("/a"), a);
        assert_ne!(p.intern("/b"), a);
        assert_eq!(p.name(a), Some("/a"));
        assert_eq!(p.name(0), None);
        assert_eq!(p.name(99), None);
    }
}
