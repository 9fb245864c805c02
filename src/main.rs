//! The `spacearm` command. It only parses arguments and reports errors; the
//! work happens in the library.

mod cli;

use clap::Parser;

fn main() -> std::process::ExitCode {
    // Ctrl-C stops every command, even one started with SIGINT ignored.
    spacearm::io::interrupt::install();
    let parsed = cli::Cli::parse();
    match cli::run(parsed) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // Broken pipe (e.g. `spacearm params | head`) is not an error.
            if e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) {
                return std::process::ExitCode::SUCCESS;
            }
            eprintln!("error: {}", cli::error_text(&e));
            std::process::ExitCode::FAILURE
        }
    }
}
