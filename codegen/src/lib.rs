//! arcsynth code generation: renders certified designs through the minijinja templates
//! in `templates/` into the `generated` crate.
//!
//! This crate is the home of the renderer; it is filled by the code-generation work (a
//! `no_std` controller module per spec, with the gains and sigmoid memberships baked in).
//! Until then it holds only this description, and `generated/` holds no controller.
