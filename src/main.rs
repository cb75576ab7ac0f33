use std::process::ExitCode;

use clap::Parser;
use quadseek_learn::interrupt;

fn main() -> ExitCode {
    single_threaded_candle();
    if let Err(e) = interrupt::install_handler() {
        eprintln!("warning: Ctrl-C will stop without a checkpoint: {e:#}");
    }
    match quadseek::run(quadseek::Cli::parse()) {
        Ok(code) => code,
        Err(error) if quadseek::was_interrupted(&error) => {
            // The command's own message says where the checkpoint is and how to go on.
            eprintln!("{error}");
            ExitCode::from(interrupt::EXIT_CODE)
        }
        Err(error) => {
            eprintln!("error: {}", quadseek::error_message(&error));
            ExitCode::from(2)
        }
    }
}

/// candle's CPU kernels size their thread pools from `RAYON_NUM_THREADS` and, when it is
/// unset, re-read `/proc/cpuinfo` on every matrix product (measured: 9 % of a PPO run).
/// One thread is also faster for these small networks (BENCHMARKS.md), so default to it;
/// a value set by the user is kept.
fn single_threaded_candle() {
    for var in ["RAYON_NUM_THREADS", "CANDLE_NUM_THREADS"] {
        if std::env::var_os(var).is_none() {
            // SAFETY: the first statement of `main`, before any other thread exists.
            unsafe { std::env::set_var(var, "1") };
        }
    }
}
