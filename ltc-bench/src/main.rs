//! The `ltc-bench` binary: [`ltc_bench::cli_main`] with mimalloc as the allocator.

use std::process::ExitCode;

/// mimalloc instead of the system allocator: the physics step allocates and frees small buffers every step, and
/// with mimalloc `bench env` ran ~10 % faster with 64 envs and ~3 % with one (`docs/physics.md`).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    ltc_bench::cli_main()
}
