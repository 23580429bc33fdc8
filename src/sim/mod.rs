//! Plants the navigation loop can drive: the exact LIP world ([`lip`]).
pub mod lip;
