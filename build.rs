//! Build script: compiles every GLSL shader in `shaders/` (`*.vert`, `*.frag`) to SPIR-V in
//! `OUT_DIR` with naga (no system shader compiler); a shader with a line `// variant: NAME`
//! is compiled a second time with `NAME` defined, to `FILE.NAME.spv`. A shader error fails the
//! build with the shader's file name and line. Must not touch anything outside `shaders/` and `OUT_DIR`.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    println!("cargo:rerun-if-changed=shaders");
    let out_dir = match std::env::var_os("OUT_DIR") {
        Some(d) => PathBuf::from(d),
        None => {
            println!("cargo:warning=OUT_DIR is not set");
            return ExitCode::FAILURE;
        }
    };
    let dir = Path::new("shaders");
    let mut entries: Vec<PathBuf> = match fs::read_dir(dir) {
        Ok(rd) => rd.filter_map(|e| e.ok().map(|e| e.path())).collect(),
        Err(e) => {
            eprintln!("error: cannot read shaders/: {e}");
            return ExitCode::FAILURE;
        }
    };
    entries.sort();
    let mut failed = false;
    for path in entries {
        let stage = match path.extension().and_then(|e| e.to_str()) {
            Some("vert") => naga::ShaderStage::Vertex,
            Some("frag") => naga::ShaderStage::Fragment,
            _ => continue,
        };
        println!("cargo:rerun-if-changed={}", path.display());
        let source = match fs::read_to_string(&path) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {}: {e}", path.display());
                failed = true;
                continue;
            }
        };
        let variants = source
            .lines()
            .filter_map(|l| l.trim().strip_prefix("// variant:"))
            .map(|v| Some(v.trim().to_string()));
        for variant in std::iter::once(None).chain(variants) {
            if let Err(msg) = compile(&path, &source, stage, variant.as_deref(), &out_dir) {
                // Cargo shows a build script's stderr when it fails; one block per shader.
                eprintln!("{msg}");
                failed = true;
            }
        }
    }
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

fn compile(
    path: &Path,
    source: &str,
    stage: naga::ShaderStage,
    variant: Option<&str>,
    out_dir: &Path,
) -> Result<(), String> {
    let shown = match variant {
        Some(v) => format!("{} ({v})", path.display()),
        None => path.display().to_string(),
    };
    let mut glsl = naga::front::glsl::Options::from(stage);
    if let Some(v) = variant {
        glsl.defines.insert(v.to_string(), "1".to_string());
    }
    let module = naga::front::glsl::Frontend::default()
        .parse(&glsl, source)
        .map_err(|e| {
            format!(
                "error: shader {shown} does not compile:\n{}",
                e.emit_to_string_with_path(source, &shown)
            )
        })?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| {
        format!(
            "error: shader {shown} is invalid:\n{}",
            e.emit_to_string_with_path(source, &shown)
        )
    })?;
    let mut options = naga::back::spv::Options {
        lang_version: (1, 3),
        ..naga::back::spv::Options::default()
    };
    // Shaders are written for Vulkan's clip space (Y down); naga must not flip Y.
    options
        .flags
        .remove(naga::back::spv::WriterFlags::ADJUST_COORDINATE_SPACE);
    let pipeline = naga::back::spv::PipelineOptions {
        shader_stage: stage,
        entry_point: "main".into(),
    };
    let words = naga::back::spv::write_vec(&module, &info, &options, Some(&pipeline))
        .map_err(|e| format!("error: shader {shown}: SPIR-V output failed: {e}"))?;
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| format!("error: {shown}: bad file name"))?;
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    let out = match variant {
        Some(v) => out_dir.join(format!("{name}.{v}.spv")),
        None => out_dir.join(format!("{name}.spv")),
    };
    fs::write(&out, bytes).map_err(|e| format!("error: {}: {e}", out.display()))
}
