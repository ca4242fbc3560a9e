//! `repose bench`: engine throughput on the LIGGGHTS benchmark bed.

use clap::Args;

use super::{print_json, with_threads};
use repose::experiment::bench::{BenchSetup, run_bench};

/// Flags of `repose bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Number of spheres.
    #[arg(long, default_value_t = 3500)]
    spheres: usize,
    /// Timed steps.
    #[arg(long, default_value_t = 20_000)]
    steps: u64,
    /// Settling steps before timing (LIGGGHTS settles 70000).
    #[arg(long, default_value_t = 70_000)]
    settle_steps: u64,
    /// Verlet skin, m.
    #[arg(long, default_value_t = 1e-3)]
    skin_m: f64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Seed of the random insertion.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Keep the worker threads' shares where the work weights put them instead of balancing them by
    /// their measured busy times (for comparisons; the results are the same).
    #[arg(long)]
    fixed_shares: bool,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

/// Runs the subcommand.
pub fn run(a: BenchArgs) -> anyhow::Result<i32> {
    let setup = BenchSetup {
        spheres: a.spheres,
        settle_steps: a.settle_steps,
        steps: a.steps,
        skin_m: a.skin_m,
        seed: a.seed,
        fixed_shares: a.fixed_shares,
        ..BenchSetup::default()
    };
    let threads = a.threads;
    let (result, n) = with_threads(threads, || run_bench(&setup, threads.unwrap_or(0)))?;
    let mut result = result?;
    result.threads = n;
    if a.json {
        print_json(&result)?;
    } else {
        let p = &result.phases_ns_per_sphere_step;
        println!(
            "{} spheres, {} steps, {} thread(s): {:.1} ns per sphere-step ({:.3e} sphere-steps/s)",
            result.spheres,
            result.steps,
            result.threads,
            result.ns_per_sphere_step,
            result.sphere_steps_per_s
        );
        println!(
            "phases (ns/sphere-step): integrate {:.1}, neighbour {:.1}, pairs {:.1}, walls {:.1}, accumulate {:.1}",
            p.integrate, p.neighbor, p.pairs, p.walls, p.accumulate
        );
        println!(
            "contacts/sphere {:.2}, candidate pairs/sphere {:.2}, rebuilds {}, KE {:.3e} J, bed top {:.4} m, settle {:.1} s",
            result.contacts_per_sphere,
            result.neighbor_pairs_per_sphere,
            result.neighbor_builds,
            result.kinetic_energy_j,
            result.bed_top_m,
            result.settle_wall_s
        );
    }
    Ok(0)
}
