//! Writing a study's results: `results.csv` (one row per run), `results.json` (everything,
//! with the spec and the charts' fits), `groups.csv` (the bisections) and the charts.

use super::StudyResults;
use super::charts::draw_charts;
use super::execute::RunRecord;
use super::spec::value_text;
use isomorph_core::io::write_file_atomically;
use isomorph_core::{CoreError, Result};
use std::collections::BTreeSet;
use std::path::Path;

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) { format!("\"{}\"", text.replace('"', "\"\"")) } else { text.to_string() }
}

fn number(v: f64) -> String {
    if v.is_finite() { format!("{v:e}") } else { String::new() }
}

/// The runs as CSV: index, group, reference, the axes, status, failed step, reason, every
/// metric (blank where not measured), warnings.
pub fn runs_csv(results: &StudyResults) -> String {
    let runs: Vec<&RunRecord> = results.references.iter().chain(&results.runs).collect();
    let axes: Vec<String> = results
        .spec
        .axes
        .iter()
        .map(|a| a.name().to_string())
        .chain(results.spec.bisect.iter().map(|b| b.key.clone()))
        .collect();
    let metrics: BTreeSet<&String> = runs.iter().flat_map(|r| r.metrics.keys()).collect();
    let mut out = String::new();
    let mut header = vec!["index".to_string(), "group".into(), "reference".into()];
    header.extend(axes.iter().cloned());
    header.extend(["status".into(), "failed_step".into(), "reason".into()]);
    header.extend(metrics.iter().map(|m| (*m).clone()));
    header.push("warnings".into());
    out.push_str(&header.iter().map(|h| csv_field(h)).collect::<Vec<_>>().join(","));
    out.push('\n');
    for run in runs {
        let mut row = vec![
            run.index.to_string(),
            run.group.map(|g| g.to_string()).unwrap_or_default(),
            if run.reference { "1".into() } else { "0".into() },
        ];
        for a in &axes {
            row.push(run.values.get(a).map(value_text).unwrap_or_default());
        }
        let (step, reason) = match &run.outcome {
            super::Outcome::Completed => (String::new(), String::new()),
            super::Outcome::Unstable { step, reason, .. } => (step.to_string(), reason.clone()),
            super::Outcome::Failed { reason } => (String::new(), reason.clone()),
        };
        row.extend([run.outcome.status().to_string(), step, reason]);
        for m in &metrics {
            row.push(run.metrics.get(*m).map(|v| number(*v)).unwrap_or_default());
        }
        row.push(run.warnings.join(" | "));
        out.push_str(&row.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(","));
        out.push('\n');
    }
    out
}

/// The bisections as CSV: the group, its axes, the largest stable and smallest unstable
/// values, the reason, and the first trial's predictions.
pub fn groups_csv(results: &StudyResults) -> String {
    let axes: Vec<String> = results.spec.axes.iter().map(|a| a.name().to_string()).collect();
    let metrics: BTreeSet<&String> = results.groups.iter().flat_map(|g| g.metrics.keys()).collect();
    let mut header = vec!["group".to_string()];
    header.extend(axes.iter().cloned());
    header.extend(["key".into(), "largest_stable".into(), "smallest_unstable".into(), "reason".into()]);
    header.extend(metrics.iter().map(|m| (*m).clone()));
    let mut out = header.iter().map(|h| csv_field(h)).collect::<Vec<_>>().join(",");
    out.push('\n');
    for g in &results.groups {
        let mut row = vec![g.group.to_string()];
        for a in &axes {
            row.push(g.values.get(a).map(value_text).unwrap_or_default());
        }
        row.push(g.key.clone());
        row.push(g.largest_stable.map(number).unwrap_or_default());
        row.push(g.smallest_unstable.map(number).unwrap_or_default());
        row.push(g.reason.clone().unwrap_or_default());
        for m in &metrics {
            row.push(g.metrics.get(*m).map(|v| number(*v)).unwrap_or_default());
        }
        out.push_str(&row.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(","));
        out.push('\n');
    }
    out
}

/// Draws the charts into `dir` (recording their fits in `results`) and writes the files;
/// returns the paths written.
pub fn write_results(results: &mut StudyResults, dir: &Path) -> Result<Vec<String>> {
    std::fs::create_dir_all(dir).map_err(|e| CoreError::io(dir.display().to_string(), e))?;
    let mut files = Vec::new();
    results.charts = draw_charts(results, dir)?;
    files
        .extend(results.charts.iter().filter(|c| c.skipped.is_none()).map(|c| dir.join(&c.file).display().to_string()));
    let csv = dir.join("results.csv");
    write_file_atomically(&csv, &runs_csv(results))?;
    files.push(csv.display().to_string());
    if !results.groups.is_empty() {
        let groups = dir.join("groups.csv");
        write_file_atomically(&groups, &groups_csv(results))?;
        files.push(groups.display().to_string());
    }
    let json = dir.join("results.json");
    let text = serde_json::to_string_pretty(results).map_err(|e| CoreError::invalid("results", e.to_string()))?;
    write_file_atomically(&json, &text)?;
    files.push(json.display().to_string());
    Ok(files)
}
