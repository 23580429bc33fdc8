//! Pictures and the report of navigation runs, hand-written and self-contained: a map per run
//! ([`map`], like the paper's figures), time plots of speed and heading ([`plot`], like its
//! Fig. 5), and one HTML page with Table I and every picture ([`html`]).
pub mod html;
pub mod map;
pub mod plot;
pub mod write;

/// Escape text for XML/HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}
