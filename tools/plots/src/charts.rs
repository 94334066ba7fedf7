//! The two charts: the 1€ filter tuning (rest jitter against lag over the sweep, the defaults
//! marked) and the editor frame times against `vkcube` (the DESIGN §10 budget of twice its
//! frame marked). Must not read files (the rows come from `table`).

use plotters::prelude::*;

use crate::picture::Picture;
use crate::table::{FrameRow, FrameSource, TuningKind, TuningRow, LAG_COLUMN, REACH_COLUMN};
use crate::Failure;

/// The charts' size, pixels.
pub const WIDTH: u32 = 1000;
pub const HEIGHT: u32 = 620;
/// The tuning plot has two panels side by side.
pub const TUNING_WIDTH: u32 = 1400;
/// The rest jitter the defaults must not exceed (mm RMS): `JITTER_TARGET` of
/// `benches/filter_tuning.rs`, whose rule chose them.
pub const JITTER_BUDGET_MM: f64 = 0.2;
/// DESIGN §10: the editor frame within this many `vkcube` frames.
pub const VKCUBE_FACTOR: f64 = 2.0;

pub const FONT: &str = "sans-serif";

/// Registers the font egui ships, once.
pub fn font() -> Result<(), Failure> {
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *ONCE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT)
            .is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(Failure::other("the built-in font does not load"))
    }
}

pub fn drawing<E: std::fmt::Debug>(e: E) -> Failure {
    Failure::other(format!("cannot draw the chart: {e:?}"))
}

const BLUE_SWEEP: RGBColor = RGBColor(70, 110, 190);
const RED_CHOSEN: RGBColor = RGBColor(210, 40, 40);
const ORANGE: RGBColor = RGBColor(230, 140, 20);
const GREEN: RGBColor = RGBColor(40, 150, 70);
const GREY: RGBColor = RGBColor(150, 150, 150);

/// Two panels over rest jitter (x): the steady lag of a 0.5 m/s sweep, and the reach error
/// that chose the defaults (y, log scales). Every setting of the sweep, the axis mode and the
/// EMA of the same rest jitter; the raw noise and the jitter budget as vertical lines; the
/// defaults circled and named.
pub fn filter_tuning(rows: &[TuningRow]) -> Result<Picture, Failure> {
    font()?;
    let mut pic = Picture::blank(TUNING_WIDTH, HEIGHT);
    {
        let root =
            BitMapBackend::with_buffer(&mut pic.rgb, (TUNING_WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        let root = root
            .titled(
                "1€ filter tuning over the sweep (synthetic 120 Hz hand streams, benches/filter_tuning.rs)",
                (FONT, 22),
            )
            .map_err(drawing)?;
        let (left, right) = root.split_horizontally(TUNING_WIDTH / 2);
        tuning_panel(
            &left,
            rows,
            |r| r.lag_ms,
            format!("lag at 0.5 m/s, ms ({LAG_COLUMN}, log scale)"),
            "ms",
            false,
        )?;
        tuning_panel(
            &right,
            rows,
            |r| r.reach_rms_mm,
            format!("reach error RMS, mm ({REACH_COLUMN}, log scale)"),
            "mm",
            true,
        )?;
        root.present().map_err(drawing)?;
    }
    Ok(pic)
}

fn tuning_panel(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    rows: &[TuningRow],
    y_of: fn(&TuningRow) -> f64,
    y_desc: String,
    unit: &str,
    legend: bool,
) -> Result<(), Failure> {
    let plotted: Vec<&TuningRow> = rows
        .iter()
        .filter(|r| r.kind != TuningKind::Raw && y_of(r) > 0.0)
        .collect();
    let raw = rows.iter().find(|r| r.kind == TuningKind::Raw);
    let xmax = rows
        .iter()
        .map(|r| r.jitter_mm)
        .fold(JITTER_BUDGET_MM, f64::max)
        * 1.08;
    let ys = plotted.iter().map(|r| y_of(r));
    let ymin = ys.clone().fold(f64::INFINITY, f64::min).min(1.0) * 0.8;
    let ymax = ys.fold(0.0, f64::max).max(ymin * 10.0) * 3.0;
    let mut chart = ChartBuilder::on(area)
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..xmax, (ymin..ymax).log_scale())
        .map_err(drawing)?;
    chart
        .configure_mesh()
        .x_desc("rest jitter RMS, mm (lower is steadier)")
        .y_desc(y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(drawing)?;
    let vline = |x: f64| vec![(x, ymin), (x, ymax)];
    chart
        .draw_series(LineSeries::new(
            vline(JITTER_BUDGET_MM),
            BLACK.stroke_width(2),
        ))
        .map_err(drawing)?
        .label(format!("rest jitter budget {JITTER_BUDGET_MM} mm"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    if let Some(r) = raw {
        chart
            .draw_series(LineSeries::new(vline(r.jitter_mm), GREY.stroke_width(2)))
            .map_err(drawing)?
            .label(format!("unfiltered stream {:.2} mm", r.jitter_mm))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREY.stroke_width(2)));
    }
    let of = |k: TuningKind| plotted.iter().filter(move |r| r.kind == k);
    chart
        .draw_series(
            of(TuningKind::Grid)
                .map(|r| Circle::new((r.jitter_mm, y_of(r)), 4, BLUE_SWEEP.mix(0.7).filled())),
        )
        .map_err(drawing)?
        .label("1€ vector mode, the sweep")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, BLUE_SWEEP.filled()));
    chart
        .draw_series(
            of(TuningKind::Axis)
                .map(|r| TriangleMarker::new((r.jitter_mm, y_of(r)), 7, ORANGE.filled())),
        )
        .map_err(drawing)?
        .label("1€ axis mode, default parameters")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 7, ORANGE.filled()));
    chart
        .draw_series(
            of(TuningKind::Ema)
                .map(|r| Cross::new((r.jitter_mm, y_of(r)), 7, GREEN.stroke_width(3))),
        )
        .map_err(drawing)?
        .label("EMA with the defaults' rest jitter")
        .legend(|(x, y)| Cross::new((x + 10, y), 7, GREEN.stroke_width(3)));
    for r in of(TuningKind::Chosen) {
        let at = (r.jitter_mm, y_of(r));
        chart
            .draw_series([
                Circle::new(at, 11, RED_CHOSEN.stroke_width(3)),
                Circle::new(at, 4, RED_CHOSEN.filled()),
            ])
            .map_err(drawing)?;
        chart
            .draw_series([EmptyElement::at(at)
                + Text::new(
                    format!(
                        "default ({}): {:.3} mm, {:.1} {unit}",
                        r.params,
                        r.jitter_mm,
                        y_of(r)
                    ),
                    (14, 8),
                    (FONT, 16).into_font().color(&RED_CHOSEN),
                )])
            .map_err(drawing)?;
    }
    if legend {
        chart
            .configure_series_labels()
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(drawing)?;
    }
    Ok(())
}

/// Horizontal bars, one per case: the range of the medians over the runs (the bar, its lighter
/// end the spread), the worst p95 as a tick; `vkcube` and the budget of twice it as vertical
/// lines.
pub fn frame_times(rows: &[FrameRow]) -> Result<Picture, Failure> {
    font()?;
    let vkcube = rows
        .iter()
        .find(|r| r.source == FrameSource::Vkcube)
        .map(|r| r.median_max_ms)
        .ok_or_else(|| Failure::bad("no vkcube row"))?;
    let budget = VKCUBE_FACTOR * vkcube;
    let xmax = rows
        .iter()
        .map(|r| r.p95_max_ms.unwrap_or(r.median_max_ms))
        .fold(budget, f64::max)
        * 1.45;
    let n = rows.len();
    let mut pic = Picture::blank(WIDTH, HEIGHT);
    {
        let root = BitMapBackend::with_buffer(&mut pic.rgb, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Editor frame at 1280x720 against vkcube on the same device",
                (FONT, 22),
            )
            .margin(18)
            .x_label_area_size(50)
            .y_label_area_size(10)
            .build_cartesian_2d(0.0..xmax, -0.6..(n as f64 - 0.4))
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(0)
            .x_desc("milliseconds per frame (median; the tick is the p95)")
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 17))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(drawing)?;
        let color = |s: FrameSource| match s {
            FrameSource::Vkcube => GREEN,
            FrameSource::Window => BLUE_SWEEP,
            FrameSource::Offscreen => GREY,
        };
        for (i, r) in rows.iter().enumerate() {
            // Top to bottom in the file's order.
            let y = (n - 1 - i) as f64;
            let c = color(r.source);
            let mut shapes = vec![
                Rectangle::new([(0.0, y - 0.3), (r.median_min_ms, y + 0.3)], c.filled()),
                Rectangle::new(
                    [(r.median_min_ms, y - 0.3), (r.median_max_ms, y + 0.3)],
                    c.mix(0.45).filled(),
                ),
            ];
            if let Some(p) = r.p95_max_ms {
                shapes.push(Rectangle::new(
                    [(r.median_max_ms, y - 0.03), (p, y + 0.03)],
                    BLACK.filled(),
                ));
                shapes.push(Rectangle::new(
                    [(p - 0.08, y - 0.2), (p + 0.08, y + 0.2)],
                    BLACK.filled(),
                ));
            }
            chart.draw_series(shapes).map_err(drawing)?;
            let median = if r.median_min_ms == r.median_max_ms {
                format!("{:.1} ms", r.median_max_ms)
            } else {
                format!("{:.1}–{:.1} ms", r.median_min_ms, r.median_max_ms)
            };
            let end = r.p95_max_ms.unwrap_or(r.median_max_ms) + xmax * 0.01;
            chart
                .draw_series([Text::new(
                    format!("{}  {median}", r.case),
                    (end, y + 0.12),
                    (FONT, 16).into_font().color(&BLACK),
                )])
                .map_err(drawing)?;
        }
        let top = n as f64 - 0.4;
        chart
            .draw_series(LineSeries::new(
                [(budget, -0.6), (budget, top)],
                RED_CHOSEN.stroke_width(2),
            ))
            .map_err(drawing)?
            .label(format!(
                "budget: {VKCUBE_FACTOR} x vkcube = {budget:.1} ms (DESIGN §10)"
            ))
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], RED_CHOSEN.stroke_width(2))
            });
        for (s, what) in [
            (
                FrameSource::Window,
                "the editor window with its UI (AIRPUPPET_FRAME_LOG)",
            ),
            (
                FrameSource::Offscreen,
                "the scene offscreen (cargo bench --bench render)",
            ),
            (FrameSource::Vkcube, "vkcube, the reference"),
        ] {
            if rows.iter().any(|r| r.source == s) {
                chart
                    .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
                    .map_err(drawing)?
                    .label(what)
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 6), (x + 20, y + 6)], color(s).filled())
                    });
            }
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(drawing)?;
        root.present().map_err(drawing)?;
    }
    Ok(pic)
}
