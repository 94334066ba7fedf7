//! `airpuppet devices`: one line each for the tracking service, the SpaceMouse devices and the
//! OpenXR runtime. Short timeouts throughout; never hangs. Reporting only.

use std::time::Duration;

use clap::Args;

use super::{CmdResult, Failure};
use crate::input::leap::{self, LeapUrl};
use crate::input::{spacemouse, xr_runtime};

#[derive(Args, Debug)]
pub struct DevicesArgs {
    /// The tracking service to ask (default ws://127.0.0.1:6437/v6.json).
    #[arg(long)]
    pub leap_url: Option<String>,
}

/// How long the tracking service gets to connect and to greet.
const LEAP_TIMEOUT: Duration = Duration::from_millis(500);

pub fn run(a: DevicesArgs) -> CmdResult {
    super::stream::init_logging();
    let url = match &a.leap_url {
        Some(u) => {
            LeapUrl::parse_explicit(u).map_err(|e| Failure::bad(format!("--leap-url {e}")))?
        }
        None => LeapUrl::default_local(),
    };
    match leap::probe(&url, LEAP_TIMEOUT) {
        Ok(Some(greeting)) => {
            let one_line: String = greeting
                .chars()
                .filter(|c| !c.is_control())
                .take(200)
                .collect();
            println!("leap: {} answers: {one_line}", url.url);
        }
        Ok(None) => println!(
            "leap: {} answers (no message within {} ms)",
            url.url,
            LEAP_TIMEOUT.as_millis()
        ),
        Err(e) => println!("leap: {} not reachable ({e})", url.url),
    }
    match spacemouse::enumerate() {
        Ok(list) if list.is_empty() => println!("spacemouse: none found"),
        Ok(list) => {
            for d in list {
                println!(
                    "spacemouse: {} ({:04x}:{:04x}) at {}",
                    d.product,
                    d.vendor_id,
                    d.product_id,
                    d.path.to_string_lossy()
                );
            }
        }
        Err(e) => println!("spacemouse: {e}"),
    }
    match xr_runtime::find_runtime() {
        Ok(m) => {
            println!(
                "openxr: runtime {} ({}; library {})",
                m.name.as_deref().unwrap_or("(unnamed)"),
                m.manifest.display(),
                m.library_path.as_deref().unwrap_or("not named")
            );
            match crate::xr::system::probe() {
                Ok(line) => println!("openxr: the runtime answers: {line}"),
                Err(why) => println!("openxr: the runtime does not answer: {why}"),
            }
        }
        Err(checked) => {
            let list: Vec<String> = checked.iter().map(|p| p.display().to_string()).collect();
            println!(
                "openxr: no runtime installed (no manifest at {})",
                list.join(", ")
            );
        }
    }
    Ok(())
}
