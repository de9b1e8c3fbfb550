//! `lander plot`: learning curves from run CSVs (`lander learn`'s progress, DAgger's
//! iterations, a benchmark's table), one line per file with a legend, as SVG or PNG
//! (`plotters`; text in DejaVu Sans, embedded, so no system fonts are needed). Columns are
//! chosen by name; rows whose value is empty (an update without an evaluation) are skipped.
//! The figure is written to a temporary file and renamed, so `--out` is never partial.
use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path} is not a readable CSV: {reason}")]
    Csv { path: PathBuf, reason: String },
    #[error("{path} has no column {column:?} (it has: {found})")]
    MissingColumn {
        path: PathBuf,
        column: String,
        found: String,
    },
    #[error("{path}: row {row}: {column} = {value:?} is not a number")]
    NotANumber {
        path: PathBuf,
        row: usize,
        column: String,
        value: String,
    },
    #[error("{path} has no rows with both {x} and {y}")]
    Empty { path: PathBuf, x: String, y: String },
    #[error("{0}: the figure is written as .svg or .png")]
    Format(PathBuf),
    #[error("drawing {path} failed: {reason}")]
    Draw { path: PathBuf, reason: String },
}

/// One line of the figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// Column `x` against column `y` of the CSV at `path`, labelled by the file's name.
pub fn read_series(path: &Path, x: &str, y: &str) -> Result<Series, PlotError> {
    let csv_error = |e: csv::Error| PlotError::Csv {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let file = std::fs::File::open(path).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut reader = csv::Reader::from_reader(file);
    let headers = reader.headers().map_err(csv_error)?.clone();
    let column = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| PlotError::MissingColumn {
                path: path.to_path_buf(),
                column: name.to_string(),
                found: headers.iter().collect::<Vec<_>>().join(", "),
            })
    };
    let (xi, yi) = (column(x)?, column(y)?);
    let mut points = Vec::new();
    for (row, record) in reader.records().enumerate() {
        let record = record.map_err(csv_error)?;
        let number = |i: usize, name: &str| -> Result<Option<f64>, PlotError> {
            match record.get(i).unwrap_or("").trim() {
                "" => Ok(None),
                v => v
                    .parse::<f64>()
                    .map(Some)
                    .map_err(|_| PlotError::NotANumber {
                        path: path.to_path_buf(),
                        row: row + 1,
                        column: name.to_string(),
                        value: v.to_string(),
                    }),
            }
        };
        if let (Some(a), Some(b)) = (number(xi, x)?, number(yi, y)?) {
            if a.is_finite() && b.is_finite() {
                points.push((a, b));
            }
        }
    }
    if points.is_empty() {
        return Err(PlotError::Empty {
            path: path.to_path_buf(),
            x: x.to_string(),
            y: y.to_string(),
        });
    }
    let label = path.file_stem().map_or_else(
        || path.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    Ok(Series { label, points })
}

/// The trailing mean over `window` points (1: the points themselves).
pub fn smooth(points: &[(f64, f64)], window: usize) -> Vec<(f64, f64)> {
    let window = window.max(1);
    (0..points.len())
        .map(|i| {
            let from = (i + 1).saturating_sub(window);
            let n = (i + 1 - from) as f64;
            let mean = points[from..=i].iter().map(|p| p.1).sum::<f64>() / n;
            (points[i].0, mean)
        })
        .collect()
}

/// What the figure shows.
#[derive(Clone, Debug)]
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// A logarithmic x axis (budgets from 1 000 to 50 000 labels, say).
    pub log_x: bool,
}

const SIZE: (u32, u32) = (900, 560);

/// A tick label: whole numbers when the axis spans more than a few units.
fn tick(v: f64, span: f64) -> String {
    if span >= 20.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}

fn register_font() {
    static FONT: Once = Once::new();
    FONT.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
            .unwrap_or_else(|_| panic!("the embedded DejaVu Sans is a valid font"));
    });
}

fn draw_on<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    // A log axis is drawn as log10(x), its ticks labelled with x.
    let to_axis = |x: f64| {
        if f.log_x {
            x.max(f64::MIN_POSITIVE).log10()
        } else {
            x
        }
    };
    let from_axis = |v: f64| if f.log_x { 10f64.powf(v) } else { v };
    let series: Vec<Vec<(f64, f64)>> = f
        .series
        .iter()
        .map(|s| s.points.iter().map(|&(x, y)| (to_axis(x), y)).collect())
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in series.iter().flatten() {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.05).max(1e-9);
    let mut chart = ChartBuilder::on(&root)
        .caption(&f.title, ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(&f.x_label)
        .y_desc(&f.y_label)
        .x_label_formatter(&|v| tick(from_axis(*v), from_axis(x1) - from_axis(x0)))
        .y_label_formatter(&|v| tick(*v, y1 - y0))
        .max_light_lines(2)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    for (i, (s, points)) in f.series.iter().zip(series).enumerate() {
        let colour = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))
            .map_err(e)?
            .label(&s.label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)
}

/// Draws `f` into a PNG at `path`: plotters draws the RGB pixels, the `png` crate (the
/// camera's) encodes them, so plotters' own encoder and the image crate behind it are not
/// built.
fn draw_png(f: &Figure, path: &Path) -> Result<(), String> {
    let (width, height) = SIZE;
    let mut rgb = vec![0u8; 3 * width as usize * height as usize];
    draw_on(
        BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area(),
        f,
    )?;
    let mut data = Vec::new();
    let mut encoder = png::Encoder::new(&mut data, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder
        .write_header()
        .and_then(|mut w| {
            w.write_image_data(&rgb)?;
            w.finish()
        })
        .map_err(|e| e.to_string())?;
    std::fs::write(path, data).map_err(|e| e.to_string())
}

/// Draws `f` into `out` (.svg or .png), through a temporary file beside it.
pub fn draw(f: &Figure, out: &Path) -> Result<(), PlotError> {
    let ext = out.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !matches!(ext, "svg" | "png") {
        return Err(PlotError::Format(out.to_path_buf()));
    }
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = out.with_file_name(format!(".{name}.partial.{ext}"));
    register_font();
    let drawn = if ext == "svg" {
        draw_on(SVGBackend::new(&tmp, SIZE).into_drawing_area(), f)
    } else {
        draw_png(f, &tmp)
    };
    if let Err(reason) = drawn {
        let _ = std::fs::remove_file(&tmp);
        return Err(PlotError::Draw {
            path: out.to_path_buf(),
            reason,
        });
    }
    std::fs::rename(&tmp, out).map_err(|source| PlotError::Io {
        path: out.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(dir: &Path, name: &str, text: &str) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn columns_by_name_skipping_empty_cells() {
        let dir = tempfile::tempdir().unwrap();
        let p = csv(
            dir.path(),
            "run-0.csv",
            "env_steps,mean_return,eval_mean_return\n6000,-120.5,\n12000,-80,10.5\n18000,3.25,\n",
        );
        let s = read_series(&p, "env_steps", "mean_return").unwrap();
        assert_eq!(s.label, "run-0");
        assert_eq!(
            s.points,
            vec![(6000.0, -120.5), (12000.0, -80.0), (18000.0, 3.25)]
        );
        let e = read_series(&p, "env_steps", "eval_mean_return").unwrap();
        assert_eq!(e.points, vec![(12000.0, 10.5)]);
    }

    #[test]
    fn smoothing_is_a_trailing_mean() {
        let p = [(1.0, 0.0), (2.0, 10.0), (3.0, 20.0), (4.0, 30.0)];
        assert_eq!(smooth(&p, 1), p.to_vec());
        assert_eq!(
            smooth(&p, 2),
            vec![(1.0, 0.0), (2.0, 5.0), (3.0, 15.0), (4.0, 25.0)]
        );
    }

    #[test]
    fn figures_are_written_whole_as_svg_and_png() {
        let dir = tempfile::tempdir().unwrap();
        let f = Figure {
            title: "t".into(),
            x_label: "env steps".into(),
            y_label: "mean return".into(),
            series: vec![Series {
                label: "a".into(),
                points: vec![(0.0, -100.0), (1000.0, 50.0)],
            }],
            log_x: false,
        };
        let svg = dir.path().join("c.svg");
        draw(&f, &svg).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(
            text.starts_with("<svg") && text.contains("mean return"),
            "{text}"
        );
        let png = dir.path().join("c.png");
        draw(&f, &png).unwrap();
        // A whole 900 × 560 RGB picture with something drawn on its white.
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
        let frame = reader.next_frame(&mut pixels).unwrap();
        assert_eq!((frame.width, frame.height), SIZE);
        assert_eq!(frame.color_type, png::ColorType::Rgb);
        assert!(
            pixels.iter().any(|&p| p < 128),
            "lines and labels are drawn"
        );
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 2, "no temporary file left: {names:?}");
    }

    #[test]
    fn bad_input_is_a_clear_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let msg = |r: Result<Series, PlotError>| r.unwrap_err().to_string();
        let empty = csv(dir.path(), "empty.csv", "");
        assert!(msg(read_series(&empty, "env_steps", "mean_return")).contains("empty.csv"));
        let header_only = csv(dir.path(), "header.csv", "env_steps,mean_return\n");
        assert!(msg(read_series(&header_only, "env_steps", "mean_return")).contains("no rows"));
        let words = csv(dir.path(), "words.csv", "env_steps,mean_return\n10,high\n");
        let e = msg(read_series(&words, "env_steps", "mean_return"));
        assert!(
            e.contains("words.csv: row 1: mean_return = \"high\""),
            "{e}"
        );
        let ragged = csv(dir.path(), "ragged.csv", "env_steps,mean_return\n10,1,2\n");
        assert!(msg(read_series(&ragged, "env_steps", "mean_return"))
            .contains("ragged.csv is not a readable CSV"));
        let e = msg(read_series(&words, "steps", "mean_return"));
        assert!(
            e.contains("no column \"steps\" (it has: env_steps, mean_return)"),
            "{e}"
        );
        let missing = dir.path().join("none.csv");
        assert!(msg(read_series(&missing, "a", "b")).contains("none.csv"));
        let f = Figure {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            series: vec![Series {
                label: "a".into(),
                points: vec![(0.0, 0.0)],
            }],
            log_x: true,
        };
        assert!(matches!(
            draw(&f, &dir.path().join("c.jpg")),
            Err(PlotError::Format(_))
        ));
        let unwritable = dir.path().join("no/such/dir/c.svg");
        let e = draw(&f, &unwritable).unwrap_err().to_string();
        assert!(e.contains("no/such/dir/c.svg"), "{e}");
        assert!(!unwritable.exists());
    }
}
