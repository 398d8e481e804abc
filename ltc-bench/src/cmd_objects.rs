//! `ltc-bench objects [CONFIG]`: prints the everyday-object catalog (name, split, source, dimensions, mass range,
//! shape class, 2-D feature) and, with `--out DIR`, writes there `shape_features.csv`, `shape_features.png` (the
//! 2-D scatter of all objects coloured by shape class, the paper's appendix figure), `catalog.txt` (the printed
//! table) and `objects_config.toml` (the resolved config).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use ltc_envs::objects::{ObjectCatalog, ObjectError, ObjectSource, ObjectsConfig, ShapeClass};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use crate::config::InputError;

/// `ltc-bench objects [CONFIG] [--dir PATH] [--out DIR]`.
#[derive(Args, Debug, Clone)]
pub struct ObjectsArgs {
    /// TOML file: an experiment file (`[env.objects]`), a file with an `[objects]` table, or an objects table
    /// itself; built-in defaults if omitted. A relative `dir` is resolved against the file's folder.
    pub config: Option<PathBuf>,
    /// Load the mesh collection from this folder (sets `objects.source = "dir"`; relative to the working directory,
    /// recorded as an absolute path).
    #[arg(long)]
    pub dir: Option<PathBuf>,
    /// Write `shape_features.{csv,png}`, `catalog.txt` and `objects_config.toml` into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Reads the objects section of `path`: its `[env.objects]` table (an experiment file), else its `[objects]` table,
/// else the whole file.
pub fn load_objects_config(path: &Path) -> Result<ObjectsConfig> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(&file, format!("cannot read: {e}")))?;
    let mut table: toml::Table =
        toml::from_str(&text).map_err(|e| InputError::new(&file, e.to_string()))?;
    let nested = table
        .get_mut("env")
        .and_then(toml::Value::as_table_mut)
        .and_then(|env| env.remove("objects"));
    let section = nested
        .or_else(|| table.remove("objects"))
        .unwrap_or(toml::Value::Table(table));
    let mut cfg: ObjectsConfig = section.try_into().map_err(|e: toml::de::Error| {
        InputError::new(&file, format!("invalid objects section: {e}"))
    })?;
    cfg.resolve_relative_to(path.parent().unwrap_or_else(|| Path::new(".")));
    Ok(cfg)
}

/// Runs the command: loads the catalog, prints the table, optionally writes the CSV and the figure.
pub fn run_objects(args: &ObjectsArgs) -> Result<()> {
    let t0 = Instant::now();
    let mut cfg = match &args.config {
        Some(p) => load_objects_config(p)?,
        None => ObjectsConfig::default(),
    };
    if let Some(d) = &args.dir {
        cfg.source = ObjectSource::Dir;
        cfg.dir = std::fs::canonicalize(d).unwrap_or_else(|_| d.clone());
    }
    cfg.validate()?;
    let cat = ObjectCatalog::load(&cfg).map_err(|e| match e {
        // Missing or malformed collection files are bad input (exit code 2), like a bad config.
        ObjectError::Io { .. } | ObjectError::Malformed { .. } => {
            anyhow::Error::new(InputError::new("objects.dir", e.to_string()))
        }
        other => anyhow::Error::new(other).context("loading the object catalog"),
    })?;
    let table = catalog_table(&cat, &cfg);
    let mut out = std::io::stdout().lock();
    out.write_all(table.as_bytes())?;
    if let Some(dir) = &args.out {
        let resolved =
            toml::to_string(&cfg).context("serialising the resolved [objects] config")?;
        ltc_core::write_atomic(&dir.join("objects_config.toml"), resolved.as_bytes())?;
        ltc_core::write_atomic(&dir.join("catalog.txt"), table.as_bytes())?;
        let csv = dir.join("shape_features.csv");
        ltc_core::write_atomic(&csv, feature_csv(&cat).as_bytes())?;
        let png = dir.join("shape_features.png");
        draw_features(&cat, &png)?;
        writeln!(
            out,
            "wrote catalog.txt, objects_config.toml, shape_features.csv and shape_features.png to {}",
            dir.display()
        )?;
    }
    writeln!(out, "wall time {:.2} s", t0.elapsed().as_secs_f64())?;
    Ok(())
}

/// The catalog as an aligned text table.
pub fn catalog_table(cat: &ObjectCatalog, cfg: &ObjectsConfig) -> String {
    let m = cfg.randomization.mass;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<11} {:<5} {:<8} {:<19} {:>6} {:<12} {:<9} {:>15}",
        "name", "split", "source", "model", "pieces", "dims (mm)", "class", "feature"
    );
    for o in cat.objects() {
        let e = o.extents.map(|x| x * 1e3);
        let _ = writeln!(
            s,
            "{:<11} {:<5} {:<8} {:<19} {:>6} {:<12} {:<9} {:>7.3} {:>7.3}",
            o.name,
            o.split.as_str(),
            o.source.as_str(),
            o.model,
            o.num_pieces,
            format!("{:.0}x{:.0}x{:.0}", e[0], e[1], e[2]),
            o.class.as_str(),
            o.feature[0],
            o.feature[1]
        );
    }
    let f = cat.features();
    let _ = writeln!(
        s,
        "mass range {:.3}-{:.3} kg for every object (randomized per env); encoder {}; PCA fitted on {} training \
         objects explains {:.1} % of the descriptor variance; selected for the env: {}",
        m[0],
        m[1],
        f.encoder,
        cfg.train.len(),
        100.0 * f.pca.explained_ratio(),
        cat.selected()
            .iter()
            .map(|&i| cat.objects()[i].name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    s
}

/// `shape_features.csv`: one row per object with its feature, class, extents and descriptor.
pub fn feature_csv(cat: &ObjectCatalog) -> String {
    let f = cat.features();
    let mut s = String::from(
        "name,model,split,source,class,feature_0,feature_1,extent_x_mm,extent_y_mm,extent_z_mm",
    );
    for c in &f.component_names {
        let _ = write!(s, ",{c}");
    }
    s.push('\n');
    for (o, d) in cat.objects().iter().zip(&f.descriptors) {
        let e = o.extents.map(|x| x * 1e3);
        let _ = write!(
            s,
            "{},{},{},{},{},{:.6},{:.6},{:.2},{:.2},{:.2}",
            o.name,
            o.model,
            o.split.as_str(),
            o.source.as_str(),
            o.class.as_str(),
            o.feature[0],
            o.feature[1],
            e[0],
            e[1],
            e[2]
        );
        for v in d {
            let _ = write!(s, ",{v:.6}");
        }
        s.push('\n');
    }
    s
}

fn class_colour(c: ShapeClass) -> RGBColor {
    match c {
        ShapeClass::Elongated => RGBColor(214, 39, 40),
        ShapeClass::Flat => RGBColor(31, 119, 180),
        ShapeClass::Regular => RGBColor(44, 160, 44),
    }
}

/// Draws the 2-D feature scatter to `path` (PNG), rendering to a temporary sibling first.
pub fn draw_features(cat: &ObjectCatalog, path: &Path) -> Result<()> {
    register_font(
        "sans-serif",
        FontStyle::Normal,
        epaint_default_fonts::UBUNTU_LIGHT,
    )
    .map_err(|_| anyhow::anyhow!("the embedded Ubuntu Light font failed to load"))?;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or_else(|| Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let tmp = dir.join(format!(".shape_features.{}.png", std::process::id()));
    render(cat, &tmp).with_context(|| format!("drawing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    Ok(())
}

/// Vertical pixel offset of a label: points that crowd an earlier point (within 10 % × 4 % of the ranges) get
/// their labels stacked below it.
fn label_offset(pts: &[[f32; 2]], p: [f32; 2], wx: f32, wy: f32) -> i32 {
    let earlier = pts.iter().take_while(|q| **q != p);
    let crowd = earlier
        .filter(|q| (q[0] - p[0]).abs() < 0.1 * wx && (q[1] - p[1]).abs() < 0.04 * wy)
        .count();
    -8 + 16 * crowd as i32
}

fn render(cat: &ObjectCatalog, path: &Path) -> Result<()> {
    let pts: Vec<[f32; 2]> = cat.objects().iter().map(|o| o.feature).collect();
    let (x0, x1) = pts
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), p| (a.min(p[0]), b.max(p[0])));
    let (y0, y1) = pts
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), p| (a.min(p[1]), b.max(p[1])));
    let (px, py) = (0.15 * (x1 - x0).max(0.1), 0.12 * (y1 - y0).max(0.1));
    let root = BitMapBackend::new(path, (1000, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Object shape features: {} descriptor, PCA fitted on the training objects",
                cat.features().encoder
            ),
            ("sans-serif", 24),
        )
        .margin(20)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((x0 - px)..(x1 + px), (y0 - py)..(y1 + py))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc("feature 0 (PC 1)")
        .y_desc("feature 1 (PC 2)")
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    for class in [ShapeClass::Elongated, ShapeClass::Flat, ShapeClass::Regular] {
        let colour = class_colour(class);
        let members: Vec<_> = cat.objects().iter().filter(|o| o.class == class).collect();
        let font = ("sans-serif", 16).into_font().color(&BLACK);
        chart
            .draw_series(members.iter().map(|o| {
                let dy = label_offset(&pts, o.feature, (x1 - x0).max(0.1), (y1 - y0).max(0.1));
                let filled = o.split == ltc_envs::objects::Split::Train;
                let style = if filled {
                    colour.filled()
                } else {
                    colour.stroke_width(2)
                };
                EmptyElement::at((o.feature[0], o.feature[1]))
                    + Circle::new((0, 0), 7, style)
                    + Text::new(o.name.clone(), (10, dy), font.clone())
            }))
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .label(format!("{class} (filled: train, ring: test)"))
            .legend(move |(x, y)| Circle::new((x, y), 6, colour.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(())
}
