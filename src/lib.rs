//! The pictures of EchoPipe as a library: the command line draws with them, and so does the
//! Python package (`Network.to_svg()`), so both draw the same pictures.

pub mod plot;
