//! Running a study: shard selection, resume, a rayon pool of independent cases (each
//! single-threaded), per-case files written as each case finishes, progress, and the combined
//! `summary.parquet` / `history.parquet` at the end. `merge` combines shard outputs.
//!
//! Layout under the output folder:
//! ```text
//! study.toml                     resolved study
//! summary.parquet                one row per case (this run's selection)
//! history.parquet                convergence histories
//! report.md, plots/*.png         tables and figures (see `report`)
//! path.parquet                   one row per level of every case with a load path
//! fields/<case_id>.nc            final fields (NetCDF-3, 64-bit offset)
//! fields/<case_id>.path.nc       every level of a load path (record dimension `level`)
//! cases/<case_id>.summary.parquet, cases/<case_id>.history.parquet, cases/<case_id>.path.parquet
//!                                per-case results; the summary file is written last and marks
//!                                the case complete for --resume
//! ```

use super::case::{run_case, CaseResult};
use super::config::Study;
use super::grid::Case;
use super::records::summary_record;
use super::StudyError;
use crate::output::{self, netcdf, parquet, OutputError};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// A shard I of N: cases whose index ≡ I (mod N).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard index.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (i, n) = s.split_once('/').ok_or_else(|| format!("--shard expects I/N, got '{s}'"))?;
        let index: usize = i.trim().parse().map_err(|_| format!("--shard: '{i}' is not a whole number"))?;
        let count: usize = n.trim().parse().map_err(|_| format!("--shard: '{n}' is not a whole number"))?;
        if count == 0 || index >= count {
            return Err(format!("--shard I/N needs 0 <= I < N, got {index}/{count}"));
        }
        Ok(Shard { index, count })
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
}

/// What a run did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunStats {
    /// Cases selected (after sharding).
    pub selected: usize,
    /// Skipped as complete (--resume).
    pub skipped: usize,
    /// Solved in this run.
    pub ran: usize,
    /// Solved but not converged.
    pub not_converged: usize,
    /// Could not be set up.
    pub setup_failed: usize,
    /// Wall time of the whole run, s.
    pub wall_s: f64,
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> StudyError {
    StudyError::Output(OutputError::Io { path: path.to_path_buf(), message: e.to_string() })
}

fn summary_file(out: &Path, id: &str) -> PathBuf {
    out.join("cases").join(format!("{id}.summary.parquet"))
}

fn history_file(out: &Path, id: &str) -> PathBuf {
    out.join("cases").join(format!("{id}.history.parquet"))
}

fn path_file(out: &Path, id: &str) -> PathBuf {
    out.join("cases").join(format!("{id}.path.parquet"))
}

fn path_fields_file(out: &Path, id: &str) -> PathBuf {
    out.join("fields").join(format!("{id}.path.nc"))
}

fn fields_file(out: &Path, id: &str) -> PathBuf {
    out.join("fields").join(format!("{id}.nc"))
}

fn vtu_file(out: &Path, id: &str) -> PathBuf {
    out.join("vtu").join(format!("{id}.vtu"))
}

/// Create the output folders and prove each one writable, before anything is solved; remove
/// the temporary files a killed run left behind (`output::temporary_path`: `.NAME.tmp-PID`).
pub fn prepare_output(out: &Path) -> Result<(), StudyError> {
    for dir in [out.to_path_buf(), out.join("fields"), out.join("cases"), out.join("plots"), out.join("vtu")] {
        std::fs::create_dir_all(&dir)
            .map_err(|e| StudyError::Unwritable { path: dir.clone(), message: e.to_string() })?;
        let probe = dir.join(format!(".write-probe-{}", std::process::id()));
        std::fs::write(&probe, b"ok")
            .map_err(|e| StudyError::Unwritable { path: dir.clone(), message: e.to_string() })?;
        let _ = std::fs::remove_file(&probe);
        if let Ok(entries) = std::fs::read_dir(&dir) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if crate::output::is_temporary(&name) {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    }
    Ok(())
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

/// Attribute names of `scipy.io.netcdf_file` objects (scipy stores global attributes as
/// attributes of the file object).
const SCIPY_RESERVED: &[&str] =
    &["mode", "filename", "fp", "version_byte", "dimensions", "variables", "use_mmap", "maskandscale", "_attributes"];

/// The global attribute name of a case parameter that scipy reserves.
fn netcdf_name(column: &str) -> &'static str {
    match column {
        "mode" => "imperfection_mode",
        _ => "reserved_name",
    }
}

/// The per-level variables of `fields/<case_id>.path.nc`: the path's rows (`path.parquet`)
/// with the level and its load as coordinates.
fn level_columns(case: &Case, path: &[super::case::LevelResult]) -> Vec<netcdf::CaseColumn> {
    let records = super::records::path_records(case, path);
    let Some(first) = records.first() else { return Vec::new() };
    let load_column = crate::scene::load_param(case.scene).column.unwrap_or("load");
    let load_unit = crate::scene::load_param(case.scene).unit;
    (0..first.len())
        .filter_map(|j| {
            let name = first[j].0.as_str();
            let values = records.iter().map(|r| netcdf::CaseValue::of(&r[j].1)).collect();
            let coordinate = name == "level" || name == load_column;
            let units = if name == load_column {
                load_unit.split_whitespace().next().unwrap_or("1").to_string()
            } else {
                unit_of(name)
            };
            (name != "case_id").then(|| netcdf::CaseColumn { name: name.to_string(), units, coordinate, values })
        })
        .collect()
}

/// CF units of a metric column, from its name's suffix.
fn unit_of(column: &str) -> String {
    let suffixes = [("_mm", "mm"), ("_mJ", "mJ"), ("_N_per_mm", "N/mm"), ("_N", "N"), ("_deg", "degree"), ("_s", "s")];
    suffixes.iter().find(|(s, _)| column.ends_with(s)).map_or("1", |(_, u)| u).to_string()
}

/// A ParaView series of one case: `vtu/<id>/<file>.vtu` per (time, file, name, state,
/// stresses) and `vtu/<id>.<extension>` listing them.
fn write_series<'a>(
    out: &Path,
    id: &str,
    extension: &str,
    model: &crate::model::Model,
    entries: impl Iterator<
        Item = (f64, String, String, &'a crate::model::state::State, &'a [crate::post::wrinkles::ElementStress]),
    >,
) -> Result<(), OutputError> {
    let dir = out.join("vtu").join(id);
    std::fs::create_dir_all(&dir).map_err(|e| OutputError::Io { path: dir.clone(), message: e.to_string() })?;
    let mut series = Vec::new();
    for (time, file, name, state, stresses) in entries {
        let rel = format!("{id}/{file}.vtu");
        crate::output::vtu::write_case(&out.join("vtu").join(&rel), model, state, stresses)?;
        series.push((time, rel, name));
    }
    crate::output::vtu::write_pvd(&out.join("vtu").join(format!("{id}.{extension}")), &series)
}

/// Write one finished case: fields, history, then the summary (the completion marker).
fn write_case(study: &Study, out: &Path, case: &Case, result: &mut CaseResult) -> Result<(), OutputError> {
    let id = &case.id;
    if study.output.fields {
        if let Some((model, state, stresses)) = &result.fields {
            // Global attributes are the case parameters, except names that scipy's NetCDF-3
            // reader keeps on its file object (`mode` would overwrite netcdf_file.mode and
            // break xarray's scipy engine on close): those get a prefix.
            let mut attrs: Vec<(&str, String)> = case
                .parameters()
                .into_iter()
                .map(|(k, v)| (if SCIPY_RESERVED.contains(&k) { netcdf_name(k) } else { k }, v))
                .collect();
            attrs.insert(0, ("case_id", id.clone()));
            attrs.push(("outcome", result.metrics.outcome.clone()));
            netcdf::write_fields(&fields_file(out, id), model, state, stresses, &attrs)?;
        }
    }
    if study.output.vtu {
        if let Some((model, state, stresses)) = &result.fields {
            crate::output::vtu::write_case(&vtu_file(out, id), model, state, stresses)?;
        }
    }
    if let (false, Some((model, _, _))) = (result.path.is_empty(), &result.fields) {
        if study.output.fields {
            let levels: Vec<netcdf::Fields> =
                result.path.iter().map(|l| netcdf::Fields::of(model, &l.state, &l.stresses)).collect();
            netcdf::write_path(&path_fields_file(out, id), &level_columns(case, &result.path), &levels)?;
        }
        if study.output.vtu {
            // vtu/<case_id>/level_<k>.vtu and vtu/<case_id>.pvd, the levels as a series.
            // ParaView orders a series by time: the level index (the load may go back).
            let levels = result.path.iter().enumerate().map(|(k, l)| {
                (k as f64, format!("level_{k}"), format!("level {k}: {:?}", l.load), &l.state, l.stresses.as_slice())
            });
            write_series(out, id, "pvd", model, levels)?;
        }
        let mut p = parquet::frame(&super::records::path_records(case, &result.path))
            .map_err(|e| OutputError::Encode { path: path_file(out, id), message: e.to_string() })?;
        parquet::write(&path_file(out, id), &mut p)?;
    }
    if let (true, false, Some((model, _, _))) = (study.output.vtu, result.snapshots.is_empty(), &result.fields) {
        // vtu/<case_id>/step_<n>.vtu and vtu/<case_id>.steps.pvd: the solve as a series.
        let steps = result.snapshots.iter().map(|(step, state, stresses)| {
            (*step as f64, format!("step_{step}"), format!("step {step}"), state, stresses.as_slice())
        });
        write_series(out, id, "steps.pvd", model, steps)?;
    }
    if study.output.history {
        let mut h = parquet::history_frame(&result.history)
            .map_err(|e| OutputError::Encode { path: history_file(out, id), message: e.to_string() })?;
        parquet::write(&history_file(out, id), &mut h)?;
    }
    let mut s = parquet::frame(&[summary_record(case, &result.metrics)])
        .map_err(|e| OutputError::Encode { path: summary_file(out, id), message: e.to_string() })?;
    parquet::write(&summary_file(out, id), &mut s)
}

/// Run (the selected shard of) a study.
pub fn run(study: &Study, opts: &RunOptions) -> Result<RunStats, StudyError> {
    let t0 = std::time::Instant::now();
    prepare_output(&opts.out)?;
    output::atomic_write_text(&opts.out.join("study.toml"), &study.resolved_toml())?;
    let cases: Vec<Case> =
        study.cases().into_iter().filter(|c| opts.shard.is_none_or(|s| c.index % s.count == s.index)).collect();
    let mut stats = RunStats { selected: cases.len(), ..RunStats::default() };
    let todo: Vec<&Case> = cases.iter().filter(|c| !(opts.resume && complete(study, &opts.out, c))).collect();
    stats.skipped = cases.len() - todo.len();
    let total = todo.len();
    let bar = if !opts.quiet && std::io::stderr().is_terminal() {
        let b = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} cases  {msg}  [{elapsed_precise}, ETA {eta}]")
                .expect("valid template"),
        );
        Some(b)
    } else {
        None
    };
    let (done, failed, running, setup) =
        (AtomicUsize::new(0), AtomicUsize::new(0), AtomicUsize::new(0), AtomicUsize::new(0));
    let write_errors: Mutex<Vec<OutputError>> = Mutex::new(Vec::new());
    let status = |b: &ProgressBar| {
        b.set_message(format!(
            "{} done, {} not converged, {} running",
            done.load(Ordering::Relaxed),
            failed.load(Ordering::Relaxed),
            running.load(Ordering::Relaxed)
        ))
    };
    let process = |case: &&Case| {
        running.fetch_add(1, Ordering::Relaxed);
        if let Some(b) = &bar {
            status(b);
        }
        let (mut result, err) = if opts.threads_per_case > 1 {
            let mut threaded = (*case).clone();
            threaded.solver.threads = opts.threads_per_case;
            run_case(&threaded, study.output.section_at)
        } else {
            run_case(case, study.output.section_at)
        };
        if let Some(e) = &err {
            setup.fetch_add(1, Ordering::Relaxed);
            result.metrics.outcome = "setup_failed".into();
            result.metrics.error = Some(e.to_string());
            if !opts.quiet {
                let line = format!("case {}: set-up failed: {e}", case.id);
                match &bar {
                    Some(b) => b.println(line),
                    None => eprintln!("{line}"),
                }
            }
        }
        if let Err(e) = write_case(study, &opts.out, case, &mut result) {
            write_errors.lock().expect("no panics while holding the lock").push(e);
        }
        running.fetch_sub(1, Ordering::Relaxed);
        let k = done.fetch_add(1, Ordering::Relaxed) + 1;
        if !result.metrics.converged {
            failed.fetch_add(1, Ordering::Relaxed);
        }
        match &bar {
            Some(b) => {
                b.inc(1);
                status(b);
            }
            None if !opts.quiet => {
                let s = &result.metrics;
                eprintln!(
                    "[{k}/{total}] {} {} ({} DR steps, {} NR iterations, {:.2} s)",
                    case.id, s.outcome, s.dr_steps, s.nr_iterations, s.wall_s
                );
            }
            None => {}
        }
    };
    // Cases are solved on plain threads pulling from a shared index, never on rayon workers:
    // a rayon worker that waits for another pool (polars' writer, a case's element threads)
    // runs queued jobs of its own pool meanwhile, so cases would nest on its stack (a stack
    // overflow at 2 500 cases) and finished cases would not be written until the nested ones
    // return (issue 14). The index keeps grid order; results do not depend on the threads.
    let next = AtomicUsize::new(0);
    let workers = opts.jobs.max(1).min(todo.len().max(1));
    std::thread::scope(|scope| -> Result<(), StudyError> {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                std::thread::Builder::new().name(format!("wrinkle-case-{w}")).spawn_scoped(scope, || loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(case) = todo.get(i) else { break };
                    process(case);
                })
            })
            .collect();
        for h in handles {
            h.map_err(|e| io_err(&opts.out, e))?;
        }
        Ok(())
    })?;
    if let Some(b) = &bar {
        b.finish();
    }
    let errors = write_errors.into_inner().expect("pool finished");
    if let Some(e) = errors.into_iter().next() {
        return Err(StudyError::Output(e));
    }
    stats.ran = total;
    stats.not_converged = failed.load(Ordering::Relaxed);
    stats.setup_failed = setup.load(Ordering::Relaxed);
    combine(
        &opts.out,
        &cases.iter().map(|c| c.id.clone()).collect::<Vec<_>>(),
        study.output.history,
        template(study).as_ref(),
    )?;
    super::ensemble::write(&opts.out, study)?;
    if study.output.vtu {
        crate::output::vtu::write_collection(&opts.out, &cases.iter().map(|c| c.id.clone()).collect::<Vec<_>>())?;
    }
    super::report::write_report(&opts.out)?;
    stats.wall_s = t0.elapsed().as_secs_f64();
    Ok(stats)
}

/// Rebuild `summary.parquet` (and `history.parquet`) of `out` from the per-case files of `ids`.
/// A record with the study's summary columns (its first case, nothing measured): the schema
/// of an empty `summary.parquet` (a shard that selects no case).
fn template(study: &Study) -> Option<crate::output::parquet::Record> {
    let case = study.cases().into_iter().next()?;
    Some(super::records::summary_record(&case, &super::case::CaseMetrics::setup_failed()))
}

fn combine(
    out: &Path,
    ids: &[String],
    history: bool,
    template: Option<&crate::output::parquet::Record>,
) -> Result<(), StudyError> {
    let enc = |path: PathBuf, e: polars::prelude::PolarsError| {
        StudyError::Output(OutputError::Encode { path, message: e.to_string() })
    };
    let (summary_path, history_path) = (out.join("summary.parquet"), out.join("history.parquet"));
    // The columns of this build; an empty shard writes them with no row, so that it merges
    // and the report reads it. Files are read and stacked one at a time.
    let summary_schema = match template {
        Some(t) => Some(
            parquet::frame(std::slice::from_ref(t))
                .map_err(|e| enc(summary_path.clone(), e))?
                .schema()
                .as_ref()
                .clone(),
        ),
        None => None,
    };
    let history_schema =
        parquet::history_frame(&[]).map_err(|e| enc(history_path.clone(), e))?.schema().as_ref().clone();
    let mut summaries: Option<parquet::Stack> = summary_schema.map(parquet::Stack::new);
    let mut histories = parquet::Stack::new(history_schema);
    for id in ids {
        let f = parquet::read(&summary_file(out, id))?;
        let stack = summaries.get_or_insert_with(|| parquet::Stack::new(f.schema().as_ref().clone()));
        stack.push(f).map_err(|e| enc(summary_file(out, id), e))?;
        let h = history_file(out, id);
        if history && h.is_file() {
            histories.push(parquet::read(&h)?).map_err(|e| enc(h.clone(), e))?;
        }
    }
    if let Some(stack) = summaries {
        parquet::write(&summary_path, &mut stack.finish())?;
    }
    if history {
        parquet::write(&history_path, &mut histories.finish())?;
    }
    // path.parquet: the levels of the cases with a load path (none: no file).
    let mut paths: Option<parquet::Stack> = None;
    for id in ids {
        let p = path_file(out, id);
        if p.is_file() {
            let f = parquet::read(&p)?;
            paths
                .get_or_insert_with(|| parquet::Stack::new(f.schema().as_ref().clone()))
                .push(f)
                .map_err(|e| enc(p.clone(), e))?;
        }
    }
    if let Some(stack) = paths {
        parquet::write(&out.join("path.parquet"), &mut stack.finish())?;
    }
    Ok(())
}

/// The body of a resolved `study.toml` without its first line (which names the file it was
/// resolved from): equal for every shard of one study.
fn study_body(text: &str) -> &str {
    text.split_once('\n').map_or(text, |(first, rest)| if first.starts_with('#') { rest } else { text })
}

/// Combine the outputs of several runs (e.g. shards) of one study into `out`: per-case files
/// are copied, a case present in several inputs is taken from the first, and the summary and
/// history are rebuilt in case-id order. Inputs of different studies (their `study.toml`
/// differ) are refused unless `force`, and the message names the first difference.
pub fn merge(inputs: &[PathBuf], out: &Path, force: bool) -> Result<usize, StudyError> {
    // Every input is a study run: it has a study.toml, and they agree.
    let mut studies: Vec<(PathBuf, String)> = Vec::new();
    for dir in inputs {
        let file = dir.join("study.toml");
        let text = std::fs::read_to_string(&file).map_err(|e| {
            StudyError::Merge(format!("{}: {e} (every input must be the output folder of a run)", file.display()))
        })?;
        studies.push((file, text));
    }
    if let Some((first_file, first)) = studies.first() {
        for (file, text) in &studies[1..] {
            if study_body(text) != study_body(first) && !force {
                let line = study_body(first)
                    .lines()
                    .zip(study_body(text).lines())
                    .find(|(a, b)| a != b)
                    .map_or("(one file is longer)".to_string(), |(a, b)| format!("'{a}' against '{b}'"));
                return Err(StudyError::Merge(format!(
                    "{} and {} are different studies: {line}; use --force to merge them anyway",
                    first_file.display(),
                    file.display()
                )));
            }
        }
    }
    prepare_output(out)?;
    let mut ids: Vec<String> = Vec::new();
    let mut have_history = false;
    for dir in inputs {
        let cases = dir.join("cases");
        let entries = std::fs::read_dir(&cases).map_err(|e| io_err(&cases, e))?;
        let mut names: Vec<String> =
            entries.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        for name in names {
            let Some(id) = name.strip_suffix(".summary.parquet") else { continue };
            if name.starts_with('.') || ids.iter().any(|x| x == id) {
                continue;
            }
            let copy = |from: PathBuf, to: PathBuf| -> Result<(), StudyError> {
                if from.is_file() && from != to {
                    output::atomic_write(&to, |tmp| {
                        std::fs::copy(&from, tmp)
                            .map(|_| ())
                            .map_err(|e| OutputError::Io { path: from.clone(), message: e.to_string() })
                    })?;
                }
                Ok(())
            };
            copy(fields_file(dir, id), fields_file(out, id))?;
            copy(path_fields_file(dir, id), path_fields_file(out, id))?;
            copy(path_file(dir, id), path_file(out, id))?;
            copy(vtu_file(dir, id), vtu_file(out, id))?;
            // A case's ParaView series (its load path, its steps): the .pvd files and the
            // files they list.
            let series = dir.join("vtu").join(id);
            if series.is_dir() {
                std::fs::create_dir_all(out.join("vtu").join(id)).map_err(|e| io_err(out, e))?;
                for e in std::fs::read_dir(&series).map_err(|e| io_err(&series, e))?.flatten() {
                    copy(e.path(), out.join("vtu").join(id).join(e.file_name()))?;
                }
                copy(dir.join("vtu").join(format!("{id}.pvd")), out.join("vtu").join(format!("{id}.pvd")))?;
                copy(dir.join("vtu").join(format!("{id}.steps.pvd")), out.join("vtu").join(format!("{id}.steps.pvd")))?;
            }
            if history_file(dir, id).is_file() {
                have_history = true;
                copy(history_file(dir, id), history_file(out, id))?;
            }
            copy(summary_file(dir, id), summary_file(out, id))?;
            ids.push(id.to_string());
        }
    }
    let Some((_, first)) = studies.first() else {
        return Err(StudyError::Merge("no input folders given".into()));
    };
    if !out.join("study.toml").is_file() {
        output::atomic_write_text(&out.join("study.toml"), first)?;
    }
    let study = Study::parse(first, &out.join("study.toml"))?;
    ids.sort();
    combine(out, &ids, have_history || study.output.history, template(&study).as_ref())?;
    super::ensemble::write(out, &study)?;
    if study.output.vtu {
        crate::output::vtu::write_collection(out, &ids)?;
    }
    Ok(ids.len())
}
