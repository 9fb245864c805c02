//! `spacearm params`.

use super::resolve_default;
use anyhow::Context;
use clap::Args;
use spacearm::audit::{self, Published};
use spacearm::params::Params;
use std::path::{Path, PathBuf};

/// Arguments of `spacearm params`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  spacearm params\n  spacearm params --params params/my-vehicle.toml\n  spacearm params --json | jq '.findings[] | select(.consistent == false) | .id'\n\nFor each value the thesis printed (tables 3.3, 3.4, 3.5) the report shows the\nprinted value, the value derived from the parameter file, and the difference.\nThe audit then checks the printed tables against each other and says which\nentries are inconsistent, by how much, and what that means for the model."
)]
pub struct ParamsArgs {
    /// Vehicle parameter file (TOML) [default: params/abv.toml in the working folder if it is there, else the copy built into spacearm, bundled:/params/abv.toml].
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// The thesis's printed tables to compare with [default: params/thesis-published.toml in the working folder if it is there, else the built-in copy].
    #[arg(long, value_name = "FILE")]
    pub published: Option<PathBuf>,
    /// Print JSON instead of text: μ, the barycentric vectors per link, H⁺ at the home pose and the audit findings.
    #[arg(long, conflicts_with = "markdown")]
    pub json: bool,
    /// Print Markdown instead of text.
    #[arg(long)]
    pub markdown: bool,
}

/// Run it.
pub fn run(a: ParamsArgs) -> anyhow::Result<()> {
    let params_path = a
        .params
        .unwrap_or_else(|| resolve_default(Path::new("params/abv.toml")));
    let published_path = a
        .published
        .unwrap_or_else(|| resolve_default(Path::new("params/thesis-published.toml")));
    let params = Params::load(&params_path)?;
    let published = Published::load(&published_path)?;
    let report = audit::report(&params, &published).context("cannot derive the model")?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else if a.markdown {
        print!("{}", audit::render_markdown(&report));
    } else {
        print!("{}", audit::render_text(&report));
    }
    Ok(())
}
