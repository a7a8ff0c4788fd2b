//! `peristalsis-figures`: every picture the toolkit draws, on top of the `peristalsis` library.
//! It owns the plots (SVG and PNG from one drawing code, with a bundled font, [`plot`],
//! [`chart`]), the sweep heatmaps, the crawler animations (animated SVG and GIF, [`animate`])
//! and `reproduce` ([`reproduce`]: each figure of the paper regenerated from the embedded
//! `configs/` scenarios, with the paper's claims checked and written to `report.html`). It
//! prints nothing: progress goes through the callbacks of [`reproduce::Progress`], results come
//! back as values for the front end to show.

pub mod animate;
pub mod chart;
pub mod plot;
pub mod reproduce;
