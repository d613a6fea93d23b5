//! `microcolony synchrony`: how fast the growth-rate noise erases the division rounds
//! (decision 0014), from the growth law alone.

use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use microcolony::config::{Config, NoiseDistribution};
use microcolony::growth::{self, GrowthParams, RoundSpread};
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum DistributionArg {
    Uniform,
    Gaussian,
    /// Both, one after the other.
    Both,
}

#[derive(Args, Debug, Clone)]
pub struct SynchronyArgs {
    /// Distribution of the growth-rate noise ξ.
    #[arg(long, value_enum, default_value_t = DistributionArg::Both)]
    pub distribution: DistributionArg,
    /// Width of ξ: half-width (uniform) or standard deviation (gaussian).
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true, value_parser = crate::values::non_negative)]
    pub noise: f64,
    /// Division rounds to follow (at most 20).
    #[arg(long, default_value_t = 20, allow_negative_numbers = true, value_parser = crate::values::at_least_one)]
    pub generations: usize,
    /// Colonies (lineage trees) averaged.
    #[arg(long, default_value_t = 200, allow_negative_numbers = true, value_parser = crate::values::at_least_one)]
    pub colonies: usize,
    /// Synchrony counts as lost once the division rate's modulation falls below this.
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true, value_parser = crate::values::fraction)]
    pub threshold: f64,
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = crate::values::seed)]
    pub seed: u64,
    /// Also write the table as CSV.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn synchrony(args: &SynchronyArgs) -> Result<()> {
    if !(1..=20).contains(&args.generations) {
        bail!("--generations must lie in 1..=20 (a round of generation 20 has 524,288 divisions)");
    }
    if args.colonies == 0 {
        bail!("--colonies must be at least 1");
    }
    let dists: Vec<NoiseDistribution> = match args.distribution {
        DistributionArg::Uniform => vec![NoiseDistribution::Uniform],
        DistributionArg::Gaussian => vec![NoiseDistribution::Gaussian],
        DistributionArg::Both => vec![NoiseDistribution::Uniform, NoiseDistribution::Gaussian],
    };
    let base = Config::default();
    let mut rows: Vec<(NoiseDistribution, RoundSpread)> = Vec::new();
    for d in dists {
        let mut c = base.clone();
        c.cell.growth_noise = args.noise;
        c.cell.growth_noise_distribution = d;
        c.validate()?;
        let p = GrowthParams::from_config(&c);
        let r = growth::synchrony_from_seed(&p, args.generations, args.colonies, args.seed);
        let name = microcolony::config::name(&d);
        println!(
            "{name}, noise {} ({}), τ = {} min, {} colonies:",
            args.noise,
            if d == NoiseDistribution::Uniform {
                "half-width"
            } else {
                "SD"
            },
            c.cell.doubling_time_min,
            args.colonies
        );
        println!("  round  divisions  mean (min)  SD (min)  SD/τ    modulation");
        for s in &r {
            println!(
                "  {:5}  {:9}  {:10.1}  {:8.2}  {:.3}   {:.3}",
                s.generation,
                s.divisions,
                s.mean_min,
                s.sd_min,
                s.sd_min / c.cell.doubling_time_min,
                s.modulation
            );
        }
        match growth::synchrony_lost_at(&r, args.threshold) {
            Some(g) => println!(
                "  synchrony lost (modulation < {}) at generation {g}\n",
                args.threshold
            ),
            None => println!(
                "  synchrony not lost (modulation ≥ {}) within {} generations\n",
                args.threshold, args.generations
            ),
        }
        rows.extend(r.into_iter().map(|s| (d, s)));
    }
    if let Some(path) = &args.out {
        let mut w = csv::Writer::from_path(path)?;
        w.write_record([
            "distribution",
            "noise",
            "generation",
            "divisions",
            "colonies",
            "mean_min",
            "sd_min",
            "modulation",
        ])?;
        for (d, s) in &rows {
            w.write_record([
                microcolony::config::name(d),
                args.noise.to_string(),
                s.generation.to_string(),
                s.divisions.to_string(),
                s.colonies.to_string(),
                s.mean_min.to_string(),
                s.sd_min.to_string(),
                s.modulation.to_string(),
            ])?;
        }
        w.flush()?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
