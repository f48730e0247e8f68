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
    // the plots, motion.svg and report.html
    for (name, bytes) in cmech::output::run_report::run_files(res, mech, &summary, png) {
        out.write(&name, |w| w.write_all(&bytes?))?;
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
