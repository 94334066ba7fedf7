//! The `airpuppet` binary: parses the command line and maps errors to exit codes (all in `cli`).

fn main() {
    std::process::exit(airpuppet::cli::main());
}
