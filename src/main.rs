mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    single_threaded_candle();
    if let Err(e) = quadseek::interrupt::install_handler() {
        eprintln!("warning: Ctrl-C will stop without a checkpoint: {e:#}");
    }
    match cli::run(cli::Cli::parse()) {
        Ok(code) => code,
        Err(error) if cli::was_interrupted(&error) => {
            // The command's own message says where the checkpoint is and how to go on.
            eprintln!("{error}");
            ExitCode::from(quadseek::interrupt::EXIT_CODE)
        }
        Err(error) => {
            eprintln!("error: {}", chain(&error));
            ExitCode::from(2)
        }
    }
}

/// The error and its causes, each said once: a cause already quoted by the message before
/// it (an OS error that its wrapper prints too) is not repeated.
fn chain(error: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in error.chain() {
        let part = cause.to_string();
        if text.contains(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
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

#[cfg(test)]
mod tests {
    use super::*;

    /// An error that prints its source and also returns it as its source.
    #[derive(Debug, thiserror::Error)]
    #[error("write failed: {0}")]
    struct Quoting(#[source] std::io::Error);

    #[test]
    fn an_os_error_quoted_by_its_wrapper_is_said_once() {
        let quoted = anyhow::Error::new(Quoting(std::io::Error::from_raw_os_error(28)));
        let text = chain(&quoted.context("cannot write run/checkpoint.safetensors"));
        assert_eq!(text.matches("os error 28").count(), 1, "{text}");
        let os = std::io::Error::from_raw_os_error(28);
        let plain = anyhow::Error::new(os).context("cannot write run/config.json");
        assert_eq!(
            chain(&plain),
            "cannot write run/config.json: No space left on device (os error 28)"
        );
    }
}
