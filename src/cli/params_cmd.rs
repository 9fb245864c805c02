//! `spacearm params`.

use super::resolve_default;
use anyhow::Context;
use clap::Args;
use spacearm::audit::{self, Published};
use spacearm::params::Params;
use std::path::PathBuf;

/// Arguments of `spacearm params`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  spacearm params\n  spacearm params --params params/my-vehicle.toml\n  spacearm params --json | jq '.findings[] | select(.consistent == false) | .id'\n\nFor each value the thesis printed (tables 3.3, 3.4, 3.5) the report shows the\nprinted value, the value derived from the parameter file, and the difference.\nThe audit then checks the printed tables against each other and says which\nentries are inconsistent, by how much, and what that means for the model."
)]
pub struct ParamsArgs {
    /// Vehicle parameter file (TOML).
    #[arg(long, default_value = "params/abv.toml", value_name = "FILE")]
    pub params: PathBuf,
    /// The thesis's printed tables to compare with.
    #[arg(long, default_value = "params/thesis-published.toml", value_name = "FILE")]
    pub published: PathBuf,
    /// Print JSON instead of text: μ, the barycentric vectors per link, H⁺ at the home pose and the audit findings.
    #[arg(long, conflicts_with = "markdown")]
    pub json: bool,
    /// Print Markdown instead of text.
    #[arg(long)]
    pub markdown: bool,
}

/// Run it.
pub fn run(a: ParamsArgs) -> anyhow::Result<()> {
    let params = Params::load(&resolve_default(&a.params))?;
    let published = Published::load(&resolve_default(&a.published))?;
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
