//! The result files of a run: one folder, the files written into it, and
//! their names (a contract, see [`super`]).

use super::*;

/// An output file could not be written.
pub(super) struct WriteError {
    pub(super) path: PathBuf,
    pub(super) err: io::Error,
}

/// Writes the result files into one folder, remembering their names.
pub(super) struct OutDir {
    pub(super) dir: PathBuf,
    pub(super) files: Vec<String>,
}

impl OutDir {
    pub(super) fn write(
        &mut self,
        name: &str,
        f: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
    ) -> Result<(), WriteError> {
        let path = self.dir.join(name);
        let result = File::create(&path).and_then(|file| {
            let mut w = BufWriter::new(file);
            f(&mut w)?;
            w.flush()
        });
        result.map_err(|err| WriteError { path, err })?;
        self.files.push(name.to_string());
        Ok(())
    }
}

pub(super) fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// PNG pixels per SVG pixel (the bitmap font reads best at 2).
pub(super) const PNG_SCALE: f32 = 2.0;
/// Snapshots drawn in `snapshots.svg`.
pub(super) const SNAPSHOTS: usize = 8;
/// Frames of `motion.svg`.
pub(super) const MOTION_FRAMES: usize = 240;

pub(super) fn write_all(
    out: &mut OutDir,
    res: &SimResult,
    mech: &Mechanism,
    png: bool,
    format: SummaryFormat,
    mut summary: Summary,
) -> Result<(), WriteError> {
    out.write("timeseries.csv", |w| table::write_timeseries(w, res))?;
    let names: Vec<String> = mech.links.iter().map(|l| l.name.clone()).collect();
    out.write("shapes.csv", |w| table::write_shapes(w, res, &names))?;
    let title = mech.title.clone().unwrap_or_else(|| mech.name.clone());
    let ground = cmech::output::ground_marks(mech);
    let mut scenes = Vec::new();
    for (probe, chart) in probe_charts(res) {
        let mut chart = chart;
        chart.title = format!("{title}: {}", chart.title);
        scenes.push((
            format!("probe_{}", file_safe(&probe)),
            plot::line_chart(&chart),
        ));
    }
    if let Some(chart) = energy_chart(res, &title) {
        scenes.push(("energy".to_string(), plot::line_chart(&chart)));
    }
    if !res.shapes.is_empty() {
        let scene = plot::snapshots(
            &res.shapes,
            &ground,
            SNAPSHOTS,
            &format!("{title}: snapshots"),
        );
        scenes.push(("snapshots".to_string(), scene));
    }
    for (stem, scene) in &scenes {
        out.write(&format!("{stem}.svg"), |w| plot::write_svg(w, scene))?;
        if png {
            out.write(&format!("{stem}.png"), |w| {
                raster::write_png(w, scene, PNG_SCALE)
            })?;
        }
    }
    if !res.shapes.is_empty() {
        out.write("motion.svg", |w| {
            plot::write_motion_svg(w, &res.shapes, &ground, &title, MOTION_FRAMES)
        })?;
    }
    let name = match format {
        SummaryFormat::Json => "summary.json",
        SummaryFormat::Yaml => "summary.yaml",
    };
    summary.files = out.files.clone();
    summary.files.push(name.to_string());
    out.write(name, |w| match format {
        SummaryFormat::Json => summary::write_json(w, &summary),
        SummaryFormat::Yaml => summary::write_yaml(w, &summary),
    })
}
