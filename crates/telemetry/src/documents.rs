//! Whole documents: the run's config, figures and an experiment's report.

use std::path::{Path, PathBuf};

use crate::error::{Result, TelemetryError};

use super::Telemetry;

impl Telemetry {
    /// The run's configuration, as a JSON code block.
    pub fn config(&self, json: &str) -> Result<()> {
        self.rec.log_static(
            "config",
            &rerun::TextDocument::from_markdown(format!("```json\n{json}\n```")),
        )?;
        Ok(())
    }

    /// A PNG file as an image under `eval/<name>`.
    pub fn image(&self, name: &str, png: &Path) -> Result<()> {
        let image = rerun::EncodedImage::from_file(png).map_err(TelemetryError::read(png))?;
        self.rec.log(format!("eval/{name}"), &image)?;
        Ok(())
    }

    /// A finished experiment's figures under `eval/<figure>` and its report, then the
    /// recording flushed.
    pub fn experiment(&mut self, out: &Path) -> Result<()> {
        let mut figures: Vec<PathBuf> = std::fs::read_dir(out)
            .map_err(TelemetryError::read(out))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "png"))
            .collect();
        figures.sort();
        for png in figures {
            let stem = png
                .file_stem()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            self.image(&stem, &png)?;
        }
        let report = out.join("report.md");
        if let Ok(text) = std::fs::read_to_string(&report) {
            self.rec
                .log_static("report", &rerun::TextDocument::from_markdown(text))?;
        }
        self.finish()
    }
}
