//! Experimental half of the microcolony project (MODEL section M12): from
//! bright-field time-lapse frames (or any table of areas) to the colony's
//! growth curve, its invasion time and its doubling time, the way Grant,
//! Waclaw, Allen & Cicuta (2014) measured them. Experimentalists point it at
//! their frames; modellers at simulated colonies, rendered with [`render`]
//! or fitted directly with [`fit_series`].
//!
//! Pipeline: [`images`] reads frames, [`threshold`] separates colony from
//! background, [`segment`] keeps the colony and measures it, [`curve`] fits
//! two straight segments to ln(area) against time, [`plot`] and [`report`]
//! write the result, and [`cli`] wraps it all for the `microcolony` program.

pub mod cli;
pub mod curve;
pub mod error;
pub mod frame;
pub mod images;
pub mod plot;
pub mod render;
pub mod report;
pub mod segment;
pub mod threshold;

pub use cli::{run, run_curve, run_images, AnalyzeCommand, CurveArgs, ImagesArgs};
pub use curve::{fit_curve, fit_series, read_curve_csv, CurveData, CurveFit, FitOptions};
pub use error::AnalysisError;
pub use frame::GrayFrame;
pub use images::{analyze_series, analyze_to_dir, FrameMeasurement, ImageOptions, ImagesReport};
pub use render::{footprint_area, render_colony, CellShape, ImageSize, RenderOptions, Rendered};
pub use threshold::{Polarity, ThresholdMethod};
