//! PNG plots of a probe against its references.

use super::compare::BandCheck;
use std::path::Path;

/// Registers a system TrueType font for plot text once (DejaVu Sans on Debian).
pub fn ensure_font() -> Result<(), String> {
    static FONT: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    FONT.get_or_init(|| {
        let candidates = ["/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf", "/usr/share/fonts/dejavu/DejaVuSans.ttf"];
        for c in candidates {
            if let Ok(bytes) = std::fs::read(c) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                return plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, bytes).map_err(|_| format!("{c}: not a usable font"));
            }
        }
        Err("no TrueType font found for plot text (install fonts-dejavu-core)".into())
    })
    .clone()
}

/// The quantities, with their units, on a plot's axes.
pub struct Axes {
    pub x: String,
    pub y: String,
}

/// PNG plot of one probe against its reference curves over the run's time
/// span, with their band (probe key `band`) shaded where it was checked and
/// the analytical value (probe key `expect`) as a line.
pub fn plot(path: &Path, title: &str, axes: &Axes, ts: &[f64], vs: &[f64], refs: &[(String, Vec<(f64, f64)>)], band: Option<&BandCheck>, expect: Option<f64>) -> Result<(), String> {
    use plotters::prelude::*;
    ensure_font()?;
    crate::files::check_output(path)?;
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (tmin, tmax) = (ts.first().copied().unwrap_or(0.0), ts.last().copied().unwrap_or(0.0));
    let shown = |p: &&(f64, f64)| p.0 >= tmin && p.0 <= tmax;
    let refs: Vec<(&String, Vec<(f64, f64)>)> = refs.iter().map(|(l, pts)| (l, pts.iter().filter(shown).copied().collect())).collect();
    let all_v = vs.iter().copied().chain(refs.iter().flat_map(|r| r.1.iter().map(|p| p.1))).chain(expect);
    let (vmin, vmax) = all_v.filter(|v| v.is_finite()).fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    let pad = ((vmax - vmin) * 0.08).max(1e-12);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(tmin..tmax.max(tmin + 1e-12), (vmin - pad)..(vmax + pad))
        .map_err(|e| e.to_string())?;
    chart.configure_mesh().x_desc(axes.x.as_str()).y_desc(axes.y.as_str()).draw().map_err(|e| e.to_string())?;
    if let Some(b) = band.filter(|b| b.envelope.len() >= 2) {
        let outline: Vec<(f64, f64)> = b.envelope.iter().map(|e| (e.0, e.1)).chain(b.envelope.iter().rev().map(|e| (e.0, e.2))).collect();
        let shade = RGBColor(255, 200, 120);
        chart
            .draw_series(std::iter::once(Polygon::new(outline, shade.mix(0.5).filled())))
            .map_err(|e| e.to_string())?
            .label(format!("references' band +-{} to the peak of their mean: in it at {} of {}", b.tolerance, b.inside, b.of))
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], shade.mix(0.5).filled()));
    }
    chart
        .draw_series(LineSeries::new(ts.iter().copied().zip(vs.iter().copied()), BLUE.stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label("cosim")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    if let Some(e) = expect {
        chart
            .draw_series(LineSeries::new([(tmin, e), (tmax, e)], BLACK.stroke_width(1)))
            .map_err(|e| e.to_string())?
            .label(format!("expected (analytical): {e}"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1)));
    }
    let colors = [RED, BLACK, GREEN, MAGENTA];
    for (k, (label, pts)) in refs.iter().enumerate() {
        let c = colors[k % colors.len()];
        chart.draw_series(pts.iter().map(|&(t, v)| Circle::new((t, v), 3, c.filled()))).map_err(|e| e.to_string())?.label(label.as_str()).legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
    }
    chart.configure_series_labels().position(SeriesLabelPosition::UpperLeft).background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}
