//! A layout file as a whole: the network it describes, and the settings of the subsystems that
//! read it — the synthesizer's `[synthesis]` and the survey's `[survey]` — each checked by its
//! owner.

use crate::acoustics::settings::{CheckedSynthesis, SynthesisSettings};
use crate::error::{Result, SimError};
use crate::network::Network;
use crate::network::layout::Layout;
use crate::robot::settings::SurveySettings;
use std::path::Path;

/// What a layout file asks for.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The pipes, their features, the air and the route.
    pub network: Network,
    /// How impulse responses are computed.
    pub synthesis: CheckedSynthesis,
    /// The survey's defaults (command-line options and survey files override them).
    pub survey: SurveySettings,
}

impl Scenario {
    /// Reads and validates a layout file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = localize::files::read_text(path)?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_toml(&text, &path.display().to_string(), &base)
    }

    /// Parses and validates layout text; `source` names it in errors and `base_dir` resolves
    /// table files.
    pub fn from_toml(text: &str, source: &str, base_dir: &Path) -> Result<Self> {
        let layout: Layout = toml::from_str(text).map_err(|e| SimError::Parse { file: source.to_string(), message: e.to_string() })?;
        Self::from_layout(layout, source, base_dir)
    }

    /// Validates a parsed layout.
    pub fn from_layout(mut layout: Layout, source: &str, base_dir: &Path) -> Result<Self> {
        let (synthesis, survey) = (layout.synthesis.take(), layout.survey.take());
        let synthesis = SynthesisSettings::from_table(synthesis.as_ref(), source)?;
        let survey = SurveySettings::from_table(survey.as_ref(), source)?;
        let network = Network::from_layout(layout, source, base_dir)?;
        Ok(Scenario { network, synthesis, survey })
    }
}
