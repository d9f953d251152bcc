//! Running a study: shard selection, resume, a pool of independent cases (each
//! single-threaded), per-case files written as each case finishes (`writer`), progress with a
//! heartbeat of long cases, and the combined summaries and report at the end. The output
//! folder's layout, lock and owner are `folder`'s.

use super::case::run_case_observed;
use super::config::Study;
use super::folder::{self, fields_file, history_file, path_file, summary_file, vtu_file, Lock};
use super::grid::Case;
use super::writer::{combine, template, write_case};
use super::StudyError;
use crate::output::{self, OutputError};
use crate::solver::{Observer, Progress};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Duration;

/// Shard K of N: the cases whose 0-based grid index i has i mod N = K − 1. K counts from 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 1-based shard number, 1 ≤ K ≤ N.
    pub number: usize,
    /// Number of shards N.
    pub count: usize,
}

impl Shard {
    /// Whether the case with 0-based grid index `index` is in this shard.
    pub fn selects(&self, index: usize) -> bool {
        index % self.count == self.number - 1
    }

    /// The shard of a Slurm array task, from `SLURM_ARRAY_TASK_ID`, `_MIN`, `_STEP` (default 1)
    /// and `_COUNT` as `var` reads them: K = (id − min)/step + 1, N = count.
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Shard, String> {
        let read = |name: &str| -> Result<usize, String> {
            let text = var(name).ok_or_else(|| {
                format!("--shard slurm: {name} is not set (run it as a task of an sbatch --array job)")
            })?;
            text.trim().parse().map_err(|_| format!("--shard slurm: {name} = '{text}' is not a whole number"))
        };
        let (id, min, count) =
            (read("SLURM_ARRAY_TASK_ID")?, read("SLURM_ARRAY_TASK_MIN")?, read("SLURM_ARRAY_TASK_COUNT")?);
        let step = if var("SLURM_ARRAY_TASK_STEP").is_some() { read("SLURM_ARRAY_TASK_STEP")?.max(1) } else { 1 };
        if id < min || (id - min) % step != 0 {
            return Err(format!("--shard slurm: task id {id} is not min {min} + a multiple of step {step}"));
        }
        Shard::new((id - min) / step + 1, count)
    }

    /// Shard K of N, or why not.
    pub fn new(number: usize, count: usize) -> Result<Shard, String> {
        if count == 0 || number == 0 || number > count {
            let hint = if number == 0 && count > 0 { " (shards count from 1: the first is 1/N)" } else { "" };
            return Err(format!("--shard K/N needs 1 <= K <= N, got {number}/{count}{hint}"));
        }
        Ok(Shard { number, count })
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    /// `K/N`, or `slurm` for the array task's shard from the environment.
    fn from_str(s: &str) -> Result<Self, String> {
        if s.trim() == "slurm" {
            return Shard::from_slurm(|name| std::env::var(name).ok());
        }
        let (k, n) = s.split_once('/').ok_or_else(|| format!("--shard expects K/N (or slurm), got '{s}'"))?;
        let number = k.trim().parse().map_err(|_| format!("--shard: '{k}' is not a whole number"))?;
        let count = n.trim().parse().map_err(|_| format!("--shard: '{n}' is not a whole number"))?;
        Shard::new(number, count)
    }
}

/// How to run a study.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads (cases in parallel).
    pub jobs: usize,
    /// Threads evaluating elements inside each case (1: none; results do not depend on it).
    pub threads_per_case: usize,
    /// Skip complete cases.
    pub resume: bool,
    /// Run one shard only.
    pub shard: Option<Shard>,
    /// No progress output.
    pub quiet: bool,
    /// Write into a folder that holds another study's outputs.
    pub force: bool,
}

impl RunOptions {
    /// Everything in `out` with `jobs` workers, no shard, no resume, quiet.
    pub fn quiet(out: impl Into<PathBuf>, jobs: usize) -> RunOptions {
        RunOptions { out: out.into(), jobs, threads_per_case: 1, resume: false, shard: None, quiet: true, force: false }
    }
}

/// What a run (or a merge) did, by the cases' outcomes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunStats {
    /// Cases selected (after sharding; a merge: the study's cases).
    pub selected: usize,
    /// Skipped as complete (--resume).
    pub skipped: usize,
    /// Solved in this run.
    pub ran: usize,
    /// Solved to a stable equilibrium (`converged`).
    pub stable: usize,
    /// Solved to an equilibrium with negative pivots (`converged_unstable`).
    pub saddle: usize,
    /// Solved but not converged (a budget, divergence, a failed factorization).
    pub failed: usize,
    /// Could not be set up (`setup_failed`).
    pub setup_failed: usize,
    /// Selected cases with no finished outputs (a merge of some shards only).
    pub missing: Vec<String>,
    /// Wall time of the whole run, s.
    pub wall_s: f64,
}

impl RunStats {
    /// Count a case by its outcome.
    pub fn count(&mut self, outcome: &str) {
        match outcome {
            "converged" => self.stable += 1,
            "converged_unstable" => self.saddle += 1,
            "setup_failed" => self.setup_failed += 1,
            _ => self.failed += 1,
        }
    }

    /// Cases with a summary: stable, saddles, not converged and set-up failures.
    pub fn finished(&self) -> usize {
        self.stable + self.saddle + self.failed + self.setup_failed
    }

    /// Whether `--strict` lets it pass: every selected case there and stable.
    pub fn strict_ok(&self) -> bool {
        self.missing.is_empty() && self.saddle == 0 && self.failed == 0 && self.setup_failed == 0
    }

    /// `N stable, N saddles, N not converged, N set-up failures` (and the missing).
    pub fn outcomes(&self) -> String {
        let mut s = format!(
            "{} stable, {} saddles, {} not converged, {} set-up failures",
            self.stable, self.saddle, self.failed, self.setup_failed
        );
        if !self.missing.is_empty() {
            s.push_str(&format!(", {} missing", self.missing.len()));
        }
        s
    }
}

/// True when a case's outputs are all on disk.
fn complete(study: &Study, out: &Path, case: &Case) -> bool {
    summary_file(out, &case.id).is_file()
        && (!study.output.history || history_file(out, &case.id).is_file())
        && (!study.output.fields || fields_file(out, &case.id).is_file())
        && (!study.output.vtu || vtu_file(out, &case.id).is_file())
        && (case.params.levels(&crate::scene::PATH).is_empty()
            || (path_file(out, &case.id).is_file()
                && (!study.output.vtu || out.join("vtu").join(format!("{}.pvd", case.id)).is_file())))
}

/// How often a long case reports on a terminal.
const HEARTBEAT: Duration = Duration::from_secs(15);

/// A case's heartbeat: its iteration, residual and energy, printed above the progress bar.
struct Heartbeat<'b> {
    bar: &'b ProgressBar,
    label: String,
}

impl Observer for Heartbeat<'_> {
    fn heartbeat(&mut self, p: &Progress) {
        self.bar.println(format!(
            "  {}: {} {}, R = {:.2e}, E = {:.4e} mJ, {:.0} s",
            self.label,
            p.count,
            p.iteration.label(),
            p.residual,
            p.strain_energy,
            p.elapsed_s
        ));
    }
}

/// The progress bar on a terminal (none when quiet or redirected: one line per case then).
fn progress_bar(total: usize, quiet: bool) -> Option<ProgressBar> {
    (!quiet && std::io::stderr().is_terminal()).then(|| {
        let b = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} cases  {msg}  [{elapsed_precise}, ETA {eta}]")
                .expect("valid template"),
        );
        b
    })
}

/// The line a finished case prints: its outcome and what it spent, per iteration kind.
fn case_line(k: usize, total: usize, case: &Case, m: &super::case::CaseMetrics) -> String {
    let spent: Vec<String> = [
        ("DR steps", m.dr_steps),
        ("Newton iterations", m.nr_iterations),
        ("descent iterations", m.descent_iterations),
    ]
    .iter()
    .filter(|(_, n)| *n > 0)
    .map(|(label, n)| format!("{n} {label}"))
    .collect();
    let spent = if spent.is_empty() { "no iterations".to_string() } else { spent.join(", ") };
    format!("[{k}/{total}] {} {} ({spent}, {:.2} s)", case.id, m.outcome, m.wall_s)
}

/// Solve and write one case; returns its summary metrics.
fn process(
    study: &Study,
    opts: &RunOptions,
    case: &Case,
    bar: Option<&ProgressBar>,
) -> Result<super::case::CaseMetrics, OutputError> {
    let mut threaded;
    let case = if opts.threads_per_case > 1 {
        threaded = case.clone();
        threaded.solver.threads = opts.threads_per_case;
        &threaded
    } else {
        case
    };
    let mut beat = bar.map(|bar| Heartbeat { bar, label: format!("case {} ({})", case.id, case.describe()) });
    let observer = beat.as_mut().map(|b| (b as &mut dyn Observer, HEARTBEAT));
    let (mut result, err) = run_case_observed(case, study.output.section_at, observer);
    if let Some(e) = &err {
        result.metrics.outcome = "setup_failed".into();
        result.metrics.error = Some(e.to_string());
        if !opts.quiet {
            let line = format!("case {}: set-up failed: {e}", case.id);
            match bar {
                Some(b) => b.println(line),
                None => eprintln!("{line}"),
            }
        }
    }
    write_case(study, &opts.out, case, &mut result)?;
    Ok(result.metrics)
}

/// Run the cases of `todo` on `opts.jobs` threads; each case's outcome is counted in `stats`.
fn solve_all(study: &Study, opts: &RunOptions, todo: &[&Case], stats: &Mutex<RunStats>) -> Result<(), StudyError> {
    let total = todo.len();
    let bar = progress_bar(total, opts.quiet);
    let (done, running) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let write_errors: Mutex<Vec<OutputError>> = Mutex::new(Vec::new());
    let status = |b: &ProgressBar| {
        let s = stats.lock().expect("no panics while holding the lock");
        b.set_message(format!("{}, {} running", s.outcomes(), running.load(Ordering::Relaxed)));
    };
    let one = |case: &Case| {
        running.fetch_add(1, Ordering::Relaxed);
        if let Some(b) = &bar {
            status(b);
        }
        let metrics = process(study, opts, case, bar.as_ref());
        running.fetch_sub(1, Ordering::Relaxed);
        let k = done.fetch_add(1, Ordering::Relaxed) + 1;
        let line = match metrics {
            Ok(m) => {
                stats.lock().expect("no panics while holding the lock").count(&m.outcome);
                case_line(k, total, case, &m)
            }
            Err(e) => {
                let line = format!("[{k}/{total}] {}: {e}", case.id);
                write_errors.lock().expect("no panics while holding the lock").push(e);
                line
            }
        };
        match &bar {
            Some(b) => {
                b.inc(1);
                status(b);
            }
            None if !opts.quiet => eprintln!("{line}"),
            None => {}
        }
    };
    // Cases are solved on plain threads pulling from a shared index, never on rayon workers:
    // a rayon worker that waits for another pool (polars' writer, a case's element threads)
    // runs queued jobs of its own pool meanwhile, so cases would nest on its stack (a stack
    // overflow at 2 500 cases) and finished cases would not be written until the nested ones
    // return (issue 14). The index keeps grid order; results do not depend on the threads.
    let next = AtomicUsize::new(0);
    let workers = opts.jobs.max(1).min(total.max(1));
    std::thread::scope(|scope| -> Result<(), StudyError> {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                std::thread::Builder::new().name(format!("wrinkle-case-{w}")).spawn_scoped(scope, || loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(case) = todo.get(i) else { break };
                    one(case);
                })
            })
            .collect();
        for h in handles {
            h.map_err(|e| StudyError::Unwritable {
                path: opts.out.clone(),
                message: format!("cannot start a worker thread: {e}"),
            })?;
        }
        Ok(())
    })?;
    if let Some(b) = &bar {
        b.finish();
    }
    match write_errors.into_inner().expect("pool finished").into_iter().next() {
        Some(e) => Err(StudyError::Output(e)),
        None => Ok(()),
    }
}

/// The outcome of a finished case as its summary file has it (a case skipped by --resume).
pub(super) fn recorded_outcome(out: &Path, id: &str) -> Option<String> {
    let df = output::parquet::read(&summary_file(out, id)).ok()?;
    df.column("outcome").ok()?.str().ok()?.get(0).map(str::to_string)
}

/// Run (the selected shard of) a study.
pub fn run(study: &Study, opts: &RunOptions) -> Result<RunStats, StudyError> {
    let t0 = std::time::Instant::now();
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| StudyError::Unwritable { path: opts.out.clone(), message: e.to_string() })?;
    let _lock = Lock::take(&opts.out)?;
    folder::check_owner(&opts.out, &study.name, opts.force)?;
    folder::prepare(&opts.out, study.output.vtu)?;
    output::atomic_write_text(&opts.out.join("study.toml"), &study.resolved_toml())?;
    let cases: Vec<Case> =
        study.cases().into_iter().filter(|c| opts.shard.is_none_or(|s| s.selects(c.index))).collect();
    let todo: Vec<&Case> = cases.iter().filter(|c| !(opts.resume && complete(study, &opts.out, c))).collect();
    let stats = Mutex::new(RunStats {
        selected: cases.len(),
        skipped: cases.len() - todo.len(),
        ran: todo.len(),
        ..RunStats::default()
    });
    solve_all(study, opts, &todo, &stats)?;
    let mut stats = stats.into_inner().expect("pool finished");
    // The skipped cases' outcomes, from their summaries, so that the counts cover the selection.
    for case in cases.iter().filter(|c| !todo.iter().any(|t| t.id == c.id)) {
        if let Some(outcome) = recorded_outcome(&opts.out, &case.id) {
            stats.count(&outcome);
        }
    }
    let ids: Vec<String> = cases.iter().map(|c| c.id.clone()).collect();
    finish(study, &opts.out, &ids)?;
    stats.wall_s = t0.elapsed().as_secs_f64();
    Ok(stats)
}

/// The folder-wide outputs of the cases `ids`: summaries, ensemble, ParaView collection, report.
pub(super) fn finish(study: &Study, out: &Path, ids: &[String]) -> Result<(), StudyError> {
    combine(out, study, ids, template(study).as_ref())?;
    super::ensemble::write(out, study)?;
    if study.output.vtu {
        let by_id: Vec<(String, f64)> = study
            .cases()
            .into_iter()
            .filter(|c| ids.contains(&c.id))
            .map(|c| {
                let load = crate::scene::load(&c.params);
                (c.id, load)
            })
            .collect();
        crate::output::vtu::write_collection(out, &by_id)?;
    }
    super::report::write_report(out)
}
