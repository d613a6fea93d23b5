//! Experimental half of the microcolony project (MODEL section M12): from
//! bright-field time-lapse frames (or any table of areas) to the colony's
//! growth curve, its invasion time and its doubling time, the way Grant,
//! Waclaw, Allen & Cicuta (2014) measured them. Experimentalists point it at
//! their frames; modellers at simulated colonies, rendered with [`render`]
//! or fitted directly with [`fit_series`].
//!
//! Pipeline: [`images`] reads frames, [`threshold`] separates colony from
//! background, [`segment`] keeps the colony and measures it, [`curve`] fits
//! two straight segments to ln(area) against time (also the growth fit of
//! the sweeps, [`curve::fit_growth`]), [`report`] writes the result, and
//! [`plot`] is the workspace's one plotting layer (the fit figure and the
//! multi-panel figures of the paper). The command-line arguments live in the
//! `microcolony` program (crates/cli).

pub mod curve;
pub mod error;
pub mod frame;
pub mod images;
pub mod plot;
pub mod render;
pub mod report;
pub mod segment;
pub mod threshold;

pub use curve::{
    fit_curve, fit_growth, fit_series, read_curve_csv, CurveData, CurveFit, FitOptions, GrowthFit,
};
pub use error::AnalysisError;
pub use frame::GrayFrame;
pub use images::{analyze_series, analyze_to_dir, FrameMeasurement, ImageOptions, ImagesReport};
pub use render::{footprint_area, render_colony, CellShape, ImageSize, RenderOptions, Rendered};
pub use threshold::{Polarity, ThresholdMethod};
