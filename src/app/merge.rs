//! `merge`: combine the partial results of shards (DIR/partial.json each) into one result.

use super::run::{finish, write};
use super::{load_scenario, require_noisy, AppError, RunOutput, ScenarioSource};
use crate::ensemble;
use crate::io::{WriteError, PARTIAL, RESULT};
use std::path::PathBuf;

/// What `forcelattice merge DIR... --out DIR` does (its flags, as clap parses them).
#[derive(Clone, Debug, clap::Args)]
pub struct MergeOptions {
    /// Shard output directories, each holding a partial.json. Example: out/s0 out/s1
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output directory of the merged result. Example: --out out/all
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace an existing result.json in the output directory.
    #[arg(long)]
    pub overwrite: bool,
    /// Do not write SVG plots (result.json and the CSV tables are still written).
    #[arg(long)]
    pub no_plots: bool,
}

/// Read every shard's partial.json, check they fit together and their scenario, and write the
/// merged result (means, standard errors, pictures) into `opts.out`.
pub fn merge(opts: &MergeOptions) -> Result<RunOutput, AppError> {
    let parts = opts
        .dirs
        .iter()
        .map(|d| ensemble::read_partial(&d.join(PARTIAL)))
        .collect::<Result<Vec<_>, _>>()?;
    let merged = ensemble::merge(&parts)?;
    let origin = "merged partial results";
    let sc = load_scenario(ScenarioSource::Recorded {
        value: &merged.scenario,
        origin,
    })?;
    require_noisy(&sc, origin)?;
    // run's checks; the shards' cost was admitted when they ran, the machine's memory is checked
    super::preflight(&sc)?.admit(true)?;
    if opts.out.join(RESULT).exists() && !opts.overwrite {
        return Err(WriteError::ExistsMerge(opts.out.clone()).into());
    }
    let c = finish(&sc, merged, 0.0, 0)?;
    write(&sc, &opts.out, c, opts.overwrite, !opts.no_plots)
}
