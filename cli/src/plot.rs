//! SVG plots for `dymesh eval` (plotters, SVG backend only): the
//! rate-distortion curve of a settings sweep and the error per frame.

use plotters::prelude::*;
use serde::Serialize;
use std::path::Path;

/// One point of a settings sweep.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RdPoint {
    /// What was swept, e.g. `"kg 0.1"`.
    pub label: String,
    /// Bits per frame and vertex.
    pub bpfv: f64,
    /// KG error in percent.
    pub kg_percent: f64,
    /// STED.
    pub sted: f64,
}

fn err(e: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(hi.abs() * 0.05).max(1e-9);
    ((lo - pad).max(0.0), hi + pad)
}

/// Draws bpfv against KG error (left) and against STED (right); `marked`
/// (e.g. the evaluated file) is drawn as a separate red point.
///
/// ```
/// use dymesh_cli::plot::{rd_svg, RdPoint};
/// let p = |kg: f64, bpfv: f64| RdPoint { label: format!("kg {kg}"), bpfv, kg_percent: kg, sted: kg / 20.0 };
/// let path = std::env::temp_dir().join("dymesh-doc-rd.svg");
/// rd_svg(&path, "RD", &[p(0.05, 1.0), p(0.1, 0.6), p(0.2, 0.4)], None).unwrap();
/// ```
pub fn rd_svg(
    path: &Path,
    title: &str,
    points: &[RdPoint],
    marked: Option<&RdPoint>,
) -> std::io::Result<()> {
    let root = SVGBackend::new(path, (960, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(err)?;
    let panels = root.split_evenly((1, 2));
    let all: Vec<&RdPoint> = points.iter().chain(marked).collect();
    let (b0, b1) = range(all.iter().map(|p| p.bpfv));
    for (panel, (name, pick)) in panels.iter().zip([
        (
            "KG error (%)",
            (|p: &RdPoint| p.kg_percent) as fn(&RdPoint) -> f64,
        ),
        ("STED", |p: &RdPoint| p.sted),
    ]) {
        let (x0, x1) = range(all.iter().map(|p| pick(p)));
        let mut chart = ChartBuilder::on(panel)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, b0..b1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(name)
            .y_desc("bits per frame and vertex")
            .draw()
            .map_err(err)?;
        let mut sorted: Vec<&RdPoint> = points.iter().collect();
        sorted.sort_by(|a, b| pick(a).total_cmp(&pick(b)));
        chart
            .draw_series(LineSeries::new(
                sorted.iter().map(|p| (pick(p), p.bpfv)),
                BLUE.stroke_width(2),
            ))
            .map_err(err)?
            .label("sweep")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE));
        chart
            .draw_series(
                sorted
                    .iter()
                    .map(|p| Circle::new((pick(p), p.bpfv), 4, BLUE.filled())),
            )
            .map_err(err)?;
        chart
            .draw_series(sorted.iter().map(|p| {
                Text::new(
                    p.label.clone(),
                    (pick(p), p.bpfv),
                    ("sans-serif", 12).into_font(),
                )
            }))
            .map_err(err)?;
        if let Some(m) = marked {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (pick(m), m.bpfv),
                    6,
                    RED.filled(),
                )))
                .map_err(err)?
                .label(m.label.clone())
                .legend(|(x, y)| Circle::new((x + 9, y), 5, RED.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)
}

/// Draws per-frame error curves: `series` holds (name, one value per frame).
pub fn frames_svg(
    path: &Path,
    title: &str,
    y_desc: &str,
    series: &[(&str, Vec<f64>)],
) -> std::io::Result<()> {
    let root = SVGBackend::new(path, (960, 400)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let frames = series.iter().map(|s| s.1.len()).max().unwrap_or(1).max(2);
    let (_, y1) = range(series.iter().flat_map(|s| s.1.iter().copied()));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0f64..(frames - 1) as f64, 0f64..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("frame")
        .y_desc(y_desc)
        .draw()
        .map_err(err)?;
    let colors = [BLUE, RED, GREEN, MAGENTA, CYAN];
    for (i, (name, values)) in series.iter().enumerate() {
        let c = colors[i % colors.len()];
        chart
            .draw_series(LineSeries::new(
                values.iter().enumerate().map(|(f, &v)| (f as f64, v)),
                c.stroke_width(2),
            ))
            .map_err(err)?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plots_are_svg() {
        let dir = tempfile::tempdir().unwrap();
        let pts: Vec<RdPoint> = [0.05, 0.1, 0.2]
            .iter()
            .map(|&k| RdPoint {
                label: format!("kg {k}"),
                bpfv: 1.0 / k,
                kg_percent: k,
                sted: k / 10.0,
            })
            .collect();
        let p = dir.path().join("rd.svg");
        rd_svg(&p, "test", &pts, Some(&pts[1])).unwrap();
        let s = std::fs::read_to_string(&p).unwrap();
        assert!(s.starts_with("<svg") && s.contains("STED"), "{}", &s[..100]);
        let q = dir.path().join("f.svg");
        frames_svg(&q, "t", "error", &[("rms", vec![0.0, 1.0, 0.5])]).unwrap();
        assert!(std::fs::read_to_string(&q).unwrap().contains("frame"));
    }
}
