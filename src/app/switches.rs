//! The environment switches of the renderer (`AIRPUPPET_VALIDATION`, `AIRPUPPET_GPU`,
//! `AIRPUPPET_MSAA`, `AIRPUPPET_LAYER_CACHE`, `AIRPUPPET_UI_CACHE`; `docs/rendering.md`), read
//! once at start-up into a [`RenderOptions`] that the front ends hand to every renderer. The
//! only place these are read; must not create anything.

use crate::gpu::{RenderOptions, Validation};

/// The switches as the process's environment sets them.
pub fn render_options() -> RenderOptions {
    render_options_from(|name| std::env::var(name).ok())
}

/// The switches as `lookup` gives their values by name (`None`: unset). Values not understood
/// leave the default: validation by build type, any device, the device's own sample count,
/// both caches on (only `0` turns a cache off).
pub fn render_options_from(lookup: impl Fn(&str) -> Option<String>) -> RenderOptions {
    let validation = match lookup("AIRPUPPET_VALIDATION").as_deref() {
        Some("1" | "true" | "on") => Validation::Required,
        Some("0" | "false" | "off") => Validation::Off,
        _ => Validation::default(),
    };
    let msaa = match lookup("AIRPUPPET_MSAA").as_deref().map(str::trim) {
        Some("1") => Some(1),
        Some("2") => Some(2),
        Some("4") => Some(4),
        _ => None,
    };
    let off = |name: &str| lookup(name).is_some_and(|v| v == "0");
    RenderOptions {
        validation,
        device_filter: lookup("AIRPUPPET_GPU"),
        msaa,
        layer_cache: !off("AIRPUPPET_LAYER_CACHE"),
        ui_cache: !off("AIRPUPPET_UI_CACHE"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from(pairs: &[(&str, &str)]) -> RenderOptions {
        render_options_from(|name| {
            pairs
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v.to_string())
        })
    }

    #[test]
    fn unset_switches_give_the_defaults() {
        assert_eq!(from(&[]), RenderOptions::default());
    }

    #[test]
    fn each_switch_sets_its_field() {
        let o = from(&[
            ("AIRPUPPET_VALIDATION", "1"),
            ("AIRPUPPET_GPU", "llvmpipe"),
            ("AIRPUPPET_MSAA", " 2 "),
            ("AIRPUPPET_LAYER_CACHE", "0"),
            ("AIRPUPPET_UI_CACHE", "0"),
        ]);
        assert_eq!(o.validation, Validation::Required);
        assert_eq!(o.device_filter.as_deref(), Some("llvmpipe"));
        assert_eq!(o.msaa, Some(2));
        assert!(!o.layer_cache);
        assert!(!o.ui_cache);
        assert_eq!(
            from(&[("AIRPUPPET_VALIDATION", "off")]).validation,
            Validation::Off
        );
    }

    #[test]
    fn values_not_understood_keep_the_defaults() {
        let o = from(&[
            ("AIRPUPPET_VALIDATION", "maybe"),
            ("AIRPUPPET_MSAA", "3"),
            ("AIRPUPPET_LAYER_CACHE", "1"),
            ("AIRPUPPET_UI_CACHE", "no"),
        ]);
        assert_eq!(o, RenderOptions::default());
    }
}
