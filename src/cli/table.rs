//! Where a `casimir theory` subcommand writes: a CSV table on `--out` (or
//! stdout) and an SVG figure beside it. The two flags, their defaults and
//! the errors that name the file are written once here and flattened into
//! each subcommand's flags, so `force`, `structure`, `layers` and `drift`
//! cannot drift apart in how they write.

use std::io::Write;
use std::path::PathBuf;

use crate::error::{Error, Result};

/// `--out` and `--figure`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct TableOut {
    /// CSV file to write (stdout without it); the figure goes beside it as .svg.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// SVG figure path (default: --out with the extension .svg; none without either).
    #[arg(long)]
    pub figure: Option<PathBuf>,
}

impl TableOut {
    /// A CSV writer on `--out`, or on stdout without it.
    pub fn writer(&self) -> Result<csv::Writer<Box<dyn Write>>> {
        let sink: Box<dyn Write> = match &self.out {
            Some(path) => Box::new(std::io::BufWriter::new(
                std::fs::File::create(path).map_err(|e| Error::io(path, e))?,
            )),
            None => Box::new(std::io::stdout()),
        };
        Ok(csv::Writer::from_writer(sink))
    }

    /// A CSV error as an error naming the table's file.
    pub fn csv_error(&self, e: csv::Error) -> Error {
        match e.into_kind() {
            csv::ErrorKind::Io(io) => Error::io(self.name(), io),
            other => Error::Runtime(format!("{}: {other:?}", self.name().display())),
        }
    }

    /// Flushes `writer`; a failure names the table's file.
    pub fn finish(&self, mut writer: csv::Writer<Box<dyn Write>>) -> Result<()> {
        writer.flush().map_err(|e| Error::io(self.name(), e))
    }

    /// Where the figure goes: `--figure`, else `--out` with the extension
    /// .svg, else nowhere.
    pub fn figure(&self) -> Option<PathBuf> {
        (self.figure.clone()).or_else(|| self.out.as_ref().map(|p| p.with_extension("svg")))
    }

    /// The table's file as errors name it.
    fn name(&self) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| PathBuf::from("<stdout>"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The figure goes where `--figure` says, else beside `--out` as .svg,
    /// else nowhere; errors name `--out`'s file, or stdout without it.
    #[test]
    fn the_figure_follows_out_unless_named_and_errors_name_the_file() {
        let table = |out: Option<&str>, figure: Option<&str>| TableOut {
            out: out.map(PathBuf::from),
            figure: figure.map(PathBuf::from),
        };
        assert_eq!(table(None, None).figure(), None);
        assert_eq!(
            table(Some("a/f.csv"), None).figure(),
            Some(PathBuf::from("a/f.svg"))
        );
        assert_eq!(
            table(Some("a/f.csv"), Some("b.svg")).figure(),
            Some(PathBuf::from("b.svg"))
        );
        assert_eq!(
            table(None, Some("b.svg")).figure(),
            Some(PathBuf::from("b.svg"))
        );
        let missing = table(Some("/nonexistent-folder/f.csv"), None);
        let message = missing.writer().err().unwrap().to_string();
        assert!(message.contains("/nonexistent-folder/f.csv"), "{message}");
        assert_eq!(table(None, None).name(), PathBuf::from("<stdout>"));
    }
}
