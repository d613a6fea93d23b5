//! The fit's files: `fit.json` for programs, `fit.png` and `fit.svg` for people.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::curve::CurveFit;
use crate::error::AnalysisError;
use crate::plot::{plot_fit_png, plot_fit_svg, PlotLabels};

/// Contents of `fit.json`: the fit's fields at top level plus units and source.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Unit of all times and the inverse unit of the rates.
    pub time_unit: String,
    /// Unit of the areas (the fit is on their logarithm, so it is unit-free).
    pub area_unit: String,
    /// Where the data came from.
    pub source: String,
    /// The fit.
    #[serde(flatten)]
    pub fit: CurveFit,
}

/// Write `fit.json`, `fit.png` and `fit.svg` into `dir`.
pub fn write_fit_outputs(
    dir: &Path,
    fit: &CurveFit,
    times: &[f64],
    areas: &[f64],
    time_unit: &str,
    area_unit: &str,
    source: &str,
) -> Result<(), AnalysisError> {
    let report = FitReport {
        time_unit: time_unit.to_string(),
        area_unit: area_unit.to_string(),
        source: source.to_string(),
        fit: fit.clone(),
    };
    let json = dir.join("fit.json");
    let text = serde_json::to_string_pretty(&report).expect("plain data serialises");
    std::fs::write(&json, text + "\n").map_err(|e| AnalysisError::io(&json, e))?;
    let labels = PlotLabels {
        time_unit: time_unit.to_string(),
        area_unit: area_unit.to_string(),
    };
    plot_fit_png(&dir.join("fit.png"), times, areas, fit, &labels)?;
    plot_fit_svg(&dir.join("fit.svg"), times, areas, fit, &labels)?;
    Ok(())
}
