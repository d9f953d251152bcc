//! The study report: `plots/*.png` and `report.md` from a study's outputs (design.md §5.3;
//! the paper's Figs 3, 5, 7/10, 8/11 and Tables 2–4 in kind, plus speed against accuracy).
//!
//! Cases are grouped by every parameter except the method (and, for the speed–accuracy race,
//! except the final tolerances): each group is one physical problem solved several ways.
//! Speed against accuracy: in a group that sweeps `r_tol`, the reference is the hybrid case
//! with the smallest `r_tol`; each case's error is ‖u − u_ref‖₂ / ‖u_ref‖₂ over all nodal
//! displacements, read from the field files.

use super::build::membrane_section;
use super::config::Study;
use super::grid::Case;
use super::StudyError;
use crate::output::charts::{colour_map, line_chart, Axes, Series};
use crate::output::netcdf::{read_fields, Fields};
use crate::output::{parquet, OutputError};
use crate::post::wrinkles::section_profile;
use crate::scene::SceneKind;
use polars::prelude::*;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Figures per kind at most (a Monte Carlo study can have thousands of cases).
const MAX_FIGURES: usize = 12;

/// The summary values the report uses.
#[derive(Clone, Debug, Default)]
struct Row {
    outcome: String,
    dr_steps: u64,
    nr_iterations: u64,
    residual_evals: u64,
    factorizations: u64,
    n_dofs: u64,
    wall_s: f64,
    max_abs_w_mm: Option<f64>,
    wrinkle_count: Option<u64>,
    wavelength_mm: Option<f64>,
    strain_energy_mj: Option<f64>,
    negative_pivots: Option<u64>,
    apex_deflection_mm: Option<f64>,
    /// The in-plane columns of schema 3 (null in older summaries).
    wrinkled_fraction: Option<f64>,
    wrinkle_angle_deg: Option<f64>,
    wrinkle_tension: Option<f64>,
    central_shear: Option<f64>,
    wavelength_estimate_mm: Option<f64>,
    amplitude_estimate_mm: Option<f64>,
}

fn polars_err(path: &Path, e: PolarsError) -> StudyError {
    StudyError::Output(OutputError::Encode { path: path.to_path_buf(), message: e.to_string() })
}

fn read_rows(path: &Path) -> Result<BTreeMap<String, Row>, StudyError> {
    let df = parquet::read(path)?;
    let e = |x| polars_err(path, x);
    let ids = df.column("case_id").map_err(e)?.str().map_err(e)?.clone();
    let f = |name: &str| -> Result<Float64Chunked, StudyError> {
        Ok(df.column(name).map_err(e)?.f64().map_err(e)?.clone())
    };
    let u =
        |name: &str| -> Result<UInt64Chunked, StudyError> { Ok(df.column(name).map_err(e)?.u64().map_err(e)?.clone()) };
    // A column that a summary of an older schema lacks reads as nulls.
    let fo = |name: &str| -> Result<Option<Float64Chunked>, StudyError> {
        match df.column(name) {
            Ok(c) => Ok(Some(c.f64().map_err(e)?.clone())),
            Err(_) => Ok(None),
        }
    };
    let get = |c: &Option<Float64Chunked>, i: usize| c.as_ref().and_then(|c| c.get(i));
    let (wf, angle, tension, shear, wl_est, amp_est) = (
        fo("wrinkled_fraction")?,
        fo("wrinkle_angle_deg")?,
        fo("wrinkle_tension_N_per_mm")?,
        fo("central_shear_N_per_mm")?,
        fo("wavelength_estimate_mm")?,
        fo("amplitude_estimate_mm")?,
    );
    let outcome = df.column("outcome").map_err(e)?.str().map_err(e)?.clone();
    let (fact, dofs) = (u("factorizations")?, u("n_dofs")?);
    let (dr, nr, ev, wall, maxw, count, wl, en, neg, apex) = (
        u("dr_steps")?,
        u("nr_iterations")?,
        u("residual_evals")?,
        f("wall_s")?,
        f("max_abs_w_mm")?,
        u("wrinkle_count")?,
        f("wavelength_mm")?,
        f("strain_energy_mJ")?,
        u("negative_pivots")?,
        f("apex_deflection_mm")?,
    );
    let mut rows = BTreeMap::new();
    for i in 0..df.height() {
        let Some(id) = ids.get(i) else { continue };
        rows.insert(
            id.to_string(),
            Row {
                outcome: outcome.get(i).unwrap_or("").to_string(),
                dr_steps: dr.get(i).unwrap_or(0),
                nr_iterations: nr.get(i).unwrap_or(0),
                residual_evals: ev.get(i).unwrap_or(0),
                factorizations: fact.get(i).unwrap_or(0),
                n_dofs: dofs.get(i).unwrap_or(0),
                wall_s: wall.get(i).unwrap_or(f64::NAN),
                max_abs_w_mm: maxw.get(i),
                wrinkle_count: count.get(i),
                wavelength_mm: wl.get(i),
                strain_energy_mj: en.get(i),
                negative_pivots: neg.get(i),
                apex_deflection_mm: apex.get(i),
                wrinkled_fraction: get(&wf, i),
                wrinkle_angle_deg: get(&angle, i),
                wrinkle_tension: get(&tension, i),
                central_shear: get(&shear, i),
                wavelength_estimate_mm: get(&wl_est, i),
                amplitude_estimate_mm: get(&amp_est, i),
            },
        );
    }
    Ok(rows)
}

/// A case's history: (step, residual, is_nr) per row.
type History = Vec<(f64, f64, bool)>;

/// Per-case history.
fn read_histories(path: &Path) -> Result<BTreeMap<String, History>, StudyError> {
    let mut out: BTreeMap<String, History> = BTreeMap::new();
    if !path.is_file() {
        return Ok(out);
    }
    let df = parquet::read(path)?;
    let e = |x| polars_err(path, x);
    let ids = df.column("case_id").map_err(e)?.str().map_err(e)?.clone();
    let step = df.column("step").map_err(e)?.u64().map_err(e)?.clone();
    let res = df.column("residual").map_err(e)?.f64().map_err(e)?.clone();
    let phase = df.column("phase").map_err(e)?.str().map_err(e)?.clone();
    for i in 0..df.height() {
        if let (Some(id), Some(s), Some(r), Some(p)) = (ids.get(i), step.get(i), res.get(i), phase.get(i)) {
            if r.is_finite() {
                out.entry(id.to_string()).or_default().push((s as f64, r, p == "nr"));
            }
        }
    }
    Ok(out)
}

/// The columns that say how a case was solved rather than what was solved: the method and the
/// labelled options (the line search). Cases equal but for these form one group.
fn method_columns() -> Vec<&'static str> {
    let labelled =
        crate::study::registry::registry().into_iter().filter(|d| d.label.is_some()).filter_map(|d| d.column);
    std::iter::once("method").chain(labelled).collect()
}

/// The parameters whose values differ across the cases (one pass over them), compared by key:
/// a parameter that enters the id only when not at its default (`InId::IfNotDefault`, e.g.
/// `grid_sequence`) is missing from some cases' lists, so positions do not line up.
fn varying(all: &[&Case]) -> Vec<&'static str> {
    let Some(first) = all.first().map(|f| f.parameters()) else { return Vec::new() };
    let mut out: Vec<&'static str> = Vec::new();
    let mut note = |k: &'static str| {
        if !out.contains(&k) {
            out.push(k);
        }
    };
    for c in &all[1..] {
        let p = c.parameters();
        for (k, v) in &p {
            if first.iter().find(|(k0, _)| k0 == k).map(|(_, v0)| v0) != Some(v) {
                note(k);
            }
        }
        for (k0, _) in &first {
            if !p.iter().any(|(k, _)| k == k0) {
                note(k0);
            }
        }
    }
    out
}

/// `k=v` of the parameters in `keys`: a short label.
fn label_of(c: &Case, keys: &[&str]) -> String {
    c.parameters()
        .into_iter()
        .filter(|(k, _)| keys.contains(k))
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The paper's hybrid: method hybrid with no labelled option.
fn is_papers_hybrid(c: &Case) -> bool {
    c.solver.method == crate::solver::Method::Hybrid && c.params.labels().is_empty()
}

/// The load column of the scene (`load_N` or `delta_mm`).
fn load_column(scene: SceneKind) -> &'static str {
    crate::scene::load_param(scene).column.unwrap_or("load")
}

/// The heading of the scene's load in tables and figures.
fn load_heading(scene: SceneKind) -> &'static str {
    match scene {
        SceneKind::Toggle => "P (N)",
        SceneKind::Mesh => "load factor",
        SceneKind::Shear | SceneKind::Tension => "δ (mm)",
    }
}

/// A label of a group: its varying parameters.
fn group_key(case: &Case, exclude: &[&str]) -> String {
    case.parameters()
        .iter()
        .filter(|(k, _)| !exclude.contains(k))
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn short(key: &str) -> String {
    format!("{:08x}", key.bytes().fold(0xcbf29ce484222325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100000001b3)) >> 32)
}

fn current_z(f: &Fields) -> Vec<f64> {
    f.x.iter().zip(&f.u).map(|(x, u)| x[2] + u[2]).collect()
}

/// The columns that a flat tension-field case keeps at their defaults, with the element kind
/// itself: cases equal but for these are one sheet solved with either model.
fn model_columns() -> Vec<&'static str> {
    use crate::scene::imperfection::{AMPLITUDE, MODE, SEED};
    [&crate::scene::elements::KIND, &crate::scene::elements::SLACK_STIFFNESS, &AMPLITUDE, &SEED, &MODE]
        .iter()
        .filter_map(|d| d.column)
        .chain(method_columns())
        .collect()
}

/// Issue 15's comparison: for every sheet solved with both the shell and the tension-field
/// membrane, the in-plane state, the wrinkles (measured by the shell, estimated by the
/// tension field) and the time.
fn models_side_by_side(md: &mut String, done: &[&Case], rows: &BTreeMap<String, Row>) {
    let mut sheets: BTreeMap<String, Vec<&Case>> = BTreeMap::new();
    for c in done {
        sheets.entry(group_key(c, &model_columns())).or_default().push(c);
    }
    let is_tf = |c: &Case| crate::scene::elements::is_tension_field(&c.params);
    let mixed: Vec<&Vec<&Case>> =
        sheets.values().filter(|m| m.iter().any(|c| is_tf(c)) && m.iter().any(|c| !is_tf(c))).collect();
    if mixed.is_empty() {
        return;
    }
    let _ = writeln!(md, "\n## Shell against tension field\n");
    let _ = writeln!(md, "Each sheet solved with the wrinkling shell and with the tension-field membrane (`membrane_tf`). The in-plane columns are at the centre of the section line. For the shell, wavelength and max |w| are measured on its wrinkles; for the tension field they are **estimates** (marked *est.*): it has no wrinkles, and the wavelength comes from the balance of bending and tension, λ = 2π (B ℓ²/(N π²))^¼ along the section line, the amplitude from (λ/π)√ε_c (`post::tension_lines`). Time ratio: wall time over the slowest case of the sheet.\n");
    let _ = writeln!(md, "| sheet | case | model | method | outcome | wrinkled area | tension lines (deg) | tension (N/mm) | central N_xy (N/mm) | wavelength (mm) | amplitude / max abs w (mm) | wall (s) | time ratio |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for members in mixed {
        let slowest = members.iter().map(|c| rows[&c.id].wall_s).fold(0.0f64, f64::max);
        for c in members {
            let r = &rows[&c.id];
            let opt = |v: Option<f64>, p: usize| v.map_or("–".to_string(), |x| format!("{x:.p$}"));
            let (wl, amp) = if is_tf(c) {
                (
                    r.wavelength_estimate_mm.map_or("–".into(), |x| format!("{x:.1} *est.*")),
                    r.amplitude_estimate_mm.map_or("–".into(), |x| format!("{x:.3} *est.*")),
                )
            } else {
                (opt(r.wavelength_mm, 1), opt(r.max_abs_w_mm, 3))
            };
            let _ = writeln!(
                md,
                "| {}×{} | `{}` | {} | {} | {} | {} | {} | {} | {} | {wl} | {amp} | {:.3} | {} |",
                c.mesh().0,
                c.mesh().1,
                c.id,
                crate::scene::elements::kind(&c.params).name(),
                c.method_label(),
                r.outcome,
                opt(r.wrinkled_fraction, 3),
                opt(r.wrinkle_angle_deg, 2),
                opt(r.wrinkle_tension, 4),
                opt(r.central_shear, 4),
                r.wall_s,
                if slowest > 0.0 { format!("{:.4}", r.wall_s / slowest) } else { "–".into() },
            );
        }
    }
}

/// Write `plots/` and `report.md` for the output folder of a study.
pub fn write_report(out: &Path) -> Result<(), StudyError> {
    let study = Study::load(&out.join("study.toml"))?;
    let cases = study.cases();
    let rows = read_rows(&out.join("summary.parquet"))?;
    let histories = read_histories(&out.join("history.parquet"))?;
    let plots = out.join("plots");
    std::fs::create_dir_all(&plots)
        .map_err(|e| StudyError::Unwritable { path: plots.clone(), message: e.to_string() })?;
    let done: Vec<&Case> = cases.iter().filter(|c| rows.contains_key(&c.id)).collect();
    let fields = |c: &Case| -> Option<Fields> { read_fields(&out.join("fields").join(format!("{}.nc", c.id))).ok() };
    let mut figures: Vec<String> = Vec::new();
    let mut md = String::new();
    let _ = writeln!(md, "# {} — report\n", study.name);
    let _ = writeln!(md, "Scene `{}`, {} of {} cases present. Generated by wrinkle {} from `summary.parquet`, `history.parquet` and `fields/`.\n", study.scene.name(), done.len(), cases.len(), env!("CARGO_PKG_VERSION"));

    // Groups: same physical problem, different method.
    let mut groups: BTreeMap<String, Vec<&Case>> = BTreeMap::new();
    for c in &done {
        groups.entry(group_key(c, &method_columns())).or_default().push(c);
    }
    // Table (the paper's Tables 2–4 in kind).
    let load_col = load_heading(study.scene);
    let _ = writeln!(md, "## Cases\n");
    let _ = writeln!(md, "Steps are DR steps + NR iterations (NR in brackets); ratios are wall time over the hybrid's (without line search) in the same group (same parameters, other method).\n");
    let _ = writeln!(md, "| case | method | {load_col} | seed | mesh | steps [NR] | residual evals | wall (s) | ratio to hybrid | outcome | neg. pivots | wrinkles | wavelength (mm) | max abs w (mm) | apex (mm) | strain energy (mJ) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for members in groups.values() {
        let hybrid_wall = members.iter().find(|c| is_papers_hybrid(c)).map(|c| rows[&c.id].wall_s);
        for c in members {
            let r = &rows[&c.id];
            let opt = |v: Option<f64>, p: usize| v.map_or("–".to_string(), |x| format!("{x:.p$}"));
            let _ = writeln!(
                md,
                "| `{}` | {} | {} | {} | {}×{} | {} [{}] | {} | {:.3} | {} | {} | {} | {} | {} | {} | {} | {} |",
                c.id,
                c.method_label(),
                c.load(),
                c.params.u64(&crate::scene::imperfection::SEED),
                c.mesh().0,
                c.mesh().1,
                r.dr_steps + r.nr_iterations,
                r.nr_iterations,
                r.residual_evals,
                r.wall_s,
                hybrid_wall.map_or("–".to_string(), |h| format!("{:.2}", r.wall_s / h)),
                r.outcome,
                r.negative_pivots.map_or("–".to_string(), |n| n.to_string()),
                r.wrinkle_count.map_or("–".to_string(), |n| n.to_string()),
                opt(r.wavelength_mm, 1),
                opt(r.max_abs_w_mm, 4),
                opt(r.apex_deflection_mm, 4),
                opt(r.strain_energy_mj, 4),
            );
        }
    }

    models_side_by_side(&mut md, &done, &rows);
    race(&mut md, &plots, &done, &rows, &mut figures)?;
    monte_carlo(&mut md, out, &plots, &done, &mut figures)?;
    load_path(&mut md, out, &plots, &done, &mut figures)?;

    // Colour maps of w (membranes and mesh files) and section profiles (built-in membranes).
    if study.scene.is_membrane() {
        for c in done.iter().take(MAX_FIGURES) {
            if let Some(f) = fields(c) {
                let name = format!("w_{}.png", c.id);
                let xy: Vec<(f64, f64)> = f.x.iter().map(|x| (x[0], x[1])).collect();
                colour_map(
                    &plots.join(&name),
                    &format!("out-of-plane position w, {} (mm)", c.id),
                    "w (mm)",
                    &xy,
                    &f.connectivity,
                    &current_z(&f),
                )?;
                figures.push(name);
            }
        }
    }
    if let Some((lx, ly, line)) = membrane_section(study.scene, study.output.section_at) {
        for (key, members) in groups.iter().take(MAX_FIGURES) {
            // Only equilibria are overlaid; a diverged case would set the scale (it is in the table).
            let series: Vec<Series> = members
                .iter()
                .filter(|c| rows[&c.id].outcome.starts_with("converged"))
                .filter_map(|c| {
                    let f = fields(c)?;
                    Some(Series {
                        label: c.method_label(),
                        points: section_profile(&current_z(&f), c.mesh().0, c.mesh().1, lx, ly, line),
                        markers: false,
                        line: true,
                    })
                })
                .collect();
            if !series.is_empty() {
                let name = format!("section_{}.png", short(key));
                let along = match line {
                    crate::post::wrinkles::SectionLine::AtY(y) => format!("x (mm), section y = {y}"),
                    crate::post::wrinkles::SectionLine::AtX(x) => format!("y (mm), section x = {x}"),
                };
                line_chart(
                    &plots.join(&name),
                    &Axes {
                        title: "section profile of w, all methods",
                        x_label: &along,
                        y_label: "w (mm)",
                        log_x: false,
                        log_y: false,
                    },
                    &series,
                )?;
                figures.push(name);
            }
        }
    }
    // Convergence histories, DR as lines, NR iterations as markers.
    for (key, members) in groups.iter().take(MAX_FIGURES) {
        let mut series = Vec::new();
        for c in members {
            if let Some(h) = histories.get(&c.id) {
                series.push(Series {
                    label: format!("{} DR", c.solver.method),
                    points: h.iter().filter(|p| !p.2).map(|p| (p.0, p.1)).collect(),
                    markers: false,
                    line: true,
                });
                let nr: Vec<(f64, f64)> = h.iter().filter(|p| p.2).map(|p| (p.0, p.1)).collect();
                if !nr.is_empty() {
                    series.push(Series {
                        label: format!("{} NR", c.solver.method),
                        points: nr,
                        markers: true,
                        line: false,
                    });
                }
            }
        }
        if !series.is_empty() {
            let name = format!("history_{}.png", short(key));
            line_chart(
                &plots.join(&name),
                &Axes {
                    title: "convergence history",
                    x_label: "step (DR steps + NR iterations)",
                    y_label: "R = |r|^2/|F|^2",
                    log_x: false,
                    log_y: true,
                },
                &series,
            )?;
            figures.push(name);
        }
    }
    // The toggle's apex deflection against P (Fig. 5).
    if study.scene == SceneKind::Toggle {
        let load = load_column(study.scene);
        let label_keys: Vec<&str> = varying(&done).into_iter().filter(|k| *k != load).collect();
        let mut by: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
        for c in &done {
            if let Some(w) = rows[&c.id].apex_deflection_mm {
                by.entry(label_of(c, &label_keys)).or_default().push((w, c.load()));
            }
        }
        let series: Vec<Series> = by
            .into_iter()
            .map(|(label, mut pts)| {
                pts.sort_by(|a, b| a.1.total_cmp(&b.1));
                Series { label, points: pts, markers: true, line: true }
            })
            .collect();
        let name = "apex_vs_load.png".to_string();
        if !series.is_empty() {
            line_chart(
                &plots.join(&name),
                &Axes {
                    title: "toggle: apex deflection against load, each load from rest",
                    x_label: "apex deflection (mm)",
                    y_label: "P (N)",
                    log_x: false,
                    log_y: false,
                },
                &series,
            )?;
            figures.push(name);
        }
    }
    // Speed against accuracy.
    let mut race: BTreeMap<String, Vec<&Case>> = BTreeMap::new();
    for c in &done {
        race.entry(group_key(c, &[method_columns().as_slice(), &["r_tol", "u_tol"]].concat())).or_default().push(c);
    }
    for (key, members) in race.iter().take(MAX_FIGURES) {
        let tols: std::collections::BTreeSet<u64> = members.iter().map(|c| c.solver.r_tol.to_bits()).collect();
        if tols.len() < 2 {
            continue;
        }
        let Some(reference) = members
            .iter()
            .filter(|c| is_papers_hybrid(c) && rows[&c.id].outcome.starts_with("converged"))
            .min_by(|a, b| a.solver.r_tol.total_cmp(&b.solver.r_tol))
        else {
            continue;
        };
        let Some(fr) = fields(reference) else { continue };
        let norm: f64 = fr.u.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
        let mut wall: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
        let mut evals: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
        let _ = writeln!(
            md,
            "\n## Speed against accuracy\n\nReference: `{}` (hybrid, r_tol = {:e}). Error = ‖u − u_ref‖₂/‖u_ref‖₂.\n",
            reference.id, reference.solver.r_tol
        );
        let _ =
            writeln!(md, "| method | r_tol | outcome | error | wall (s) | residual evals |\n|---|---|---|---|---|---|");
        let mut sorted: Vec<&&Case> = members.iter().filter(|c| c.id != reference.id).collect();
        sorted.sort_by(|a, b| {
            (a.method_label(), -a.solver.r_tol)
                .partial_cmp(&(b.method_label(), -b.solver.r_tol))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        for c in sorted {
            let Some(f) = fields(c) else { continue };
            let r = &rows[&c.id];
            let err = (f.u.iter().flatten().zip(fr.u.iter().flatten()).map(|(a, b)| (a - b) * (a - b)).sum::<f64>())
                .sqrt()
                / norm;
            let _ = writeln!(
                md,
                "| {} | {:e} | {} | {:.3e} | {:.3} | {} |",
                c.method_label(),
                c.solver.r_tol,
                r.outcome,
                err,
                r.wall_s,
                r.residual_evals
            );
            if r.outcome.starts_with("converged") {
                wall.entry(c.method_label()).or_default().push((r.wall_s, err));
                evals.entry(c.method_label()).or_default().push((r.residual_evals as f64, err));
            }
        }
        let (nw, ne) =
            (format!("speed_accuracy_wall_{}.png", short(key)), format!("speed_accuracy_evals_{}.png", short(key)));
        line_chart(
            &plots.join(&nw),
            &Axes {
                title: "speed against accuracy (r_tol 1e-4 ... 1e-12)",
                x_label: "wall time (s)",
                y_label: "relative displacement error",
                log_x: true,
                log_y: true,
            },
            &series_by_label(wall),
        )?;
        line_chart(
            &plots.join(&ne),
            &Axes {
                title: "cost against accuracy (r_tol 1e-4 ... 1e-12)",
                x_label: "residual evaluations",
                y_label: "relative displacement error",
                log_x: true,
                log_y: true,
            },
            &series_by_label(evals),
        )?;
        figures.push(nw);
        figures.push(ne);
    }
    let _ = writeln!(md, "\n## Figures\n");
    for f in &figures {
        if plots.join(f).is_file() {
            let _ = writeln!(md, "- [`plots/{f}`](plots/{f})");
        }
    }
    crate::output::atomic_write_text(&out.join("report.md"), &md)?;
    Ok(())
}

/// One line with markers per label, its points in order of x.
fn series_by_label(by_label: BTreeMap<String, Vec<(f64, f64)>>) -> Vec<Series> {
    by_label
        .into_iter()
        .map(|(label, mut points)| {
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            Series { label, points, markers: true, line: true }
        })
        .collect()
}

/// Issue 10's race: with more than one method, per problem (cases equal but for method and
/// seed) and method, how many cases ended on a stable equilibrium (converged, no negative
/// pivot), the medians over the seeds of wall time, residual evaluations and factorizations,
/// the median wall time over kinetic DR's of the same seed, and the largest relative energy
/// difference from kinetic DR's state; figures of the three costs (stable cases only) against
/// the number of DOFs.
fn race(
    md: &mut String,
    plots: &Path,
    done: &[&Case],
    rows: &BTreeMap<String, Row>,
    figures: &mut Vec<String>,
) -> Result<(), StudyError> {
    use crate::post::statistics::median;
    use crate::solver::Method;
    let methods: Vec<String> =
        done.iter().map(|c| c.method_label()).collect::<std::collections::BTreeSet<_>>().into_iter().collect();
    if methods.len() < 2 {
        return Ok(());
    }
    let seed_col = crate::scene::imperfection::SEED.column.unwrap_or("seed");
    let exclude: Vec<&str> = method_columns().into_iter().chain(std::iter::once(seed_col)).collect();
    let mut problems: BTreeMap<String, Vec<&Case>> = BTreeMap::new();
    for c in done {
        problems.entry(group_key(c, &exclude)).or_default().push(c);
    }
    let vary: Vec<&str> = varying(done).into_iter().filter(|k| !exclude.contains(k)).collect();
    let stable = |r: &Row| r.outcome == "converged" && r.negative_pivots == Some(0);
    let _ = writeln!(md, "\n## Race\n");
    let _ = writeln!(md, "Per problem (cases equal but for method and seed) and method: stable = converged with no negative pivot; medians over the seeds; kinetic/x = kinetic DR's wall time over the method's, per seed; ΔE = the largest (E − E_kinetic)/E_kinetic over the seeds (negative: a lower state than kinetic DR's).\n");
    let _ = writeln!(md, "| problem | method | cases (stable) | wall (s) | kinetic/x | residual evals | factorizations | ΔE vs kinetic |\n|---|---|---|---|---|---|---|---|");
    // method → (DOFs, median) of the stable cases, per cost.
    let mut curves: [BTreeMap<String, Vec<(f64, f64)>>; 3] = Default::default();
    for (key, members) in &problems {
        let label = members.first().map_or(key.clone(), |c| label_of(c, &vary));
        let seed = |c: &Case| c.params.u64(&crate::scene::imperfection::SEED);
        let kinetic: BTreeMap<u64, &Row> = members
            .iter()
            .filter(|c| c.solver.method == Method::Kinetic && c.params.labels().is_empty())
            .map(|c| (seed(c), &rows[&c.id]))
            .collect();
        for m in &methods {
            let cases: Vec<&&Case> = members.iter().filter(|c| &c.method_label() == m).collect();
            if cases.is_empty() {
                continue;
            }
            let rs: Vec<&Row> = cases.iter().map(|c| &rows[&c.id]).collect();
            let n_stable = rs.iter().filter(|r| stable(r)).count();
            let ratio =
                median(cases.iter().filter_map(|c| kinetic.get(&seed(c)).map(|k| k.wall_s / rows[&c.id].wall_s)));
            let de = cases
                .iter()
                .filter_map(|c| {
                    Some(
                        (rows[&c.id].strain_energy_mj? - kinetic.get(&seed(c))?.strain_energy_mj?)
                            / kinetic.get(&seed(c))?.strain_energy_mj?.abs(),
                    )
                })
                .fold(None, |a: Option<f64>, x| Some(a.map_or(x, |a| a.max(x))));
            let costs = [
                median(rs.iter().map(|r| r.wall_s)),
                median(rs.iter().map(|r| r.residual_evals as f64)),
                median(rs.iter().map(|r| r.factorizations as f64)),
            ];
            let fmt = |v: Option<f64>, p: usize| v.map_or("–".to_string(), |x| format!("{x:.p$}"));
            let _ = writeln!(
                md,
                "| {label} | {m} | {} ({n_stable}) | {} | {} | {} | {} | {} |",
                rs.len(),
                fmt(costs[0], 2),
                fmt(ratio, 2),
                fmt(costs[1], 0),
                fmt(costs[2], 0),
                de.map_or("–".to_string(), |d| format!("{d:.1e}"))
            );
            let stable_rows: Vec<&&Row> = rs.iter().filter(|r| stable(r)).collect();
            if let Some(dofs) = median(stable_rows.iter().map(|r| r.n_dofs as f64)) {
                let values = [
                    median(stable_rows.iter().map(|r| r.wall_s)),
                    median(stable_rows.iter().map(|r| r.residual_evals as f64)),
                    median(stable_rows.iter().map(|r| r.factorizations.max(1) as f64)),
                ];
                for (curve, v) in curves.iter_mut().zip(values) {
                    if let Some(v) = v {
                        curve.entry(m.clone()).or_default().push((dofs, v));
                    }
                }
            }
        }
    }
    let names = [
        ("race_wall.png", "wall time to a stable equilibrium (median over seeds)", "wall time (s)"),
        ("race_residual_evals.png", "residual evaluations to a stable equilibrium", "residual evaluations"),
        ("race_factorizations.png", "factorizations to a stable equilibrium", "factorizations"),
    ];
    for ((name, title, y_label), curve) in names.into_iter().zip(curves) {
        if curve.is_empty() {
            continue;
        }
        line_chart(
            &plots.join(name),
            &Axes { title, x_label: "free DOFs", y_label, log_x: true, log_y: true },
            &series_by_label(curve),
        )?;
        figures.push(name.to_string());
    }
    Ok(())
}

/// Issue 9's load paths (`path.parquet`): per group of cases equal but for the seed, and per
/// level, the mean ± standard deviation over the seeds of the crest count, the central crest
/// spacing and amplitude, and the edge reaction; a figure of the crest count along the path
/// (loading and unloading branches show as two curves when they differ).
fn load_path(
    md: &mut String,
    out: &Path,
    plots: &Path,
    done: &[&Case],
    figures: &mut Vec<String>,
) -> Result<(), StudyError> {
    use super::ensemble::{column_f64, column_str, group_of};
    use crate::post::statistics::sample;
    let file = out.join("path.parquet");
    if !file.is_file() {
        return Ok(());
    }
    let df = parquet::read(&file)?;
    let (ids, level) = (column_str(&df, "case_id"), column_f64(&df, "level"));
    let by_id: BTreeMap<&str, &Case> = done.iter().map(|c| (c.id.as_str(), *c)).collect();
    let Some(first) = done.first() else { return Ok(()) };
    let load = column_f64(&df, crate::scene::load_param(first.scene).column.unwrap_or("delta_mm"));
    let metrics = [
        "crest_count",
        "crest_count_central",
        "crest_spacing_central_mm",
        "central_amplitude_mm",
        "edge_reaction_N",
        "strain_energy_mJ",
    ];
    let values: Vec<Vec<Option<f64>>> = metrics.iter().map(|m| column_f64(&df, m)).collect();
    let (outcome, pivots) = (column_str(&df, "outcome"), column_f64(&df, "negative_pivots"));
    // (group, level) → rows of the cases that reached that level.
    let mut cells: BTreeMap<(String, u64), Vec<usize>> = BTreeMap::new();
    for r in 0..df.height() {
        let (Some(id), Some(k)) = (ids[r].as_deref(), level[r]) else { continue };
        let Some(case) = by_id.get(id) else { continue };
        cells.entry((group_of(case).1, k as u64)).or_default().push(r);
    }
    let vary: Vec<&str> = varying(done).into_iter().filter(|k| *k != "seed" && *k != "load_path").collect();
    let load_unit = load_heading(first.scene);
    let _ = writeln!(md, "\n## Load path\n");
    let _ = writeln!(md, "Each case takes the loads of its path in order, each level relaxed from the previous state (`path.parquet`, `fields/<case_id>.path.nc`). Mean ± standard deviation over the cases of a group (equal but for the seed) that reached the level converged; stable: no negative pivot.\n");
    let _ = writeln!(md, "| group | level | {load_unit} | cases (stable) | crests | central crests | central spacing (mm) | central amplitude (mm) | edge reaction (N) | strain energy (mJ) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    // Mean crest count (metric 0) and mean central amplitude (metric 3) along the path.
    let mut curves: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    let mut amplitudes: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for ((group, k), rows) in &cells {
        let ok: Vec<usize> = rows
            .iter()
            .copied()
            .filter(|&r| matches!(outcome[r].as_deref(), Some("converged" | "converged_unstable")))
            .collect();
        let stable = ok.iter().filter(|&&r| pivots[r] == Some(0.0)).count();
        let stats: Vec<String> = values
            .iter()
            .zip([1, 1, 1, 3, 2, 3])
            .map(|(v, p)| {
                let s = sample(ok.iter().filter_map(|&r| v[r]));
                match (s.mean, s.std) {
                    (Some(m), Some(d)) => format!("{m:.p$} ± {d:.p$}"),
                    (Some(m), None) => format!("{m:.p$}"),
                    _ => "–".into(),
                }
            })
            .collect();
        let label = by_id.get(ids[rows[0]].as_deref().unwrap_or("")).map_or(String::new(), |c| label_of(c, &vary));
        let delta = load[rows[0]].unwrap_or(f64::NAN);
        let _ = writeln!(md, "| {label} | {k} | {delta} | {} ({stable}) | {} |", ok.len(), stats.join(" | "));
        let name = if label.is_empty() { group.clone() } else { label.clone() };
        for (target, metric) in [(&mut curves, 0), (&mut amplitudes, 3)] {
            if let Some(m) = sample(ok.iter().filter_map(|&r| values[metric][r])).mean {
                target.entry(name.clone()).or_default().push((delta, m));
            }
        }
    }
    for (file, curves, title, y_label) in [
        (
            "load_path_crests.png",
            &curves,
            "crests along the load path (mean over seeds)",
            "crests along the section line",
        ),
        (
            "load_path_amplitude.png",
            &amplitudes,
            "central amplitude along the load path (mean over seeds)",
            "central amplitude (mm)",
        ),
    ] {
        if curves.is_empty() {
            continue;
        }
        let series: Vec<crate::output::charts::Series> = curves
            .iter()
            .take(MAX_FIGURES)
            .map(|(g, points)| crate::output::charts::Series {
                label: if curves.len() == 1 { "mean over the seeds".into() } else { g.clone() },
                points: points.clone(),
                markers: true,
                line: true,
            })
            .collect();
        line_chart(
            &plots.join(file),
            &Axes { title, x_label: load_unit, y_label, log_x: false, log_y: false },
            &series,
        )?;
        figures.push(file.to_string());
    }
    Ok(())
}

/// `a ± b` with `p` decimals, or – without a mean.
fn mean_ci(mean: Option<f64>, ci: Option<f64>, p: usize) -> String {
    match (mean, ci) {
        (Some(m), Some(c)) => format!("{m:.p$} ± {c:.p$}"),
        (Some(m), None) => format!("{m:.p$}"),
        _ => "–".into(),
    }
}

/// Issue 13's sections: groups (cases equal but for the seed) with their statistics, the
/// census of states, histograms, metrics against the swept parameters, and how the means and
/// state shares settle as seeds are added (`study::ensemble` writes the files read here).
fn monte_carlo(
    md: &mut String,
    out: &Path,
    plots: &Path,
    done: &[&Case],
    figures: &mut Vec<String>,
) -> Result<(), StudyError> {
    use super::ensemble::{column_f64, column_str, group_of};
    use crate::post::statistics::sample;
    let (groups_path, states_path) = (out.join("groups.parquet"), out.join("states.parquet"));
    if !groups_path.is_file() || !states_path.is_file() {
        return Ok(());
    }
    let groups = parquet::read(&groups_path)?;
    if groups.height() == 0 || column_f64(&groups, "n_cases").iter().all(|n| n.unwrap_or(0.0) < 2.0) {
        return Ok(());
    }
    let states = parquet::read(&states_path)?;
    let summary = parquet::read(&out.join("summary.parquet"))?;
    // A group's label: its parameters that vary across the study, the seed excepted.
    let vary: Vec<&str> = varying(done).into_iter().filter(|k| *k != "seed").collect();
    // Each group's first case and label, hashed once per case.
    let mut first: BTreeMap<String, &Case> = BTreeMap::new();
    for c in done {
        first.entry(group_of(c).0).or_insert(c);
    }
    let label: BTreeMap<String, String> = first.iter().map(|(g, c)| (g.clone(), label_of(c, &vary))).collect();
    let gid = column_str(&groups, "group");
    let g = |name: &str| column_f64(&groups, name);
    let (n, conv, stable, unstable, nc, nstates) = (
        g("n_cases"),
        g("n_converged"),
        g("share_stable"),
        g("share_unstable"),
        g("share_not_converged"),
        g("n_states"),
    );
    let hist = column_str(&groups, "wrinkle_count_histogram");
    let stat = |m: &str, i: usize| (g(&format!("{m}_mean"))[i], g(&format!("{m}_ci95"))[i]);
    let _ = writeln!(md, "\n## Monte Carlo: groups\n");
    let _ = writeln!(md, "A group is the cases equal in every parameter but the seed (`groups.parquet`). Means over its converged cases ± the half-width of the 95 % confidence interval of the mean (Student's t). Stable: converged with no negative pivot.\n");
    let _ = writeln!(md, "| group | parameters | cases | converged | stable / unstable / not converged | states | crest counts (count:cases) | crests | wavelength (mm) | max abs w (mm) | strain energy (mJ) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    for i in 0..groups.height() {
        let id = gid[i].clone().unwrap_or_default();
        let (wc, wl, mw, en) =
            (stat("wrinkle_count", i), stat("wavelength_mm", i), stat("max_abs_w_mm", i), stat("strain_energy_mJ", i));
        let _ = writeln!(
            md,
            "| `{id}` | {} | {} | {} | {:.2} / {:.2} / {:.2} | {} | {} | {} | {} | {} | {} |",
            label.get(&id).cloned().unwrap_or_default(),
            n[i].unwrap_or(0.0),
            conv[i].unwrap_or(0.0),
            stable[i].unwrap_or(0.0),
            unstable[i].unwrap_or(0.0),
            nc[i].unwrap_or(0.0),
            nstates[i].unwrap_or(0.0),
            hist[i].clone().unwrap_or_default(),
            mean_ci(wc.0, wc.1, 2),
            mean_ci(wl.0, wl.1, 1),
            mean_ci(mw.0, mw.1, 3),
            mean_ci(en.0, en.1, 4),
        );
    }
    // The census.
    let _ = writeln!(md, "\n## Monte Carlo: states\n");
    let _ = writeln!(md, "The equilibria each group's seeds reached (`states.parquet`; the rule: `post::census`). Energy above the group's lowest, relative.\n");
    let _ = writeln!(md, "| group | state | cases (share) | energy above lowest | crests | wavelength (mm) | max abs w (mm) | neg. pivots | seeds |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    let sg = column_str(&states, "group");
    let s = |name: &str| column_f64(&states, name);
    let (st, sn, share, above, crests, wl, mw, piv) = (
        s("state"),
        s("n_cases"),
        s("share"),
        s("energy_above_lowest"),
        s("wrinkle_count"),
        s("wavelength_mm"),
        s("max_abs_w_mm"),
        s("negative_pivots"),
    );
    let seeds = column_str(&states, "seeds");
    let opt = |v: Option<f64>, p: usize| v.map_or("–".to_string(), |x| format!("{x:.p$}"));
    for i in 0..states.height() {
        let _ = writeln!(
            md,
            "| `{}` | {} | {} ({:.2}) | {:.2e} | {} | {} | {} | {} | {} |",
            sg[i].clone().unwrap_or_default(),
            opt(st[i], 0),
            opt(sn[i], 0),
            share[i].unwrap_or(f64::NAN),
            above[i].unwrap_or(f64::NAN),
            opt(crests[i], 0),
            opt(wl[i], 1),
            opt(mw[i], 3),
            opt(piv[i], 0),
            seeds[i].clone().unwrap_or_default(),
        );
    }
    // Per group, in seed order: histograms and running statistics.
    let (rg, rs) = (column_str(&summary, "group"), column_f64(&summary, "seed"));
    let (rc, re, rstate) = (
        column_f64(&summary, "wrinkle_count"),
        column_f64(&summary, "strain_energy_mJ"),
        column_f64(&summary, "state"),
    );
    let mut convergence = String::new();
    for (k, id) in gid.iter().flatten().enumerate().take(MAX_FIGURES) {
        let mut rows: Vec<usize> = (0..summary.height()).filter(|&r| rg[r].as_deref() == Some(id.as_str())).collect();
        rows.sort_by(|&a, &b| rs[a].unwrap_or(0.0).total_cmp(&rs[b].unwrap_or(0.0)));
        if rows.len() < 2 {
            continue;
        }
        let tag = format!("{k:02}_{}", &id[2..]);
        let mut counts: BTreeMap<u64, usize> = BTreeMap::new();
        for &r in &rows {
            if let Some(c) = rc[r] {
                *counts.entry(c as u64).or_default() += 1;
            }
        }
        let energies: Vec<f64> = rows.iter().filter_map(|&r| re[r]).filter(|e| e.is_finite()).collect();
        let lbl = label.get(id).cloned().unwrap_or_default();
        if !counts.is_empty() {
            let name = format!("mc_crests_{tag}.png");
            let pts: Vec<(f64, f64)> = counts.iter().map(|(c, k)| (*c as f64, *k as f64)).collect();
            line_chart(
                &plots.join(&name),
                &Axes {
                    title: &format!("crest count over the seeds, {lbl}"),
                    x_label: "crests along the section",
                    y_label: "cases",
                    log_x: false,
                    log_y: false,
                },
                &[Series { label: id.clone(), points: pts, markers: true, line: true }],
            )?;
            figures.push(name);
        }
        if energies.len() >= 2 {
            let (lo, hi) = energies.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &e| (a.min(e), b.max(e)));
            let bins = 10usize;
            let width = ((hi - lo) / bins as f64).max(f64::MIN_POSITIVE);
            let mut h = vec![0usize; bins];
            for e in &energies {
                h[(((e - lo) / width) as usize).min(bins - 1)] += 1;
            }
            let pts: Vec<(f64, f64)> =
                h.iter().enumerate().map(|(b, k)| (lo + (b as f64 + 0.5) * width, *k as f64)).collect();
            let name = format!("mc_energy_{tag}.png");
            line_chart(
                &plots.join(&name),
                &Axes {
                    title: &format!("strain energy over the seeds, {lbl}"),
                    x_label: "strain energy (mJ)",
                    y_label: "cases",
                    log_x: false,
                    log_y: false,
                },
                &[Series { label: id.clone(), points: pts, markers: true, line: true }],
            )?;
            figures.push(name);
        }
        // Running mean ± CI of the crest count, and the running share of state 0.
        let (mut mean, mut upper, mut lower, mut share0) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for m in 2..=rows.len() {
            let first = &rows[..m];
            let sm = sample(first.iter().filter_map(|&r| rc[r]));
            if let (Some(mu), Some(ci)) = (sm.mean, sm.ci95) {
                mean.push((m as f64, mu));
                upper.push((m as f64, mu + ci));
                lower.push((m as f64, mu - ci));
            }
            share0.push((m as f64, first.iter().filter(|&&r| rstate[r] == Some(0.0)).count() as f64 / m as f64));
        }
        if !mean.is_empty() {
            let name = format!("mc_convergence_{tag}.png");
            let series = [
                Series { label: "mean crest count".into(), points: mean.clone(), markers: false, line: true },
                Series { label: "+ 95 % CI".into(), points: upper.clone(), markers: false, line: true },
                Series { label: "- 95 % CI".into(), points: lower.clone(), markers: false, line: true },
            ];
            line_chart(
                &plots.join(&name),
                &Axes {
                    title: &format!("crest count as seeds are added, {lbl}"),
                    x_label: "seeds (in seed order)",
                    y_label: "crests",
                    log_x: false,
                    log_y: false,
                },
                &series,
            )?;
            figures.push(name);
            let name = format!("mc_state_share_{tag}.png");
            line_chart(
                &plots.join(&name),
                &Axes {
                    title: &format!("share of the lowest state as seeds are added, {lbl}"),
                    x_label: "seeds (in seed order)",
                    y_label: "share of state 0",
                    log_x: false,
                    log_y: false,
                },
                &[Series { label: "state 0".into(), points: share0.clone(), markers: false, line: true }],
            )?;
            figures.push(name);
        }
        let at = |m: usize| -> String {
            let i = mean.iter().position(|p| p.0 as usize == m);
            match i {
                Some(i) => format!(
                    "{:.2} ± {:.2}, {:.2}",
                    mean[i].1,
                    upper[i].1 - mean[i].1,
                    share0.iter().find(|p| p.0 as usize == m).map_or(f64::NAN, |p| p.1)
                ),
                None => "–".into(),
            }
        };
        let _ = writeln!(
            convergence,
            "| `{id}` | {lbl} | {} | {} | {} | {} | {} |",
            at(5),
            at(10),
            at(20),
            at(40),
            at(rows.len())
        );
    }
    if !convergence.is_empty() {
        let _ = writeln!(md, "\n## Monte Carlo: convergence\n");
        let _ = writeln!(md, "Mean crest count ± 95 % CI, and the share of the lowest state, after the first n seeds (in seed order). The interval narrows as 1/√n; when it is below the resolution you need, enough seeds have run.\n");
        let _ = writeln!(
            md,
            "| group | parameters | n = 5 | n = 10 | n = 20 | n = 40 | all |\n|---|---|---|---|---|---|---|"
        );
        md.push_str(&convergence);
    }
    // Metrics against each swept numeric parameter, one series per other combination.
    for key in &vary {
        let xs: Vec<Option<f64>> = column_f64(&groups, key);
        // A numeric parameter with at least two values (text parameters read as all-null).
        if xs.iter().flatten().map(|x| x.to_bits()).collect::<std::collections::BTreeSet<_>>().len() < 2 {
            continue;
        }
        let others: Vec<&str> = vary.iter().copied().filter(|k| k != key).collect();
        for (metric, unit) in
            [("wavelength_mm", "wavelength (mm)"), ("wrinkle_count", "crests"), ("max_abs_w_mm", "max abs w (mm)")]
        {
            let (mu, ci) = (g(&format!("{metric}_mean")), g(&format!("{metric}_ci95")));
            let mut by: BTreeMap<String, Vec<(f64, f64, f64)>> = BTreeMap::new();
            for i in 0..groups.height() {
                let (Some(x), Some(m)) = (xs[i], mu[i]) else { continue };
                let other =
                    gid[i].as_ref().and_then(|g| first.get(g)).map(|c| label_of(c, &others)).unwrap_or_default();
                by.entry(other).or_default().push((x, m, ci[i].unwrap_or(0.0)));
            }
            if by.is_empty() {
                continue;
            }
            let mut series = Vec::new();
            for (other, mut pts) in by {
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let name = if other.is_empty() { "mean".to_string() } else { other };
                series.push(Series {
                    label: name.clone(),
                    points: pts.iter().map(|p| (p.0, p.1)).collect(),
                    markers: true,
                    line: true,
                });
                series.push(Series {
                    label: format!("{name} + 95 % CI"),
                    points: pts.iter().map(|p| (p.0, p.1 + p.2)).collect(),
                    markers: false,
                    line: true,
                });
                series.push(Series {
                    label: format!("{name} - 95 % CI"),
                    points: pts.iter().map(|p| (p.0, p.1 - p.2)).collect(),
                    markers: false,
                    line: true,
                });
            }
            let name = format!("mc_{metric}_vs_{key}.png");
            line_chart(
                &plots.join(&name),
                &Axes {
                    title: &format!("{unit} against {key}, mean over seeds ± 95 % CI"),
                    x_label: key,
                    y_label: unit,
                    log_x: false,
                    log_y: false,
                },
                &series,
            )?;
            figures.push(name);
        }
    }
    Ok(())
}
