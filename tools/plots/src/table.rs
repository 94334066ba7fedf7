//! The plots' inputs: the CSVs the benchmarks write (`docs/data/*.csv`) and the callout file of
//! a labelled screenshot, read into rows with every field checked (finite numbers, known
//! kinds); errors name `file:line` and the field. Must not draw.

use std::path::Path;

use crate::Failure;

/// A CSV file without quoting: a header line, then rows; `#` lines and blank lines skipped.
struct Csv {
    name: String,
    header: Vec<String>,
    rows: Vec<(usize, Vec<String>)>,
}

fn lines(path: &Path) -> Result<(String, Vec<(usize, String)>), Failure> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure::bad(format!("{name}: cannot read: {e}")))?;
    let lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim().to_string()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
        .collect();
    Ok((name, lines))
}

impl Csv {
    fn read(path: &Path, required: &[&str]) -> Result<Csv, Failure> {
        let (name, mut lines) = lines(path)?;
        if lines.is_empty() {
            return Err(Failure::bad(format!(
                "{name}: empty, expected a header line"
            )));
        }
        let (hl, header) = lines.remove(0);
        let header: Vec<String> = header.split(',').map(|h| h.trim().to_string()).collect();
        for r in required {
            if !header.iter().any(|h| h == r) {
                return Err(Failure::bad(format!("{name}:{hl}: no column {r:?}")));
            }
        }
        let mut rows = Vec::new();
        for (n, l) in lines {
            let cells: Vec<String> = l.split(',').map(|c| c.trim().to_string()).collect();
            if cells.len() != header.len() {
                return Err(Failure::bad(format!(
                    "{name}:{n}: {} fields, the header has {}",
                    cells.len(),
                    header.len()
                )));
            }
            rows.push((n, cells));
        }
        if rows.is_empty() {
            return Err(Failure::bad(format!("{name}: no rows after the header")));
        }
        Ok(Csv { name, header, rows })
    }

    fn get<'a>(&self, row: &'a [String], field: &str) -> &'a str {
        let i = self.header.iter().position(|h| h == field).unwrap_or(0);
        row.get(i).map(String::as_str).unwrap_or("")
    }

    fn num(&self, line: usize, row: &[String], field: &str) -> Result<f64, Failure> {
        let s = self.get(row, field);
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                Failure::bad(format!(
                    "{}:{line}: field {field}: {s:?} is not a finite number",
                    self.name
                ))
            })
    }

    /// A number, or `None` for an empty field.
    fn opt_num(&self, line: usize, row: &[String], field: &str) -> Result<Option<f64>, Failure> {
        if self.get(row, field).is_empty() {
            return Ok(None);
        }
        self.num(line, row, field).map(Some)
    }
}

/// What a row of the filter tuning is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TuningKind {
    /// The unfiltered stream.
    Raw,
    /// A setting of the sweep.
    Grid,
    /// The defaults.
    Chosen,
    /// The defaults in axis mode.
    Axis,
    /// A constant-cutoff low-pass with the defaults' rest jitter.
    Ema,
}

/// One row of `cargo bench --bench filter_tuning -- --csv FILE`.
#[derive(Clone, Debug)]
pub struct TuningRow {
    pub kind: TuningKind,
    /// `min_cutoff, beta, d_cutoff` as written.
    pub params: String,
    pub jitter_mm: f64,
    pub lag_ms: f64,
    /// RMS distance from the true path over the minimum-jerk reaches: what chose the defaults.
    pub reach_rms_mm: f64,
}

/// The lag column the plot shows: a 0.5 m/s sweep.
pub const LAG_COLUMN: &str = "lag_0.5_ms";
/// The reach error column.
pub const REACH_COLUMN: &str = "reach_rms_mm";

pub fn filter_tuning(path: &Path) -> Result<Vec<TuningRow>, Failure> {
    let csv = Csv::read(
        path,
        &[
            "kind",
            "min_cutoff",
            "beta",
            "d_cutoff",
            "rest_jitter_mm",
            LAG_COLUMN,
            REACH_COLUMN,
        ],
    )?;
    let mut out = Vec::new();
    for (n, row) in &csv.rows {
        let kind = match csv.get(row, "kind") {
            "raw" => TuningKind::Raw,
            "grid" => TuningKind::Grid,
            "chosen" => TuningKind::Chosen,
            "axis" => TuningKind::Axis,
            "ema" => TuningKind::Ema,
            k => {
                return Err(Failure::bad(format!(
                    "{}:{n}: field kind: {k:?} is not raw, grid, chosen, axis or ema",
                    csv.name
                )))
            }
        };
        let jitter_mm = csv.num(*n, row, "rest_jitter_mm")?;
        let lag_ms = csv.num(*n, row, LAG_COLUMN)?;
        let reach_rms_mm = csv.num(*n, row, REACH_COLUMN)?;
        if jitter_mm < 0.0 || lag_ms < 0.0 || reach_rms_mm < 0.0 {
            return Err(Failure::bad(format!(
                "{}:{n}: rest_jitter_mm, {LAG_COLUMN} and {REACH_COLUMN} must be >= 0",
                csv.name
            )));
        }
        let params = format!(
            "{}, {}, {}",
            csv.get(row, "min_cutoff"),
            csv.get(row, "beta"),
            csv.get(row, "d_cutoff")
        );
        out.push(TuningRow {
            kind,
            params,
            jitter_mm,
            lag_ms,
            reach_rms_mm,
        });
    }
    if !out.iter().any(|r| r.kind == TuningKind::Chosen) {
        return Err(Failure::bad(format!("{}: no row of kind chosen", csv.name)));
    }
    Ok(out)
}

/// Where a frame time was measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameSource {
    /// `vkcube` at the same size on the same device: the budget's reference.
    Vkcube,
    /// The editor window with its UI (`AIRPUPPET_FRAME_LOG`).
    Window,
    /// The scene alone, offscreen (`cargo bench --bench render`).
    Offscreen,
}

/// One measured case: the range of the medians over the runs, and the worst p95.
#[derive(Clone, Debug)]
pub struct FrameRow {
    pub case: String,
    pub source: FrameSource,
    pub median_min_ms: f64,
    pub median_max_ms: f64,
    pub p95_max_ms: Option<f64>,
}

pub fn frame_times(path: &Path) -> Result<Vec<FrameRow>, Failure> {
    let csv = Csv::read(
        path,
        &[
            "case",
            "source",
            "median_min_ms",
            "median_max_ms",
            "p95_max_ms",
        ],
    )?;
    let mut out = Vec::new();
    for (n, row) in &csv.rows {
        let source = match csv.get(row, "source") {
            "vkcube" => FrameSource::Vkcube,
            "window" => FrameSource::Window,
            "offscreen" => FrameSource::Offscreen,
            s => {
                return Err(Failure::bad(format!(
                    "{}:{n}: field source: {s:?} is not vkcube, window or offscreen",
                    csv.name
                )))
            }
        };
        let lo = csv.num(*n, row, "median_min_ms")?;
        let hi = csv.num(*n, row, "median_max_ms")?;
        if !(lo > 0.0 && hi >= lo) {
            return Err(Failure::bad(format!(
                "{}:{n}: field median_max_ms: need 0 < median_min_ms <= median_max_ms",
                csv.name
            )));
        }
        let p95 = csv.opt_num(*n, row, "p95_max_ms")?;
        if p95.is_some_and(|p| p < lo) {
            return Err(Failure::bad(format!(
                "{}:{n}: field p95_max_ms: below the median",
                csv.name
            )));
        }
        out.push(FrameRow {
            case: csv.get(row, "case").to_string(),
            source,
            median_min_ms: lo,
            median_max_ms: hi,
            p95_max_ms: p95,
        });
    }
    if out
        .iter()
        .filter(|r| r.source == FrameSource::Vkcube)
        .count()
        != 1
    {
        return Err(Failure::bad(format!(
            "{}: expected exactly one row with source vkcube (the budget is twice it)",
            csv.name
        )));
    }
    Ok(out)
}

/// A numbered callout on a screenshot: the point it marks (pixels) and its text.
#[derive(Clone, Debug)]
pub struct Label {
    pub x: i32,
    pub y: i32,
    pub text: String,
}

/// `X Y TEXT` per line (pixels from the top left), within a `width` x `height` picture.
pub fn labels(path: &Path, width: u32, height: u32) -> Result<Vec<Label>, Failure> {
    let (name, lines) = lines(path)?;
    let mut out = Vec::new();
    for (n, l) in lines {
        let mut words = l.splitn(3, char::is_whitespace);
        let (Some(x), Some(y), Some(text)) = (words.next(), words.next(), words.next()) else {
            return Err(Failure::bad(format!("{name}:{n}: expected `X Y TEXT`")));
        };
        let coord = |s: &str, what: &str, max: u32| {
            s.parse::<i32>()
                .ok()
                .filter(|v| (0..max as i32).contains(v))
                .ok_or_else(|| {
                    Failure::bad(format!(
                        "{name}:{n}: field {what}: {s:?} is not a pixel within 0..{max}"
                    ))
                })
        };
        out.push(Label {
            x: coord(x, "X", width)?,
            y: coord(y, "Y", height)?,
            text: text.trim().to_string(),
        });
    }
    if out.is_empty() {
        return Err(Failure::bad(format!("{name}: no labels")));
    }
    Ok(out)
}
