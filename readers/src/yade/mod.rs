//! YADE's output: VTKRecorder (`.vtu` spheres, `.vtp` interactions, `pericell`),
//! `yade.export.VTKExporter` (legacy `.vtk` spheres, interactions, periodic cell) and
//! `yade.export.text`/`textExt`.
//!
//! YADE's conventions, verified on files YADE 2023.02a wrote (fixtures/yade/): forces of an
//! interaction act on its SECOND body; `utils.getStress()_ab = −(1/V) Σ f2_a (x2 − x1)_b`, the
//! force index first (it is not symmetric). See docs/formats-yade-mercury.md.

pub mod formats;
pub mod image_matcher;
pub mod interactions;
pub mod names;
pub mod spheres;
pub mod text;

pub use formats::{TEXT, VTK_INTRS, VTK_SPHERES};
pub use image_matcher::ImageMatcher;
pub use interactions::{interactions_from_exporter, interactions_from_recorder};
pub use names::YadeNames;
pub use spheres::{cell_from_vtk, spheres_from_vtk};
pub use text::read_text;
